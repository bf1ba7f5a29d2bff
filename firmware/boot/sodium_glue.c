/* The three helpers the vendored libsodium subset needs from sodium/utils.c, which is not
 * vendored (it is platform code: mlock, malloc'd guarded pages, getrandom). Same contracts as
 * libsodium's: memzero is not optimised away, memcmp and is_zero take time independent of
 * the data (no early exit), as the verify path expects. */
#include <stddef.h>

#include "utils.h"

void sodium_memzero(void *const pnt, const size_t len)
{
    volatile unsigned char *const p = (volatile unsigned char *)pnt;
    size_t i;
    for (i = 0U; i < len; ++i) {
        p[i] = 0U;
    }
}

int sodium_memcmp(const void *const b1_, const void *const b2_, size_t len)
{
    const volatile unsigned char *const b1 = (const volatile unsigned char *)b1_;
    const volatile unsigned char *const b2 = (const volatile unsigned char *)b2_;
    size_t i;
    unsigned char d = 0U;
    unsigned int equal;
    for (i = 0U; i < len; ++i) {
        d = (unsigned char)(d | (unsigned char)(b1[i] ^ b2[i]));
    }
    /* 0 if equal, -1 otherwise, like libsodium: (1 & ((d - 1) >> 8)) - 1, without a branch */
    equal = 1U & (((unsigned int)d - 1U) >> 8);
    return (int)equal - 1;
}

int sodium_is_zero(const unsigned char *n, const size_t nlen)
{
    const volatile unsigned char *const v = (const volatile unsigned char *)n;
    size_t i;
    unsigned char d = 0U;
    unsigned int zero;
    for (i = 0U; i < nlen; ++i) {
        d = (unsigned char)(d | v[i]);
    }
    /* 1 if all zero, else 0, without a branch */
    zero = 1U & (((unsigned int)d - 1U) >> 8);
    return (int)zero;
}
