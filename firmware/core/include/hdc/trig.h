/* Sine and cosine of the core, independent of the platform's libm.
 *
 * Why not sinf/cosf: newlib's cost about 1,000 instructions a call on the Cortex-M4F and its
 * results differ from glibc's in the last bit, so the target and the native build would not
 * compute the same torques. This is a Cody-Waite reduction to [-pi/4, pi/4] and Horner
 * polynomials, using only + - * and conversions, which IEEE 754 rounds identically everywhere
 * (with -ffp-contract=off).
 *
 * Accuracy (measured by tests/core/test_trig.py against double-precision libm over
 * |x| <= 64 rad): float build, absolute error <= 1.2e-7; double build, <= 4e-16.
 * Arguments beyond |x| = 2^11 * pi/2 lose accuracy in the reduction; joint angles never get
 * there, and the controller rejects non-finite inputs before calling this. */
#ifndef HDC_TRIG_H
#define HDC_TRIG_H

#include "hdc/real.h"

/* *s = sin(x), *c = cos(x). */
void hdc_sincos(real_t x, real_t *s, real_t *c);

#endif
