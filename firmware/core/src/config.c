#include "hdc/config.h"

#include <stddef.h>

/* Default integral weight c = K_f4 Ts^3 of the force loop. With the model-error integral the
 * dead-beat step is untouched, so c only sets how fast a constant disturbance (the missing
 * centripetal term) is removed: c = 0.2 puts the roots of 2z^3 - 2z^2 + cz + c at
 * |z| <= 0.64, a disturbance decays within about 10 samples. */
#define DEFAULT_FORCE_INTEGRAL_WEIGHT HDC_R(0.2)
/* Boundary layer phi_i = margin rho_i T_joint / B0_ii. Inside the layer the joint loop is
 * sigma_{k+1} = (1 - g) sigma_k with g = (rho/phi) T / B = B0 / (margin B): stable while the
 * true inertia B > B0 / (2 margin). margin = 1.5 keeps it stable down to B0/3, which covers
 * the -30 % mass case where B11 falls to about 0.45 B0 late in the paper task; a much wider
 * layer softens the loop until heavier arms (+30 %, a 2 kg payload) lose the task (measured
 * by `make robustness`; README, "Boundary layer"). */
#define DEFAULT_BOUNDARY_LAYER_MARGIN HDC_R(1.5)

void hdc_config_paper_defaults(hdc_config *cfg)
{
    unsigned i;
    for (i = 0U; i < (unsigned)HDC_MAX_JOINTS; ++i) {
        cfg->arm.length[i] = HDC_R(0.0);
        cfg->arm.mass[i] = HDC_R(0.0);
        cfg->sliding.rho[i] = HDC_R(0.0);
        cfg->sliding.phi[i] = HDC_R(0.0);
        cfg->sliding.tau_max[i] = HDC_R(1.0);
        cfg->sliding.b0[i] = HDC_R(1.0);
    }
    cfg->ts = HDC_R(0.01);
    cfg->joint_ratio = 10U;
    cfg->task_delay_ticks = 10U; /* Tr = Ts */

    cfg->arm.kind = HDC_ARM_PLANAR_2R;
    cfg->arm.length[0] = HDC_R(0.5);
    cfg->arm.length[1] = HDC_R(0.5);
    cfg->arm.mass[0] = HDC_R(25.0);
    cfg->arm.mass[1] = HDC_R(13.6);
    cfg->arm.payload_mass = HDC_R(0.0);
    cfg->arm.gravity = HDC_R(9.81);

    cfg->surface.kind = HDC_SURFACE_CIRCLE;
    cfg->surface.centre[0] = HDC_R(0.5);
    cfg->surface.centre[1] = HDC_R(0.0);
    cfg->surface.radius = HDC_R(0.3);
    cfg->surface.side = HDC_SIDE_OUTSIDE;
    cfg->surface.point[0] = HDC_R(0.0);
    cfg->surface.point[1] = HDC_R(0.0);
    cfg->surface.normal[0] = HDC_R(0.0);
    cfg->surface.normal[1] = HDC_R(1.0);

    cfg->force_axes = (uint8_t)(1U << (unsigned)HDC_TASK_AXIS_NORMAL);
    cfg->law = HDC_LAW_DEADBEAT;
    cfg->curvature_compensation = false;
    cfg->joint_rate_mapping = false;

    cfg->force_integral_weight = DEFAULT_FORCE_INTEGRAL_WEIGHT;
    cfg->force.k_star = HDC_R(1.0e4); /* rigid surface: k* = k_s */
    cfg->force.integral_limit = HDC_R(0.01); /* m s: 100 N for 1 s through k* */
    cfg->force.integral_mode = HDC_FORCE_INTEGRAL_MODEL_ERROR;
    cfg->velocity.kvi = HDC_R(0.0);
    cfg->velocity.integral_limit = HDC_R(0.1);

    /* Fig. 9 comparison: omega_n = 50 rad/s on k*, damping ratio 0.7 (README, "Fig. 9"). */
    cfg->continuous_force.m_d = HDC_R(4.0);
    cfg->continuous_force.d_d = HDC_R(280.0);
    cfg->continuous_force.k_i = HDC_R(10.0);
    cfg->continuous_force.integral_limit = HDC_R(100.0);
    cfg->continuous_velocity.k_p = HDC_R(33.0);
    cfg->continuous_velocity.k_i = HDC_R(0.0);
    cfg->continuous_velocity.integral_limit = HDC_R(0.1);

    cfg->nominal = HDC_NOMINAL_PAPER;
    cfg->sliding.rho[0] = HDC_R(100.0);
    cfg->sliding.rho[1] = HDC_R(100.0);
    cfg->sliding.tau_max[0] = HDC_R(500.0);
    cfg->sliding.tau_max[1] = HDC_R(500.0);
    cfg->boundary_layer_margin = DEFAULT_BOUNDARY_LAYER_MARGIN;

    cfg->singularity.manipulability_threshold = HDC_R(0.0125); /* |sin q2| < 0.05 here */
    cfg->singularity.damping_max = HDC_R(0.05);

    {
        /* B0 at a mid-range elbow; the host sets it at the task's start pose */
        const real_t q_ref[2] = {HDC_R(1.5), HDC_R(-1.9)};
        (void)hdc_config_b0_from_model(cfg, q_ref);
    }
    hdc_config_derive_gains(cfg);
}

