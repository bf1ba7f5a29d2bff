#include "hdc/controller.h"

#include "hdc/continuous_laws.h"
#include "hdc/deadbeat_force.h"
#include "hdc/deadbeat_velocity.h"
#include "hdc/sliding_mode.h"
#include "hdc/task_to_joint.h"

#include <stddef.h>

static void zero(real_t *v, unsigned count)
{
    unsigned i;
    for (i = 0U; i < count; ++i) {
        v[i] = HDC_R(0.0);
    }
}

static bool measurement_finite(const hdc_controller *ctl, const hdc_measurement *m)
{
    return hdc_all_finite(m->q, ctl->n_joints) && hdc_all_finite(m->qd, ctl->n_joints)
           && hdc_all_finite(m->force, ctl->task_dim);
}

static void reset_axes(hdc_controller *ctl)
{
    unsigned i;
    for (i = 0U; i < (unsigned)HDC_MAX_TASK_DIM; ++i) {
        hdc_deadbeat_force_reset(&ctl->axis[i].deadbeat_force);
    }
}

static bool same_structure(const hdc_config *a, const hdc_config *b)
{
    unsigned i;
    bool same = (a->ts == b->ts) && (a->joint_ratio == b->joint_ratio)
                && (a->task_delay_ticks == b->task_delay_ticks) && (a->force_axes == b->force_axes)
                && (a->law == b->law) && (a->nominal == b->nominal)
                && (a->curvature_compensation == b->curvature_compensation)
                && (a->joint_rate_mapping == b->joint_rate_mapping)
                && (a->force.integral_mode == b->force.integral_mode)
                && (a->arm.kind == b->arm.kind) && (a->arm.payload_mass == b->arm.payload_mass)
                && (a->arm.gravity == b->arm.gravity) && (a->surface.kind == b->surface.kind)
                && (a->surface.side == b->surface.side) && (a->surface.radius == b->surface.radius);
    for (i = 0U; i < 2U; ++i) {
        same = same && (a->arm.length[i] == b->arm.length[i]) && (a->arm.mass[i] == b->arm.mass[i])
               && (a->surface.centre[i] == b->surface.centre[i])
               && (a->surface.point[i] == b->surface.point[i])
               && (a->surface.normal[i] == b->surface.normal[i]);
    }
    return same;
}

hdc_status hdc_controller_retune(hdc_controller *ctl, const hdc_config *cfg)
{
    hdc_status st;
    if ((ctl == NULL) || (cfg == NULL)) {
        return HDC_E_NULL;
    }
    st = hdc_config_validate(cfg);
    if (st != HDC_OK) {
        return st;
    }
    if (!same_structure(&ctl->cfg, cfg)) {
        return HDC_E_RETUNE;
    }
    ctl->cfg = *cfg;
    return HDC_OK;
}

