#include "hdc/planar_2r.h"

#include "hdc/trig.h"

void hdc_planar_2r_forward(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                           hdc_arm_kinematics *out)
{
    const real_t l1 = arm->length[0];
    const real_t l2 = arm->length[1];
    real_t s1;
    real_t c1;
    real_t s12;
    real_t c12;
    hdc_sincos(q[0], &s1, &c1);
    hdc_sincos(q[0] + q[1], &s12, &c12);
    {
        const real_t w1 = qd[0];
        const real_t w12 = qd[0] + qd[1];
        out->tip[0] = (l1 * c1) + (l2 * c12);
        out->tip[1] = (l1 * s1) + (l2 * s12);
        out->jac.e[0][0] = (-l1 * s1) - (l2 * s12);
        out->jac.e[0][1] = -l2 * s12;
        out->jac.e[1][0] = (l1 * c1) + (l2 * c12);
        out->jac.e[1][1] = l2 * c12;
        /* J-dot q-dot: the centripetal accelerations of the two links, eq. (8) */
        out->jdot_qdot[0] = (-l1 * c1 * w1 * w1) - (l2 * c12 * w12 * w12);
        out->jdot_qdot[1] = (-l1 * s1 * w1 * w1) - (l2 * s12 * w12 * w12);
    }
}

void hdc_planar_2r_dynamics(const hdc_arm_params *arm, const real_t q[], const real_t qd[],
                            hdc_mat *b, real_t n[])
{
    const real_t l1 = arm->length[0];
    const real_t l2 = arm->length[1];
    const real_t m1 = arm->mass[0];
    const real_t m2 = arm->mass[1];
    const real_t mp = arm->payload_mass;
    const real_t g = arm->gravity;
    const real_t lc1 = HDC_R(0.5) * l1;
    const real_t lc2 = HDC_R(0.5) * l2;
    const real_t i1 = m1 * l1 * l1 / HDC_R(12.0);
    const real_t i2 = m2 * l2 * l2 / HDC_R(12.0);
    real_t s1;
    real_t c1;
    real_t s2;
    real_t c2;
    real_t s12;
    real_t c12;
    hdc_sincos(q[0], &s1, &c1);
    hdc_sincos(q[1], &s2, &c2);
    hdc_sincos(q[0] + q[1], &s12, &c12);
    (void)s1;
    (void)s12;
    {
        /* Link 2 and the payload seen from joint 2: first moment and the coupling term. */
        const real_t m2_moment = (m2 * lc2) + (mp * l2);
        const real_t coupling = l1 * m2_moment; /* h in B12 = B22 + h cos q2 */
        const real_t b22 = i2 + (m2 * lc2 * lc2) + (mp * l2 * l2);
        const real_t b11 = i1 + (m1 * lc1 * lc1) + ((m2 + mp) * l1 * l1) + b22
                           + (HDC_R(2.0) * coupling * c2);
        const real_t b12 = b22 + (coupling * c2);
        const real_t hs = coupling * s2;
        b->e[0][0] = b11;
        b->e[0][1] = b12;
        b->e[1][0] = b12;
        b->e[1][1] = b22;
        /* Coriolis/centrifugal terms plus gravity (g along -y) */
        n[0] = (-hs * ((HDC_R(2.0) * qd[0] * qd[1]) + (qd[1] * qd[1])))
               + (((m1 * lc1) + ((m2 + mp) * l1)) * g * c1) + (m2_moment * g * c12);
        n[1] = (hs * qd[0] * qd[0]) + (m2_moment * g * c12);
    }
}
