/* The STM32G474's true random number generator (RM0440, RNG chapter) for the security
 * access seeds of the bootloader (boot_security.h): 16 random bytes per seed.
 *
 * The RNG's own health checks are used and one is added:
 *   - clock error (SR.CECS/CEIS: the RNG clock too slow against the AHB clock) and seed error
 *     (SR.SECS/SEIS: the analog noise source failed its checks) refuse the request; a seed
 *     error restarts the RNG (RNGEN off and on), so the next request may succeed;
 *   - a word equal to the one before it is refused too (a stuck output; the continuous test of
 *     FIPS 140-2 4.9.2 on 32-bit words, with the first word after every start kept only as
 *     the reference);
 *   - every wait for DRDY is bounded.
 * A refused request is what boot_uds turns into NRC 0x22: no seed from a sick RNG.
 *
 * The RNG clock (HSI48) and its bus clock are the board's (board.c, hdc_g4_rng_board_init);
 * registers are passed in (host tests: tests/stm32/fake_g4.c). */
#ifndef HDC_G4_RNG_H
#define HDC_G4_RNG_H

#include <stdbool.h>
#include <stdint.h>

#include "g4_regs.h"

typedef struct {
    hdc_g4_rng_regs *regs;
    uint32_t poll_limit;   /* bound on each wait for DRDY */
    uint32_t last;         /* the previous word, for the repetition test */
    bool have_last;
    uint32_t failures;     /* refused requests (saturating) */
    uint32_t restarts;     /* RNGEN cycled after a seed error */
} hdc_g4_rng;

/* Enable (CED = 0: clock error detection on) and take the reference word. False if no word
 * came or a health check failed. */
bool hdc_g4_rng_init(hdc_g4_rng *rng, hdc_g4_rng_regs *regs, uint32_t poll_limit);

/* len random bytes; false (dst unspecified) if any health check failed on the way. */
bool hdc_g4_rng_fill(hdc_g4_rng *rng, uint8_t *dst, uint32_t len);

#endif