hdc_status hdc_controller_init(hdc_controller *ctl, const hdc_config *cfg,
                               const hdc_measurement *initial)
{
    hdc_status st;
    unsigned i;
    if ((ctl == NULL) || (cfg == NULL) || (initial == NULL)) {
        return HDC_E_NULL;
    }
    st = hdc_config_validate(cfg);
    if (st != HDC_OK) {
        return st;
    }
    ctl->cfg = *cfg;
    ctl->n_joints = hdc_arm_joint_count(&cfg->arm);
    ctl->task_dim = hdc_arm_task_dim(&cfg->arm);
    if (!measurement_finite(ctl, initial)) {
        return HDC_E_NOT_FINITE;
    }
    ctl->t_joint = hdc_config_joint_period(cfg);
    ctl->joint_ticks = 0U;
    ctl->task_ticks = 0U;
    reset_axes(ctl);
    zero(ctl->v_task, HDC_MAX_TASK_DIM);
    zero(ctl->f_task, HDC_MAX_TASK_DIM);
    zero(ctl->force_error, HDC_MAX_TASK_DIM);
    zero(ctl->velocity_error, HDC_MAX_TASK_DIM);
    zero(ctl->a_task, HDC_MAX_TASK_DIM);
    zero(ctl->f_desired_base, HDC_MAX_TASK_DIM);
    zero(ctl->qdd_pending, HDC_MAX_JOINTS);
    zero(ctl->a_pending, HDC_MAX_TASK_DIM);
    zero(ctl->a_desired, HDC_MAX_TASK_DIM);
    zero(ctl->qdd_desired, HDC_MAX_JOINTS);
    zero(ctl->sigma, HDC_MAX_JOINTS);
    zero(ctl->u0, HDC_MAX_JOINTS);
    zero(ctl->tau, HDC_MAX_JOINTS);
    ctl->pending = false;
    ctl->pending_ticks = 0U;
    ctl->flags_seen = 0U;
    for (i = 0U; i < (unsigned)HDC_MAX_JOINTS; ++i) {
        ctl->qd_desired[i] = (i < ctl->n_joints) ? initial->qd[i] : HDC_R(0.0);
    }
    hdc_arm_forward(&cfg->arm, initial->q, initial->qd, &ctl->kin);
    if (hdc_task_frame_compute(&cfg->surface, ctl->kin.tip, &ctl->frame) != HDC_OK) {
        return HDC_E_SURFACE;
    }
    return HDC_OK;
}

/* The scalar law of one task axis: returns the task acceleration it asks for. */
static real_t axis_law(hdc_controller *ctl, unsigned axis, const hdc_setpoint *sp)
{
    const hdc_config *cfg = &ctl->cfg;
    const bool force_axis = (cfg->force_axes & (1U << axis)) != 0U;
    hdc_axis_state *st = &ctl->axis[axis];
    if (force_axis) {
        /* beta-dot: the tip velocity along this axis */
        if (cfg->law == HDC_LAW_DEADBEAT) {
            return hdc_deadbeat_force_step(&cfg->force, &st->deadbeat_force, cfg->ts,
                                           sp->force[axis], ctl->f_task[axis],
                                           ctl->v_task[axis]);
        }
        return hdc_continuous_force_step(&cfg->continuous_force, &st->continuous, cfg->ts,
                                         sp->force[axis], ctl->f_task[axis], ctl->v_task[axis]);
    }
    if (cfg->law == HDC_LAW_DEADBEAT) {
        return hdc_deadbeat_velocity_step(&cfg->velocity, &st->deadbeat_velocity, cfg->ts,
                                          ctl->velocity_error[axis]);
    }
    return hdc_continuous_velocity_step(&cfg->continuous_velocity, &st->continuous, cfg->ts,
                                        ctl->velocity_error[axis]);
}

void hdc_controller_task_tick(hdc_controller *ctl, const hdc_measurement *meas,
                              const hdc_setpoint *sp, uint32_t *flags)
{
    const hdc_config *cfg = &ctl->cfg;
    real_t v_base[HDC_MAX_TASK_DIM];
    real_t f_sel[HDC_MAX_TASK_DIM];
    unsigned i;

    hdc_arm_forward(&cfg->arm, meas->q, meas->qd, &ctl->kin);
    hdc_mat_vec(ctl->task_dim, ctl->n_joints, &ctl->kin.jac, meas->qd, v_base); /* r-dot = J q-dot */
    if (hdc_task_frame_compute(&cfg->surface, ctl->kin.tip, &ctl->frame) != HDC_OK) {
        /* no normal to work with: ask for no task acceleration, keep the last frame */
        *flags |= (uint32_t)HDC_FLAG_FRAME_UNDEFINED;
        zero(ctl->a_task, ctl->task_dim);
    } else {
        hdc_task_frame_to_task(&ctl->frame, v_base, ctl->v_task);
        hdc_task_frame_to_task(&ctl->frame, meas->force, ctl->f_task);
        hdc_task_errors(cfg->force_axes, ctl->task_dim, sp->force, ctl->f_task, sp->velocity,
                        ctl->v_task, ctl->force_error, ctl->velocity_error);
        for (i = 0U; i < ctl->task_dim; ++i) {
            ctl->a_task[i] = axis_law(ctl, i, sp); /* merged componentwise into 1a_d */
            f_sel[i] = ((cfg->force_axes & (1U << i)) != 0U) ? sp->force[i] : HDC_R(0.0);
        }
        hdc_task_frame_to_base(&ctl->frame, f_sel, ctl->f_desired_base);
    }
    for (i = 0U; i < ctl->task_dim; ++i) {
        ctl->a_pending[i] = ctl->a_task[i];
    }
    if (hdc_task_to_joint(ctl->n_joints, &ctl->kin, &ctl->frame, ctl->a_task, v_base,
                          cfg->curvature_compensation, &cfg->singularity, ctl->qdd_pending)) {
        *flags |= (uint32_t)HDC_FLAG_SINGULARITY_DAMPED;
    }
    ctl->pending = true;
    ctl->pending_ticks = cfg->task_delay_ticks;
    ctl->task_ticks++;
}