real_t hdc_config_joint_period(const hdc_config *cfg)
{
    return cfg->ts / (real_t)cfg->joint_ratio;
}

void hdc_config_derive_gains(hdc_config *cfg)
{
    unsigned i;
    const unsigned n = hdc_arm_joint_count(&cfg->arm);
    const real_t tj = hdc_config_joint_period(cfg);
    hdc_deadbeat_velocity_gains_derive(cfg->ts, &cfg->velocity);
    hdc_deadbeat_force_gains_derive(cfg->ts, cfg->force_integral_weight, &cfg->force);
    for (i = 0U; i < n; ++i) {
        cfg->sliding.phi[i] = cfg->boundary_layer_margin * cfg->sliding.rho[i] * tj
                              / cfg->sliding.b0[i];
    }
}

hdc_status hdc_config_b0_from_model(hdc_config *cfg, const real_t q_ref[])
{
    hdc_mat b;
    real_t n_unused[HDC_MAX_JOINTS];
    real_t zero[HDC_MAX_JOINTS];
    unsigned i;
    const hdc_status st = hdc_arm_validate(&cfg->arm);
    for (i = 0U; i < (unsigned)HDC_MAX_JOINTS; ++i) {
        zero[i] = HDC_R(0.0);
    }
    if (st != HDC_OK) {
        return st;
    }
    for (i = 0U; i < hdc_arm_joint_count(&cfg->arm); ++i) {
        if (!hdc_is_finite(q_ref[i])) {
            return HDC_E_NOT_FINITE;
        }
    }
    hdc_arm_dynamics(&cfg->arm, q_ref, zero, &b, n_unused);
    for (i = 0U; i < hdc_arm_joint_count(&cfg->arm); ++i) {
        cfg->sliding.b0[i] = b.e[i][i];
    }
    return HDC_OK;
}

static hdc_status validate_task_laws(const hdc_config *cfg)
{
    const real_t fg[] = {cfg->force.kf1, cfg->force.kf2, cfg->force.kf3, cfg->force.kf4,
                         cfg->force.k_star, cfg->force.integral_limit,
                         cfg->force_integral_weight};
    const real_t vg[] = {cfg->velocity.kv1, cfg->velocity.kv2, cfg->velocity.kvi,
                         cfg->velocity.integral_limit};
    const real_t cg[] = {cfg->continuous_force.m_d, cfg->continuous_force.d_d,
                         cfg->continuous_force.k_i, cfg->continuous_force.integral_limit,
                         cfg->continuous_velocity.k_p, cfg->continuous_velocity.k_i,
                         cfg->continuous_velocity.integral_limit};
    if (!hdc_all_finite(fg, sizeof(fg) / sizeof(fg[0]))
        || !hdc_all_finite(vg, sizeof(vg) / sizeof(vg[0]))
        || !hdc_all_finite(cg, sizeof(cg) / sizeof(cg[0]))) {
        return HDC_E_NOT_FINITE;
    }
    if ((cfg->law != HDC_LAW_DEADBEAT) && (cfg->law != HDC_LAW_CONTINUOUS)) {
        return HDC_E_LAW;
    }
    if (cfg->force.k_star <= HDC_R(0.0)) {
        return HDC_E_K_STAR;
    }
    if ((cfg->force.integral_mode != HDC_FORCE_INTEGRAL_ERROR)
        && (cfg->force.integral_mode != HDC_FORCE_INTEGRAL_MODEL_ERROR)) {
        return HDC_E_FORCE_GAINS;
    }
    if ((cfg->continuous_force.m_d <= HDC_R(0.0)) || (cfg->continuous_force.d_d < HDC_R(0.0))
        || (cfg->continuous_force.k_i < HDC_R(0.0)) || (cfg->force.kf4 < HDC_R(0.0))
        || (cfg->force_integral_weight < HDC_R(0.0))) {
        return HDC_E_FORCE_GAINS;
    }
    if ((cfg->velocity.kvi < HDC_R(0.0)) || (cfg->continuous_velocity.k_p < HDC_R(0.0))
        || (cfg->continuous_velocity.k_i < HDC_R(0.0))) {
        return HDC_E_VELOCITY_GAINS;
    }
    if ((cfg->force.integral_limit < HDC_R(0.0)) || (cfg->velocity.integral_limit < HDC_R(0.0))
        || (cfg->continuous_force.integral_limit < HDC_R(0.0))
        || (cfg->continuous_velocity.integral_limit < HDC_R(0.0))) {
        return HDC_E_INTEGRAL_LIMIT;
    }
    return HDC_OK;
}

