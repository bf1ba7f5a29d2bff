/* The boot decision at every power-on (design 3.2), a pure function of the two slots' states,
 * and the power-on sequence that classifies, decides and writes the one mark a boot may
 * write (tried, before a trial boot).
 *
 * N = the newest candidate by install sequence (wrap-safe; a tie goes to A):
 *   a) N confirmed -> boot N.  N not tried -> write tried(N), boot N (trial boot).
 *   b) else (N a trial that never confirmed) -> boot the newest confirmed candidate (rollback,
 *      nothing written).
 *   c) else any candidate -> boot N unmarked (degraded: no confirmed image exists).
 *   d) else no candidate -> stay in the bootloader (no image).
 * Protected slot P = the newest confirmed candidate, else the slot booted by a)-c). The target
 * of a download is the other slot (slot A when there is no candidate at all). */
#ifndef HDC_BOOT_DECIDE_H
#define HDC_BOOT_DECIDE_H

#include <stdbool.h>

#include "boot_image.h"
#include "boot_map.h"
#include "flash.h"

typedef enum {
    HDC_BOOT_RULE_CONFIRMED = 0,   /* a) boot the newest, confirmed */
    HDC_BOOT_RULE_TRIAL = 1,       /* a) boot the newest, fresh: tried written first */
    HDC_BOOT_RULE_ROLLBACK = 2,    /* b) */
    HDC_BOOT_RULE_DEGRADED = 3,    /* c) */
    HDC_BOOT_RULE_NO_IMAGE = 4     /* d) */
} hdc_boot_rule;

typedef struct {
    hdc_boot_rule rule;
    hdc_boot_slot boot;            /* NONE for NO_IMAGE */
    bool write_tried;              /* TRIAL: tried(boot) must be programmed before the jump */
    hdc_boot_slot protected_slot;  /* never erased or written by a download; NONE if no image */
    hdc_boot_slot target;          /* the slot a download goes to: never protected_slot */
    hdc_boot_slot rolled_back_from;/* ROLLBACK: the trial slot that was not booted, else NONE */
} hdc_boot_decision;

/* The decision for two classified slots (index 0 = A, 1 = B). Writes nothing. */
hdc_boot_decision hdc_boot_decide(const hdc_boot_slot_info slots[2]);

/* Power-on: classify both slots, decide, and for a trial boot program tried(N). If that
 * write fails the decision is taken again on what flash then holds (a torn tried mark reads
 * as tried, so it cannot repeat). Returns HDC_FLASH_OK or the tried write's error; *out and
 * slots[] always describe what to do and what was found. */
int hdc_boot_power_on(const hdc_flash *flash, const hdc_boot_config *cfg,
                      hdc_boot_slot_info slots[2], hdc_boot_decision *out);

#endif
