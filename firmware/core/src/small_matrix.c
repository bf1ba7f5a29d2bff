#include "hdc/small_matrix.h"

#include <stddef.h>

void hdc_mat_vec(unsigned rows, unsigned cols, const hdc_mat *a, const real_t x[], real_t y[])
{
    unsigned i;
    unsigned j;
    for (i = 0U; i < rows; ++i) {
        real_t acc = HDC_R(0.0);
        for (j = 0U; j < cols; ++j) {
            acc += a->e[i][j] * x[j];
        }
        y[i] = acc;
    }
}

void hdc_mat_t_vec(unsigned rows, unsigned cols, const hdc_mat *a, const real_t x[],
                   real_t y[])
{
    unsigned i;
    unsigned j;
    for (j = 0U; j < cols; ++j) {
        real_t acc = HDC_R(0.0);
        for (i = 0U; i < rows; ++i) {
            acc += a->e[i][j] * x[i];
        }
        y[j] = acc;
    }
}

int hdc_mat_solve(unsigned n, const hdc_mat *a, const real_t b[], real_t x[], real_t *det)
{
    real_t m[HDC_MAX_JOINTS][HDC_MAX_JOINTS];
    real_t rhs[HDC_MAX_JOINTS];
    real_t d = HDC_R(1.0);
    unsigned i;
    unsigned j;
    unsigned k;

    if ((n == 0U) || (n > (unsigned)HDC_MAX_JOINTS)) {
        return -1;
    }
    for (i = 0U; i < n; ++i) {
        for (j = 0U; j < n; ++j) {
            m[i][j] = a->e[i][j];
        }
        rhs[i] = b[i];
    }
    for (k = 0U; k < n; ++k) {
        unsigned piv = k;
        for (i = k + 1U; i < n; ++i) {
            if (hdc_abs(m[i][k]) > hdc_abs(m[piv][k])) {
                piv = i;
            }
        }
        if (m[piv][k] == HDC_R(0.0)) {
            return -1;
        }
        if (piv != k) {
            for (j = 0U; j < n; ++j) {
                const real_t t = m[k][j];
                m[k][j] = m[piv][j];
                m[piv][j] = t;
            }
            {
                const real_t t = rhs[k];
                rhs[k] = rhs[piv];
                rhs[piv] = t;
            }
            d = -d;
        }
        d *= m[k][k];
        for (i = k + 1U; i < n; ++i) {
            const real_t f = m[i][k] / m[k][k];
            for (j = k; j < n; ++j) {
                m[i][j] -= f * m[k][j];
            }
            rhs[i] -= f * rhs[k];
        }
    }
    /* back substitution, rows n-1 down to 0 */
    for (k = n; k > 0U; --k) {
        real_t acc;
        i = k - 1U;
        acc = rhs[i];
        for (j = i + 1U; j < n; ++j) {
            acc -= m[i][j] * x[j];
        }
        x[i] = acc / m[i][i];
    }
    if (det != NULL) {
        *det = d;
    }
    return 0;
}