void hdc_controller_apply_due_output(hdc_controller *ctl)
{
    unsigned i;
    if (ctl->pending && (ctl->pending_ticks == 0U)) {
        for (i = 0U; i < ctl->n_joints; ++i) {
            ctl->qdd_desired[i] = ctl->qdd_pending[i];
        }
        for (i = 0U; i < ctl->task_dim; ++i) {
            ctl->a_desired[i] = ctl->a_pending[i];
        }
        ctl->pending = false;
    }
}

void hdc_controller_joint_tick(hdc_controller *ctl, const hdc_measurement *meas,
                               hdc_command *cmd)
{
    const hdc_config *cfg = &ctl->cfg;
    const unsigned n = ctl->n_joints;
    real_t us[HDC_MAX_JOINTS];
    hdc_mat b_full;
    unsigned i;

    if (cfg->joint_rate_mapping) {
        /* eq. (9) again with this tick's kinematics: the held task acceleration is realised */
        hdc_arm_kinematics kin;
        hdc_task_frame frame;
        real_t v_base[HDC_MAX_TASK_DIM];
        hdc_arm_forward(&cfg->arm, meas->q, meas->qd, &kin);
        hdc_mat_vec(ctl->task_dim, n, &kin.jac, meas->qd, v_base);
        if (hdc_task_frame_compute(&cfg->surface, kin.tip, &frame) == HDC_OK) {
            if (hdc_task_to_joint(n, &kin, &frame, ctl->a_desired, v_base,
                                  cfg->curvature_compensation, &cfg->singularity,
                                  ctl->qdd_desired)) {
                cmd->flags |= (uint32_t)HDC_FLAG_SINGULARITY_DAMPED;
            }
        }
    }
    hdc_sliding_surface(n, meas->qd, ctl->qd_desired, ctl->sigma); /* (11) */
    hdc_sliding_switching_term(&cfg->sliding, n, ctl->sigma, us);  /* (16) */
    if (cfg->nominal == HDC_NOMINAL_FULL) {
        /* (13) with the full nominal model: u0 = n0 - J^T F_d + B(q) q-ddot_d */
        hdc_arm_kinematics kin;
        real_t n0[HDC_MAX_JOINTS];
        real_t jt_fd[HDC_MAX_JOINTS];
        hdc_arm_dynamics(&cfg->arm, meas->q, meas->qd, &b_full, n0);
        hdc_arm_forward(&cfg->arm, meas->q, meas->qd, &kin);
        hdc_mat_t_vec(ctl->task_dim, n, &kin.jac, ctl->f_desired_base, jt_fd);
        hdc_mat_vec(n, n, &b_full, ctl->qdd_desired, ctl->u0);
        for (i = 0U; i < n; ++i) {
            ctl->u0[i] += n0[i] - jt_fd[i];
        }
        cmd->saturated = hdc_sliding_torque(&cfg->sliding, n, ctl->u0, us, &b_full, cmd->tau);
    } else {
        /* (13) as in Section 5: constant diagonal B0, n0 = 0, no F_d term */
        for (i = 0U; i < n; ++i) {
            ctl->u0[i] = cfg->sliding.b0[i] * ctl->qdd_desired[i];
        }
        cmd->saturated = hdc_sliding_torque(&cfg->sliding, n, ctl->u0, us, NULL, cmd->tau);
    }
    if (!hdc_all_finite(cmd->tau, n)) {
        zero(cmd->tau, n);
        cmd->flags |= (uint32_t)HDC_FLAG_OUTPUT_NOT_FINITE;
    }
    for (i = 0U; i < n; ++i) {
        ctl->tau[i] = cmd->tau[i];
        /* q-dot_d(t) between task ticks: integral of the held q-ddot_d */
        ctl->qd_desired[i] += ctl->qdd_desired[i] * ctl->t_joint;
    }
}

