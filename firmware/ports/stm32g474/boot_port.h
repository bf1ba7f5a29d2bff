/* The STM32G474 bootloader's port: the portable boot core (firmware/boot: the decision, the
 * download, the UDS server in its bootloader profile) on this part's FDCAN1, flash, RNG,
 * unique id and backup registers. boot_main.c owns the hardware set-up and the loop; this
 * file is everything the loop does, written against register blocks passed in so that the
 * host tests run it on the register-level fakes (tests/stm32).
 *
 * Power-on (hdc_g4_boot_start): the whole array as one hdc_flash, writable only in the two
 * slots (never the bootloader's pages, the reserved pages or the store, whatever the core
 * asks); the RNG with its health checks; hdc_boot_power_on (classify both slots, decide,
 * write the trial mark if the decision is a trial boot); the download state machine on that
 * decision; the UDS server in the bootloader profile, in the programming session if the
 * application asked for it (mailbox), else in the default session.
 *
 * Each pass (hdc_g4_boot_pass): every received frame to ISO-TP, one server poll, frames out
 * while the TX FIFO has room, the FDCAN's error housekeeping. It then says what main must do:
 *   - BOOT: the listen window (design 3.2 step 3, 100 ms after start) passed without a
 *     programming session: leave the hand-off and "boot slot X" in the backup registers
 *     (hdc_g4_boot_leave_for_slot) and reset;
 *   - RESET: ECUReset, or S3 expired in a session entered on request: reset (the next
 *     power-on decides again);
 *   - NONE: keep going (no image, or a tester in the programming session).
 * The IWDG (~2 s) is fed by main after every pass and by the core's kick between pages of an
 * erase and chunks of a hash, so no flash step outlasts it.
 *
 * Reset-then-jump (hdc_g4_boot_at_reset): the first thing the reset handler does, before
 * .data, .bss or any clock is set up: take the mailbox and, for "boot slot X", the MSP and PC
 * of slot X + 0x200 (checked to be a stack in SRAM or CCM SRAM and a Thumb address inside
 * the slot); the reset handler then sets VTOR and jumps. Only RCC_APB1ENR1, PWR_CR1 and the
 * TAMP backup registers are touched for the mailbox, and put back as they were: the
 * application starts from the part's reset state. */
#ifndef HDC_G4_BOOT_PORT_H
#define HDC_G4_BOOT_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_decide.h"
#include "boot_image.h"
#include "boot_uds.h"
#include "boot_update.h"
#include "fdcan.h"
#include "flash.h"
#include "g4_boot_info.h"
#include "g4_flash.h"
#include "g4_mailbox.h"
#include "g4_rng.h"

enum {
    HDC_G4_BOOT_LISTEN_MS = 100,        /* the recovery window before a boot (design 3.2) */
    HDC_G4_BOOT_WATCHDOG_MS = 2000,     /* IWDG: longer than any single flash step */
    HDC_G4_BOOT_WRITE_FROM = 0xC000,    /* flash offsets the bootloader may write: the slots */
    HDC_G4_BOOT_WRITE_TO = 0x74000,
    HDC_G4_BOOT_RNG_POLLS = 100000,
    HDC_G4_VECTOR_TABLE_BYTES = 0x200   /* the application's table (118 entries, VTOR-aligned) */
};

typedef enum {
    HDC_G4_BOOT_NONE = 0,
    HDC_G4_BOOT_JUMP = 1,   /* leave "boot slot X", reset */
    HDC_G4_BOOT_RESET = 2   /* reset, nothing left in the mailbox */
} hdc_g4_boot_action;

/* What boot_main hands in: the hardware as register blocks and mappings. */
typedef struct {
    hdc_fdcan *can;                 /* initialised on the UDS ids (hdc_g4_boot_rx_ids) */
    hdc_g4_flash_regs *flash_regs;
    volatile uint32_t *flash_array; /* 0x08000000 mapped */
    uint32_t flash_poll_limit;
    hdc_g4_rng_regs *rng_regs;      /* NULL: no RNG (its clock did not start): seeds refused */
    hdc_g4_backup backup;
    uint8_t uid[HDC_BOOT_UID_BYTES];
    bool programming;               /* the mailbox said "programming requested" */
} hdc_g4_boot_setup;

typedef struct {
    hdc_fdcan *can;
    hdc_g4_backup backup;
    hdc_g4_flash flash_state;
    hdc_flash flash;                /* the whole array, writable in the slots only */
    hdc_g4_rng rng;
    bool rng_ok;
    hdc_boot_config cfg;
    hdc_boot_slot_info slots[2];
    hdc_boot_decision decision;
    int power_on_result;            /* hdc_boot_power_on's: the tried write's result */
    hdc_boot_update update;
    hdc_boot_uds uds;
    /* the millisecond clock, from the DWT cycle counter */
    uint32_t last_cycles;
    uint32_t cycle_rest;
    uint32_t now_ms;
    /* the listen window and what the UDS hooks asked for */
    bool listening;
    uint32_t listen_start_ms;
    hdc_g4_boot_action action;
    uint32_t passes;
} hdc_g4_boot;

typedef struct {
    uint32_t vtor;  /* slot + 0x200 */
    uint32_t msp;   /* its word 0 */
    uint32_t pc;    /* its word 1 (Thumb bit set) */
} hdc_g4_jump;

/* The standard ids the bootloader receives: 0x7E0 (physical) and 0x7DF (functional). */
const uint16_t *hdc_g4_boot_rx_ids(uint8_t *count);

/* The boot info block of this build (boot.ld places it at 0x0800BF00). */
const hdc_g4_boot_info *hdc_g4_boot_info_block(void);

/* Power-on as above. False if the flash does not fit the map (nothing then works: main
 * stops off the bus). b must not move afterwards (the core keeps pointers into it). */
bool hdc_g4_boot_start(hdc_g4_boot *b, const hdc_g4_boot_setup *setup);

/* One pass of the loop (see above). */
hdc_g4_boot_action hdc_g4_boot_pass(hdc_g4_boot *b);

/* Before the reset of a JUMP: the hand-off (FD00 as this decision saw it, FD01) and "boot
 * slot X" in the backup registers. False (nothing written) if the decision boots nothing. */
bool hdc_g4_boot_leave_for_slot(const hdc_g4_boot *b);

/* At reset: the mailbox's command (taken: cleared), and for BOOT_A/BOOT_B the jump into the
 * slot if its vectors are plausible (*jump_ok). flash_array: 0x08000000 mapped. */
hdc_g4_mailbox_command hdc_g4_boot_at_reset(const hdc_g4_backup *b,
                                            volatile uint32_t *flash_array, hdc_g4_jump *jump,
                                            bool *jump_ok);

#endif
