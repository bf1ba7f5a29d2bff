#include "hdc/arm_model.h"

#include "hdc/planar_2r.h"

#include <stddef.h>

hdc_status hdc_arm_validate(const hdc_arm_params *arm)
{
    unsigned i;
    if (arm == NULL) {
        return HDC_E_NULL;
    }
    if (arm->kind != HDC_ARM_PLANAR_2R) {
        return HDC_E_ARM;
    }
    for (i = 0U; i < hdc_arm_joint_count(arm); ++i) {
        if (!hdc_is_finite(arm->length[i]) || !hdc_is_finite(arm->mass[i])) {
            return HDC_E_NOT_FINITE;
        }
        if ((arm->length[i] <= HDC_R(0.0)) || (arm->length[i] > HDC_R(10.0))
            || (arm->mass[i] < HDC_R(0.0)) || (arm->mass[i] > HDC_R(1000.0))) {
            return HDC_E_ARM;
        }
    }
    if (!hdc_is_finite(arm->payload_mass) || !hdc_is_finite(arm->gravity)) {
        return HDC_E_NOT_FINITE;
    }
    if ((arm->payload_mass < HDC_R(0.0)) || (arm->payload_mass > HDC_R(1000.0))
        || (arm->gravity < HDC_R(0.0)) || (arm->gravity > HDC_R(100.0))) {
        return HDC_E_ARM;
    }
    return HDC_OK;
}

unsigned hdc_arm_joint_count(const hdc_arm_params *arm)
{
    return (arm->kind == HDC_ARM_PLANAR_2R) ? 2U : 0U;
}

unsigned hdc_arm_task_dim(const hdc_arm_params *arm)
{
    return (arm->kind == HDC_ARM_PLANAR_2R) ? 2U : 0U;
}

/* The planar 2R arm is the one kind (hdc_arm_validate refuses any other), so the model
 * functions call it directly; a second kind adds a switch on arm->kind here. */
void hdc_arm_forward(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                     hdc_arm_kinematics *out)
{
    hdc_planar_2r_forward(arm, q, qd, out);
}

void hdc_arm_dynamics(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                      hdc_mat *b, real_t n[])
{
    hdc_planar_2r_dynamics(arm, q, qd, b, n);
}
