/* The planar two-link arm with rotary joints (the paper's Section 5 arm).
 * q1 from the base x axis, q2 relative to link 1, both counter-clockwise; gravity along -y. */
#ifndef HDC_PLANAR_2R_H
#define HDC_PLANAR_2R_H

#include "hdc/arm_model.h"

void hdc_planar_2r_forward(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                           hdc_arm_kinematics *out);
void hdc_planar_2r_dynamics(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                            hdc_mat *b, real_t n[]);

#endif