static hdc_status validate_joint_loop(const hdc_config *cfg, unsigned n)
{
    unsigned i;
    if ((cfg->nominal != HDC_NOMINAL_PAPER) && (cfg->nominal != HDC_NOMINAL_FULL)) {
        return HDC_E_NOMINAL_MODEL;
    }
    if (!hdc_is_finite(cfg->boundary_layer_margin)) {
        return HDC_E_NOT_FINITE;
    }
    if (cfg->boundary_layer_margin < HDC_R(0.0)) {
        return HDC_E_BOUNDARY_LAYER;
    }
    for (i = 0U; i < n; ++i) {
        const hdc_sliding_params *s = &cfg->sliding;
        if (!hdc_is_finite(s->rho[i]) || !hdc_is_finite(s->phi[i])
            || !hdc_is_finite(s->tau_max[i]) || !hdc_is_finite(s->b0[i])) {
            return HDC_E_NOT_FINITE;
        }
        if (s->rho[i] < HDC_R(0.0)) {
            return HDC_E_RHO;
        }
        if (s->phi[i] < HDC_R(0.0)) {
            return HDC_E_BOUNDARY_LAYER;
        }
        if (s->b0[i] <= HDC_R(0.0)) {
            return HDC_E_B0;
        }
        if (s->tau_max[i] <= HDC_R(0.0)) {
            return HDC_E_TORQUE_LIMIT;
        }
    }
    return HDC_OK;
}

hdc_status hdc_config_validate(const hdc_config *cfg)
{
    hdc_status st;
    unsigned n;
    unsigned m;
    if (cfg == NULL) {
        return HDC_E_NULL;
    }
    if (!hdc_is_finite(cfg->ts)) {
        return HDC_E_NOT_FINITE;
    }
    if (!(cfg->ts > HDC_R(0.0)) || (cfg->ts > HDC_R(1.0))) {
        return HDC_E_TS;
    }
    if ((cfg->joint_ratio < 1U) || (cfg->joint_ratio > 1000U)) {
        return HDC_E_JOINT_RATIO;
    }
    if (cfg->task_delay_ticks > cfg->joint_ratio) {
        return HDC_E_TASK_DELAY;
    }
    st = hdc_arm_validate(&cfg->arm);
    if (st != HDC_OK) {
        return st;
    }
    n = hdc_arm_joint_count(&cfg->arm);
    m = hdc_arm_task_dim(&cfg->arm);
    st = hdc_surface_validate(&cfg->surface);
    if (st != HDC_OK) {
        return st;
    }
    if (cfg->force_axes >= (1U << m)) {
        return HDC_E_SELECTION;
    }
    st = validate_task_laws(cfg);
    if (st != HDC_OK) {
        return st;
    }
    st = validate_joint_loop(cfg, n);
    if (st != HDC_OK) {
        return st;
    }
    if (!hdc_is_finite(cfg->singularity.manipulability_threshold)
        || !hdc_is_finite(cfg->singularity.damping_max)) {
        return HDC_E_NOT_FINITE;
    }
    if (!(cfg->singularity.manipulability_threshold > HDC_R(0.0))
        || !(cfg->singularity.damping_max > HDC_R(0.0))) {
        return HDC_E_SINGULARITY;
    }
    return HDC_OK;
}
