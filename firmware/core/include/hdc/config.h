/* Every parameter of the control core in one validated struct.
 *
 * hdc_config_paper_defaults() fills the paper's Section 5 configuration with the gains derived
 * from Ts and k*; any field may then be overridden, and hdc_config_derive_gains() recomputes
 * the derived ones after Ts, k*, rho or B0 change. hdc_config_validate() rejects an invalid
 * set with the code of the first problem found; nothing is clamped silently. */
#ifndef HDC_CONFIG_H
#define HDC_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include "hdc/arm_model.h"
#include "hdc/continuous_laws.h"
#include "hdc/deadbeat_force.h"
#include "hdc/deadbeat_velocity.h"
#include "hdc/real.h"
#include "hdc/sliding_mode.h"
#include "hdc/status.h"
#include "hdc/task_frame.h"
#include "hdc/task_to_joint.h"

typedef enum {
    HDC_LAW_DEADBEAT = 0,  /* Section 4.2: discrete dead-beat designs (19), (26) */
    HDC_LAW_CONTINUOUS = 1 /* discretised continuous-time laws, eq. (23) and proportional */
} hdc_task_law;

typedef struct {
    /* Rates */
    real_t ts;                 /* task period Ts, s */
    uint16_t joint_ratio;      /* joint ticks per task tick (joint period = Ts / ratio) */
    uint16_t task_delay_ticks; /* joint ticks from a task computation to its use (Tr) */

    /* Geometry and task */
    hdc_arm_params arm;        /* nominal arm: kinematics, and the full model of u0 */
    hdc_surface surface;
    uint8_t force_axes;        /* Sigma of eqs. (4)-(5): bit i = task axis i force controlled */
    hdc_task_law law;
    bool curvature_compensation; /* the R-dot r-dot term of eq. (9) */
    /* Where eq. (9) is evaluated: false (the paper's timing) maps the task acceleration to
     * q-ddot_d once per task tick, held in joint space; true holds the task acceleration and
     * re-maps it every joint tick with that tick's J(q), J-dot q-dot and frame, so the arm
     * realises a held *task* acceleration, which is what the dead-beat designs assume. */
    bool joint_rate_mapping;

    /* Task-space laws */
    real_t force_integral_weight;  /* c = K_f4 Ts^3 used by derive_gains */
    hdc_deadbeat_force_gains force;
    hdc_deadbeat_velocity_gains velocity;
    hdc_continuous_force_gains continuous_force;
    hdc_continuous_velocity_gains continuous_velocity;

    /* Joint-space sliding loop */
    hdc_nominal_model nominal;
    hdc_sliding_params sliding;
    real_t boundary_layer_margin; /* phi_i = margin rho_i T_joint / B0_ii; 0 = relay */

    hdc_singularity_params singularity;
} hdc_config;

void hdc_config_paper_defaults(hdc_config *cfg);

/* K_v1, K_v2 (19), K_f1..K_f4 (26) from Ts, c and k*; phi_i from rho_i, B0_ii, T_joint. */
void hdc_config_derive_gains(hdc_config *cfg);

/* B0 = diag B(q_ref) of the nominal arm model: the constant diagonal inertia of Section 5. */
hdc_status hdc_config_b0_from_model(hdc_config *cfg, const real_t q_ref[]);

hdc_status hdc_config_validate(const hdc_config *cfg);

real_t hdc_config_joint_period(const hdc_config *cfg);

#endif
