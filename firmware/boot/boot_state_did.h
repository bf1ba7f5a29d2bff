/* DID FD00, the boot state: which slot runs, in which state, where a download goes, and what
 * each slot holds. Both profiles answer it (the bootloader from its decision, the application
 * from what its port found at start-up); host/flash/dids.py decodes it.
 *
 * 32 bytes, integers big-endian like every UDS value:
 *   0  running slot (0 A, 1 B, 0xFF none: the bootloader answers)
 *   1  state (hdc_boot_run_state)
 *   2  target slot of a download (0 A, 1 B, 0xFF none)
 *   3  last refusal of a download (an hdc_boot_reason, boot_image.h; 0 none)
 *   4  target slot base address (u32; 0 none)
 *   8  slot A: class (hdc_boot_class), reason (hdc_boot_reason), marks (bit 0 installed,
 *      1 tried, 2 confirmed), 0, version code (u32), install sequence (u32)
 *   20 slot B: the same 12 bytes */
#ifndef HDC_BOOT_STATE_DID_H
#define HDC_BOOT_STATE_DID_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_decide.h"
#include "boot_image.h"
#include "boot_map.h"

enum {
    HDC_BOOT_STATE_DID_BYTES = 32,
    HDC_BOOT_STATE_SLOT_NONE = 0xFF,
    HDC_BOOT_STATE_MARK_INSTALLED = 1,
    HDC_BOOT_STATE_MARK_TRIED = 2,
    HDC_BOOT_STATE_MARK_CONFIRMED = 4
};

typedef enum {
    HDC_BOOT_RUN_CONFIRMED = 0,    /* running a confirmed image */
    HDC_BOOT_RUN_TRIAL = 1,        /* running a new image that has not confirmed itself yet */
    HDC_BOOT_RUN_DEGRADED = 2,     /* running a candidate, but no confirmed image exists */
    HDC_BOOT_RUN_ROLLED_BACK = 3,  /* running the confirmed image: the other one's trial failed */
    HDC_BOOT_RUN_NO_IMAGE = 4,     /* the bootloader answers: no candidate to boot */
    HDC_BOOT_RUN_PROGRAMMING = 5   /* the bootloader answers: entered on request (DSC 02) */
} hdc_boot_run_state;

typedef struct {
    uint8_t cls;
    uint8_t reason;
    uint8_t marks;
    uint32_t version_code;
    uint32_t sequence;
} hdc_boot_state_slot;

typedef struct {
    uint8_t running_slot;
    uint8_t run_state;
    uint8_t target_slot;
    uint8_t last_refusal;
    uint32_t target_base;
    hdc_boot_state_slot slot[2];
} hdc_boot_state_record;

/* The record for a decision and the two slots it was taken on. running: the slot whose code
 * answers (d->boot in the application, NONE in the bootloader); programming: the bootloader
 * was entered on request. */
void hdc_boot_state_from_decision(const hdc_boot_decision *d, const hdc_boot_slot_info slots[2],
                                  hdc_boot_slot running, bool programming,
                                  hdc_boot_state_record *out);

/* One slot's part, from its classification. */
void hdc_boot_state_slot_from_info(const hdc_boot_slot_info *info, hdc_boot_state_slot *out);

void hdc_boot_state_encode(const hdc_boot_state_record *rec,
                           uint8_t out[HDC_BOOT_STATE_DID_BYTES]);

#endif
