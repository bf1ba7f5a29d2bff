/* Task acceleration to joint acceleration, eq. (9), for a square arm (M = N, T = I planar):
 *     q-ddot_d = J^-1 { R^T [ a_d - R-dot r-dot ] - J-dot q-dot }
 * The curvature term R-dot r-dot is switchable: the paper's simulation leaves it out and lets
 * the force integral K_f4 absorb the centripetal error.
 *
 * Near a singularity J^-1 is replaced by the damped least-squares inverse
 * J^T (J J^T + lambda^2 I)^-1 with lambda^2 = lambda_max^2 (1 - w/w0)^2 when the
 * manipulability w = |det J| falls below w0 (variable damping, Nakamura-Hanafusa). Why not a
 * fault: the arm is in contact and pressing; dropping to zero torque mid-task lets it fall
 * onto the surface, while the damped inverse keeps the joint accelerations bounded (at most
 * about |w|/lambda) and exact away from the singular region. The flag it returns is
 * reported in the drive's status so the supervisor can stop the task if it persists. */
#ifndef HDC_TASK_TO_JOINT_H
#define HDC_TASK_TO_JOINT_H

#include <stdbool.h>

#include "hdc/arm_model.h"
#include "hdc/real.h"
#include "hdc/task_frame.h"

typedef struct {
    real_t manipulability_threshold; /* w0 = |det J| below which damping starts, m^2 */
    real_t damping_max;              /* lambda_max, m */
} hdc_singularity_params;

/* Returns true when the damped inverse was used. */
bool hdc_task_to_joint(unsigned n_joints, const hdc_arm_kinematics *kin,
                       const hdc_task_frame *frame, const real_t a_task[],
                       const real_t v_base[], bool curvature_compensation,
                       const hdc_singularity_params *singularity, real_t qdd[]);

#endif
