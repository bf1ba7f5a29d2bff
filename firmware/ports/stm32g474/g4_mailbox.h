/* What the bootloader and the application tell each other across a system reset, in the
 * TAMP backup registers (they survive SYSRESETREQ, a watchdog and NRST; a power loss of VDD
 * and VBAT or a backup-domain reset clears them, which reads as "nothing"):
 *
 *   BKP0R, BKP1R   the command and its complement: "programming requested" (the application
 *                  answered DSC 02), "boot slot A/B" (the bootloader decided and resets into
 *                  the slot). Anything else, a torn pair included, reads as NONE.
 *   BKP2R..BKP14R  the hand-off: the bootloader's boot state record (DID FD00, as the decision
 *                  found it) and the key fingerprints (DID FD01), CRC-32 in BKP14R, written
 *                  with "boot slot X" so that the application reports what the bootloader
 *                  verified without verifying both slots again.
 *
 * Access needs the RTCAPB bus clock (RCC_APB1ENR1.RTCAPBEN, PWREN for PWR) and, for writes,
 * PWR_CR1.DBP; every function here opens that access and puts RCC and PWR back as it found
 * them, so the reset handler that takes "boot slot X" leaves the part in its reset state for
 * the application. Registers are passed in (host tests: tests/stm32/fake_g4.c). */
#ifndef HDC_G4_MAILBOX_H
#define HDC_G4_MAILBOX_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_state_did.h"
#include "g4_regs.h"

enum {
    HDC_G4_MAILBOX_TAG = 0x48444300, /* "\0CDH": the command is its low byte */
    HDC_G4_HANDOFF_FIRST = 2,        /* BKP2R */
    HDC_G4_HANDOFF_WORDS = 13,       /* BKP2R..BKP14R: 8 record, 4 fingerprints, 1 CRC */
    HDC_G4_FINGERPRINT_BYTES = 16
};

typedef enum {
    HDC_G4_MAILBOX_NONE = 0,
    HDC_G4_MAILBOX_PROGRAMMING = 1,  /* start the bootloader in its programming session */
    HDC_G4_MAILBOX_BOOT_A = 2,       /* jump to slot A's table at reset */
    HDC_G4_MAILBOX_BOOT_B = 3
} hdc_g4_mailbox_command;

typedef struct {
    hdc_g4_tamp_regs *tamp;
    hdc_g4_pwr_regs *pwr;
    hdc_g4_rcc_regs *rcc;
} hdc_g4_backup;

typedef struct {
    hdc_boot_state_record state;
    uint8_t key_fingerprints[HDC_G4_FINGERPRINT_BYTES];
} hdc_g4_handoff;

/* The command, and the pair cleared (NONE when there was none). */
hdc_g4_mailbox_command hdc_g4_mailbox_take(const hdc_g4_backup *b);

/* Leave a command for the next reset. */
void hdc_g4_mailbox_put(const hdc_g4_backup *b, hdc_g4_mailbox_command cmd);

/* Write the hand-off (bootloader, before "boot slot X"). */
void hdc_g4_handoff_put(const hdc_g4_backup *b, const hdc_g4_handoff *h);

/* Read it (application, at start-up): false if there is none or its CRC fails; the
 * registers are left as they are (a later reset of the application reads the same). */
bool hdc_g4_handoff_get(const hdc_g4_backup *b, hdc_g4_handoff *h);

#endif
