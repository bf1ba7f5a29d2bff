/* Dense linear algebra on the core's small fixed-size matrices (n <= HDC_MAX_JOINTS).
 * A matrix is a struct around row-major storage (so const-correct passing works in C99);
 * only the leading block is used. No allocation: the solver works on a stack copy. */
#ifndef HDC_SMALL_MATRIX_H
#define HDC_SMALL_MATRIX_H

#include "hdc/real.h"

typedef struct {
    real_t e[HDC_MAX_JOINTS][HDC_MAX_JOINTS];
} hdc_mat;

/* y = A x for the leading rows x cols block. */
void hdc_mat_vec(unsigned rows, unsigned cols, const hdc_mat *a, const real_t x[], real_t y[]);

/* y = A^T x for a rows x cols A (y has cols entries). */
void hdc_mat_t_vec(unsigned rows, unsigned cols, const hdc_mat *a, const real_t x[],
                   real_t y[]);

/* Solve A x = b by Gaussian elimination with partial pivoting; *det gets det(A).
 * Returns 0 on success, -1 if n is out of range or a pivot is exactly zero (x untouched). */
int hdc_mat_solve(unsigned n, const hdc_mat *a, const real_t b[], real_t x[], real_t *det);

#endif
