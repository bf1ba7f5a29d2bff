/* The arm as the controller knows it: kinematics for eqs. (8)-(9) and the nominal rigid-body
 * model B(q), n(q, q-dot) of eq. (1) for the full-model choice of u0 in eq. (13).
 *
 * One entry point per question, dispatched on the arm's kind, so a third joint or a spatial
 * arm is a new kind and a new source file beside planar_2r.c, not a change to the loops. */
#ifndef HDC_ARM_MODEL_H
#define HDC_ARM_MODEL_H

#include "hdc/real.h"
#include "hdc/small_matrix.h"
#include "hdc/status.h"

typedef enum {
    HDC_ARM_PLANAR_2R = 0 /* two rotary joints in a vertical plane, links as uniform rods */
} hdc_arm_kind;

typedef struct {
    hdc_arm_kind kind;
    real_t length[HDC_MAX_JOINTS]; /* link lengths, m */
    real_t mass[HDC_MAX_JOINTS];   /* link masses, kg (uniform slender rods) */
    real_t payload_mass;           /* point mass at the tip, kg */
    real_t gravity;                /* m/s^2, acting along -y of the base frame */
} hdc_arm_params;

/* Tip position r = f(q), Jacobian J(q) and the velocity-product term J-dot(q, q-dot) q-dot of
 * eq. (8), in the base frame. Rows: task_dim, columns: joint count. */
typedef struct {
    real_t tip[HDC_MAX_TASK_DIM];
    hdc_mat jac; /* task_dim x joint count; HDC_MAX_TASK_DIM <= HDC_MAX_JOINTS */
    real_t jdot_qdot[HDC_MAX_TASK_DIM];
} hdc_arm_kinematics;

hdc_status hdc_arm_validate(const hdc_arm_params *arm);
unsigned hdc_arm_joint_count(const hdc_arm_params *arm);
unsigned hdc_arm_task_dim(const hdc_arm_params *arm);

void hdc_arm_forward(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                     hdc_arm_kinematics *out);

/* Nominal inertia matrix B(q) and n(q, q-dot) (Coriolis, centrifugal and gravity) of eq. (1). */
void hdc_arm_dynamics(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                      hdc_mat *b, real_t n[]);

#endif
