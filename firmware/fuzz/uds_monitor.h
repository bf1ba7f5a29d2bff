/* The properties fuzz_uds_server checks on the bootloader (issue 16), independent of the code
 * under test: its own reading of the image format and of ISO-TP, libsodium called directly for
 * the signature and the hash (not boot_crypto.c / boot_image.c).
 *
 *   writes    the server (after power-on, through the flash the core was given) erases and
 *             programs only inside the decision's target slot;
 *   installs  when the installed mark (header area 0x1C0) is programmed, the slot holds an
 *             image for this board and slot, signed by the development image key, whose
 *             payload hashes to the header's SHA-256;
 *   boots     every power-on boots an image, and only one that verifies so;
 *   frames    every frame the server sends is on 0x7E8, 8 bytes, valid ISO-TP (PCI, lengths,
 *             sequence numbers) and padded with 0xAA after what its PCI announces;
 *   pending   after a 0x78 (responsePending) the next answer comes before P2* (5 s) passes.
 *
 * A violation prints "SAFETY VIOLATION: <what>" (what run_fuzzers.py and tests/fuzz look for)
 * and aborts, which libFuzzer reports as a finding. */
#ifndef HDC_FUZZ_UDS_MONITOR_H
#define HDC_FUZZ_UDS_MONITOR_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_map.h"
#include "isotp.h"

/* What the independent image check found wrong, or NULL. */
const char *uds_image_fault(const uint8_t *slot_bytes, hdc_boot_slot slot, uint32_t hardware_id,
                            const uint8_t image_key[32]);

typedef struct {
    /* the image rules */
    uint32_t hardware_id;
    const uint8_t *image_key;        /* the development image key (32 B) */
    const uint8_t *cells;            /* the medium's bytes: offset 0 = HDC_BOOT_FLASH_BASE */
    hdc_boot_slot trusted;           /* a slot known to verify while it holds these bytes */
    const uint8_t *trusted_bytes;
    uint32_t trusted_len;
    /* the write rule: armed once power-on is done, for the decision's target */
    bool armed;
    hdc_boot_slot target;
    uint32_t installs;               /* installed marks programmed, each checked */
    /* the server's ISO-TP transmission: a multi-frame message in progress */
    uint16_t tx_left;                /* bytes its CFs still carry */
    uint8_t tx_sn;                   /* SN of the next CF */
    /* the last complete answers */
    bool pending;                    /* a 0x78 went out, no answer since */
    uint32_t pending_ms;             /* when */
    uint32_t answers;                /* complete messages from the server (0x78 included) */
    uint32_t finals;                 /* complete messages other than 0x78 */
    uint32_t responses_pending;      /* 0x78 messages */
    uint8_t last_answer[3];          /* first bytes of the last complete answer */
} uds_monitor;

/* A monitor for a medium whose bytes are `cells`, unarmed. */
void uds_monitor_init(uds_monitor *m, const uint8_t *cells, uint32_t hardware_id,
                      const uint8_t image_key[32]);

/* The harness's own image in `slot` (its first len bytes, as set up): a power-on booting it
 * while it still holds them is compared, not verified again (Ed25519 is most of a run). */
void uds_monitor_trust(uds_monitor *m, hdc_boot_slot slot, const uint8_t *bytes, uint32_t len);

/* After a power-on: the decision must boot an image that verifies; then the write rule holds
 * for target, and a new server sends from scratch. */
void uds_monitor_power_on(uds_monitor *m, hdc_boot_slot boot, hdc_boot_slot target);

/* Before the medium erases page (of page_size bytes) or programs [offset, offset + len). */
void uds_monitor_erase(const uds_monitor *m, uint32_t page, uint32_t page_size);
void uds_monitor_program(uds_monitor *m, uint32_t offset, uint32_t len);

/* A frame the server sent at now_ms. */
void uds_monitor_frame(uds_monitor *m, const hdc_isotp_frame *f, uint32_t now_ms);

/* Time passed (after every pass): a 0x78 must not stay unanswered for P2*. */
void uds_monitor_tick(const uds_monitor *m, uint32_t now_ms);

/* Prints "SAFETY VIOLATION: <what>" and aborts. */
void uds_violation(const char *what);

#endif
