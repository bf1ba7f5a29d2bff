/* The STM32G474 RNG with its health checks. See g4_rng.h. */
#include "g4_rng.h"

#include <stddef.h>

#include "g4_mmio.h"

#define SR_ERRORS (HDC_RNG_SR_CECS | HDC_RNG_SR_SECS | HDC_RNG_SR_CEIS | HDC_RNG_SR_SEIS)

static void rng_count(uint32_t *c)
{
    *c = (*c == 0xFFFFFFFFUL) ? *c : (*c + 1U);
}

/* A seed error: clear the flags (rc_w0) and restart the generator. A clock error has no
 * software cure (the clock tree is wrong): only the flag is cleared, the next request
 * checks again. */
static void recover(hdc_g4_rng *rng, uint32_t sr)
{
    HDC_G4_WR(rng->regs->SR, ~(sr & (HDC_RNG_SR_CEIS | HDC_RNG_SR_SEIS))); /* rc_w0 */
    if ((sr & (HDC_RNG_SR_SECS | HDC_RNG_SR_SEIS)) != 0U) {
        HDC_G4_WR(rng->regs->CR, 0U);
        HDC_G4_WR(rng->regs->CR, HDC_RNG_CR_RNGEN);
        rng_count(&rng->restarts);
    }
    rng->have_last = false;
}

/* One word that passed every check. */
static bool next_word(hdc_g4_rng *rng, uint32_t *out)
{
    uint32_t n;
    for (n = 0U; n < rng->poll_limit; ++n) {
        const uint32_t sr = HDC_G4_RD(rng->regs->SR);
        if ((sr & SR_ERRORS) != 0U) {
            recover(rng, sr);
            return false;
        }
        if ((sr & HDC_RNG_SR_DRDY) != 0U) {
            const uint32_t w = HDC_G4_RD(rng->regs->DR);
            /* DR may read 0 when a seed error hit after DRDY (RM0440): look again */
            if ((HDC_G4_RD(rng->regs->SR) & SR_ERRORS) != 0U) {
                recover(rng, HDC_G4_RD(rng->regs->SR));
                return false;
            }
            if (rng->have_last && (w == rng->last)) {
                rng->have_last = false; /* stuck: the next request starts a new reference */
                return false;
            }
            rng->last = w;
            rng->have_last = true;
            *out = w;
            return true;
        }
    }
    return false;
}

/* The reference word of the repetition test, taken after a (re)start. */
static bool reference(hdc_g4_rng *rng)
{
    uint32_t w;
    return rng->have_last || next_word(rng, &w);
}

bool hdc_g4_rng_init(hdc_g4_rng *rng, hdc_g4_rng_regs *regs, uint32_t poll_limit)
{
    if ((rng == NULL) || (regs == NULL) || (poll_limit == 0U)) {
        return false;
    }
    rng->regs = regs;
    rng->poll_limit = poll_limit;
    rng->last = 0U;
    rng->have_last = false;
    rng->failures = 0U;
    rng->restarts = 0U;
    HDC_G4_WR(regs->CR, HDC_RNG_CR_RNGEN); /* CED = 0, IE = 0: polled */
    if (!reference(rng)) {
        rng_count(&rng->failures);
        return false;
    }
    return true;
}

bool hdc_g4_rng_fill(hdc_g4_rng *rng, uint8_t *dst, uint32_t len)
{
    uint32_t i = 0U;
    if ((rng == NULL) || (rng->regs == NULL) || ((dst == NULL) && (len != 0U))) {
        return false;
    }
    if (!reference(rng)) {
        rng_count(&rng->failures);
        return false;
    }
    while (i < len) {
        uint32_t w;
        uint32_t b;
        if (!next_word(rng, &w)) {
            rng_count(&rng->failures);
            return false;
        }
        for (b = 0U; (b < 4U) && (i < len); ++b) {
            dst[i] = (uint8_t)(w >> (8U * b));
            ++i;
        }
    }
    return true;
}