hdc_status hdc_controller_step(hdc_controller *ctl, const hdc_measurement *meas,
                               const hdc_setpoint *sp, hdc_command *cmd)
{
    unsigned i;
    if ((ctl == NULL) || (meas == NULL) || (sp == NULL) || (cmd == NULL)) {
        return HDC_E_NULL;
    }
    cmd->flags = 0U;
    cmd->saturated = 0U;
    if (!measurement_finite(ctl, meas) || !hdc_all_finite(sp->force, ctl->task_dim)
        || !hdc_all_finite(sp->velocity, ctl->task_dim)) {
        for (i = 0U; i < ctl->n_joints; ++i) {
            cmd->tau[i] = HDC_R(0.0);
        }
        cmd->flags = (uint32_t)HDC_FLAG_INPUT_REJECTED;
        ctl->flags_seen |= cmd->flags;
        return HDC_E_NOT_FINITE;
    }
    /* order: a due output first, then a new task tick (its output is due after the delay,
     * at once when the delay is 0), then the joint loop; see the delay-line tests */
    hdc_controller_apply_due_output(ctl);
    if ((ctl->joint_ticks % ctl->cfg.joint_ratio) == 0U) {
        hdc_controller_task_tick(ctl, meas, sp, &cmd->flags);
        cmd->flags |= (uint32_t)HDC_FLAG_TASK_TICK;
    }
    hdc_controller_apply_due_output(ctl);
    hdc_controller_joint_tick(ctl, meas, cmd);
    if (ctl->pending && (ctl->pending_ticks > 0U)) {
        ctl->pending_ticks--;
    }
    ctl->joint_ticks++;
    ctl->flags_seen |= cmd->flags;
    return HDC_OK;
}

hdc_status hdc_controller_hold(hdc_controller *ctl, hdc_command *cmd)
{
    unsigned i;
    if ((ctl == NULL) || (cmd == NULL)) {
        return HDC_E_NULL;
    }
    cmd->flags = 0U;
    cmd->saturated = 0U;
    hdc_controller_apply_due_output(ctl);
    for (i = 0U; i < ctl->n_joints; ++i) {
        /* the held torque obeys today's tau_max: a live retune may have lowered it */
        const real_t lim = ctl->cfg.sliding.tau_max[i];
        cmd->tau[i] = hdc_clamp(ctl->tau[i], -lim, lim);
        if (cmd->tau[i] != ctl->tau[i]) {
            cmd->saturated |= (uint32_t)1U << i;
        }
        ctl->qd_desired[i] += ctl->qdd_desired[i] * ctl->t_joint;
    }
    if (ctl->pending && (ctl->pending_ticks > 0U)) {
        ctl->pending_ticks--;
    }
    ctl->joint_ticks++;
    return HDC_OK;
}
