#include "hdc/trig.h"

#if defined(HDC_REAL_DOUBLE) && HDC_REAL_DOUBLE
/* fdlibm's split of pi/2: PIO2_1 has 33 significant bits, so k * PIO2_1 is exact. */
#define PIO2_1 HDC_R(1.57079632673412561417e+00)
#define PIO2_2 HDC_R(6.07710050650619224932e-11)
#define PIO2_3 HDC_R(0.0)
#else
/* pi/2 = PIO2_1 + PIO2_2 + PIO2_3 with 8 and 12 significant bits in the first two, so their
 * products with |k| < 2^11 are exact in float. */
#define PIO2_1 HDC_R(1.5703125)
#define PIO2_2 HDC_R(4.838705062866211e-4)
#define PIO2_3 HDC_R(-4.371138828673793e-8)
#endif
#define TWO_OVER_PI HDC_R(0.636619772367581343076)

/* Taylor coefficients; on |r| <= pi/4 the truncation error is below the type's rounding. */
static real_t sin_poly(real_t r)
{
    const real_t r2 = r * r;
#if defined(HDC_REAL_DOUBLE) && HDC_REAL_DOUBLE
    real_t p = HDC_R(-7.6471637318198164759e-13); /* -1/15! */
    p = (p * r2) + HDC_R(1.6059043836821614599e-10); /* 1/13! */
    p = (p * r2) + HDC_R(-2.5052108385441718775e-8); /* -1/11! */
    p = (p * r2) + HDC_R(2.7557319223985890653e-6);  /* 1/9! */
#else
    real_t p = HDC_R(2.7557319223985890653e-6); /* 1/9! */
#endif
    p = (p * r2) + HDC_R(-1.9841269841269841270e-4); /* -1/7! */
    p = (p * r2) + HDC_R(8.3333333333333333333e-3);  /* 1/5! */
    p = (p * r2) + HDC_R(-1.6666666666666666667e-1); /* -1/3! */
    return r + (r * r2 * p);
}

static real_t cos_poly(real_t r)
{
    const real_t r2 = r * r;
#if defined(HDC_REAL_DOUBLE) && HDC_REAL_DOUBLE
    real_t p = HDC_R(4.7794773323873852974e-14);  /* 1/16! */
    p = (p * r2) + HDC_R(-1.1470745597729724714e-11); /* -1/14! */
    p = (p * r2) + HDC_R(2.0876756987868098979e-9);   /* 1/12! */
    p = (p * r2) + HDC_R(-2.7557319223985890653e-7);  /* -1/10! */
#else
    real_t p = HDC_R(-2.7557319223985890653e-7); /* -1/10! */
#endif
    p = (p * r2) + HDC_R(2.4801587301587301587e-5);  /* 1/8! */
    p = (p * r2) + HDC_R(-1.3888888888888888889e-3); /* -1/6! */
    p = (p * r2) + HDC_R(4.1666666666666666667e-2);  /* 1/4! */
    p = (p * r2) + HDC_R(-0.5);
    return HDC_R(1.0) + (r2 * p);
}

void hdc_sincos(real_t x, real_t *s, real_t *c)
{
    const real_t y = x * TWO_OVER_PI;
    /* round to nearest without libm: truncation of y +- 0.5 */
    const long k = (long)((y >= HDC_R(0.0)) ? (y + HDC_R(0.5)) : (y - HDC_R(0.5)));
    const real_t kr = (real_t)k;
    const real_t r = ((x - (kr * PIO2_1)) - (kr * PIO2_2)) - (kr * PIO2_3);
    const real_t sr = sin_poly(r);
    const real_t cr = cos_poly(r);
    switch ((unsigned long)k & 3UL) {
    case 0UL: *s = sr;  *c = cr;  break;
    case 1UL: *s = cr;  *c = -sr; break;
    case 2UL: *s = -sr; *c = -cr; break;
    default:  *s = -cr; *c = sr;  break;
    }
}
