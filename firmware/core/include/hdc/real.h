/* The number type of the control core.
 *
 * float32 on the target (Cortex-M4F single-precision FPU); the same sources build in double
 * (-DHDC_REAL_DOUBLE=1) as a numerical reference. Literals go through HDC_R() so a float build
 * never promotes silently to double (-Wdouble-promotion is an error). */
#ifndef HDC_REAL_H
#define HDC_REAL_H

#if defined(HDC_REAL_DOUBLE) && HDC_REAL_DOUBLE
typedef double real_t;
#define HDC_R(x) (x)
#else
typedef float real_t;
#define HDC_R(x) (x##f)
#endif

/* Array bounds of the core. The planar 2R arm uses 2 of each; a spatial 6-joint arm fits. */
#define HDC_MAX_JOINTS 6
#define HDC_MAX_TASK_DIM 6

#ifndef HDC_CDEF
#include <math.h>

/* IEEE 754 square root is correctly rounded on every platform (VSQRT.F32 on the M4F). */
#if defined(HDC_REAL_DOUBLE) && HDC_REAL_DOUBLE
static inline real_t hdc_sqrt(real_t v) { return sqrt(v); }
#else
static inline real_t hdc_sqrt(real_t v) { return sqrtf(v); }
#endif

/* True unless v is NaN or infinite; without libm, and exact under IEEE 754 (no -ffast-math). */
static inline int hdc_is_finite(real_t v) { return (v == v) && ((v - v) == HDC_R(0.0)); }

/* True unless one of the count values is NaN or infinite. */
static inline int hdc_all_finite(const real_t *v, unsigned count)
{
    unsigned i;
    for (i = 0U; i < count; ++i) {
        if (!hdc_is_finite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static inline real_t hdc_abs(real_t v) { return (v < HDC_R(0.0)) ? -v : v; }

static inline real_t hdc_clamp(real_t v, real_t lo, real_t hi)
{
    return (v < lo) ? lo : ((v > hi) ? hi : v);
}
#endif

#endif
