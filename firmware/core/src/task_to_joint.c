#include "hdc/task_to_joint.h"

#include "hdc/small_matrix.h"

bool hdc_task_to_joint(unsigned n_joints, const hdc_arm_kinematics *kin,
                       const hdc_task_frame *frame, const real_t a_task[],
                       const real_t v_base[], bool curvature_compensation,
                       const hdc_singularity_params *singularity, real_t qdd[])
{
    real_t a_eff[2];
    real_t w[HDC_MAX_JOINTS];
    hdc_mat jjt;
    real_t y[HDC_MAX_JOINTS];
    real_t det = HDC_R(0.0);
    real_t manip;
    bool damped = false;
    unsigned i;
    unsigned j;
    unsigned k;

    for (i = 0U; i < n_joints; ++i) {
        y[i] = HDC_R(0.0);
    }
    a_eff[0] = a_task[0];
    a_eff[1] = a_task[1];
    if (curvature_compensation) {
        real_t term[2];
        hdc_task_frame_rotation_rate_term(frame, v_base, term);
        a_eff[0] -= term[0];
        a_eff[1] -= term[1];
    }
    hdc_task_frame_to_base(frame, a_eff, w); /* R^T [a_d - R-dot r-dot] */
    for (i = 0U; i < n_joints; ++i) {
        w[i] -= kin->jdot_qdot[i];
    }

    /* J J^T, whose determinant is (det J)^2 for a square J */
    for (i = 0U; i < n_joints; ++i) {
        for (j = 0U; j < n_joints; ++j) {
            real_t acc = HDC_R(0.0);
            for (k = 0U; k < n_joints; ++k) {
                acc += kin->jac.e[i][k] * kin->jac.e[j][k];
            }
            jjt.e[i][j] = acc;
        }
    }
    if (hdc_mat_solve(n_joints, &jjt, w, y, &det) != 0) {
        det = HDC_R(0.0);
    }
    manip = hdc_sqrt(hdc_abs(det));
    if (manip < singularity->manipulability_threshold) {
        const real_t ratio = HDC_R(1.0) - (manip / singularity->manipulability_threshold);
        const real_t lambda2 = singularity->damping_max * singularity->damping_max * ratio * ratio;
        for (i = 0U; i < n_joints; ++i) {
            jjt.e[i][i] += lambda2;
        }
        if (hdc_mat_solve(n_joints, &jjt, w, y, &det) != 0) {
            /* only reachable with lambda_max = 0 at an exact singularity: command nothing */
            for (i = 0U; i < n_joints; ++i) {
                y[i] = HDC_R(0.0);
            }
        }
        damped = true;
    }
    /* q-ddot = J^T (J J^T + lambda^2 I)^-1 w, which is J^-1 w when lambda = 0 */
    hdc_mat_t_vec(n_joints, n_joints, &kin->jac, y, qdd);
    return damped;
}
