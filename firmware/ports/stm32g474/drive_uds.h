/* The application's UDS on the STM32G474 drive port: the portable application profile
 * (firmware/boot/app_uds.h: DIDs, DSC 02 = enter the bootloader, ECUReset, the confirm
 * counter) wired to this part: frames on FDCAN1 next to the drive's own, the DIDs' values
 * from the flash and the bootloader's hand-off, the mailbox and the reset.
 *
 * At start-up (hdc_g4_drive_uds_init) it reads
 *   - its own slot from where the image was linked (slot_a.ld / slot_b.ld: __hdc_slot_start,
 *     passed in by main), and its header's version string (F189) and marks from flash;
 *   - the boot info block of the bootloader (F180);
 *   - the hand-off the bootloader left in the backup registers (FD00 as its decision saw it,
 *     FD01); without one (started by a debugger) FD00 says only which slot runs and whether
 *     it is confirmed;
 *   - the device UID (F18C), given by main.
 * Its flash medium is the whole array, readable everywhere through the ECC-safe load and
 * writable only in its own slot's header page: the one double word of the confirm mark.
 *
 * The rules of design 4.1/4.2 the drive port keeps (drive_port.c): a UDS frame in only when
 * the drive's own frames are handled the same pass; at most one UDS frame into the TX FIFO
 * per control cycle, and only into an empty FIFO once that cycle's frames have left, so a
 * diagnostic frame never sits ahead of a TORQUE_CMD; UDS work outside the WWDG's cycle
 * checkpoints; the confirm write (one double word, ~tens of us) right after a taken cycle. */
#ifndef HDC_G4_DRIVE_UDS_H
#define HDC_G4_DRIVE_UDS_H

#include <stdbool.h>
#include <stdint.h>

#include "app_uds.h"
#include "boot_map.h"
#include "flash.h"
#include "g4_flash.h"
#include "g4_mailbox.h"

typedef struct {
    hdc_g4_flash_regs *flash_regs;
    volatile uint32_t *flash_array;  /* 0x08000000 mapped */
    uint32_t flash_poll_limit;
    uint32_t slot_base;              /* where this image's header area is (its link) */
    hdc_g4_backup backup;
    uint8_t uid[HDC_UDS_SERIAL_BYTES];
    bool (*drive_active)(void *ctx); /* ARMED or RUNNING */
    void *ctx;
} hdc_g4_drive_uds_setup;

typedef struct {
    bool ready;                      /* init succeeded: frames are served */
    bool handoff_found;              /* FD00/FD01 came from the bootloader */
    hdc_boot_slot slot;
    hdc_g4_backup backup;
    hdc_g4_flash flash_state;
    hdc_flash flash;                 /* whole array, writable in the own header page only */
    bool (*drive_active)(void *ctx);
    void *active_ctx;
    uint32_t last_cycles;            /* the ms clock from the DWT counter */
    uint32_t cycle_rest;
    uint32_t now_ms;
    bool reset_pending;              /* DSC 02 or ECUReset answered: reset once it has left */
    bool enter_programming;          /* ... and it was DSC 02: "programming requested" first */
    uint32_t reset_asked_ms;
    uint32_t reset_requests;         /* resets done (host tests: the harness's stub returns) */
    uint32_t late_refusals;          /* answered, but the drive was armed before the reset */
    uint32_t frames_in;
    uint32_t frames_out;
    hdc_app_uds app;
} hdc_g4_drive_uds;

/* The ids the application receives for UDS: 0x7E0, 0x7DF (added to the drive's filters). */
const uint16_t *hdc_g4_uds_rx_ids(uint8_t *count);

/* True if id is one of them. */
bool hdc_g4_is_uds_id(uint32_t id);

/* As above; false (u->ready false: UDS frames are dropped) if the slot base is not a slot,
 * the flash medium cannot be opened or the profile refuses its configuration. */
bool hdc_g4_drive_uds_init(hdc_g4_drive_uds *u, const hdc_g4_drive_uds_setup *setup);

/* A received UDS frame. */
void hdc_g4_drive_uds_receive(hdc_g4_drive_uds *u, uint32_t id, uint8_t dlc, const uint8_t *data);

/* The pass: timers and at most one request (no flash, no frame out); then an accepted DSC 02
 * or ECUReset, once its answer has left (tx_empty: the TX FIFO is empty) or 20 ms passed,
 * and only if the drive is still not ARMED/RUNNING: mailbox (DSC 02) and system reset. */
void hdc_g4_drive_uds_poll(hdc_g4_drive_uds *u, bool tx_empty);

/* The next frame to send, if one is due: the caller sends it only under the TX rule above. */
bool hdc_g4_drive_uds_pop(hdc_g4_drive_uds *u, uint32_t *id, uint8_t *dlc, uint8_t data[8]);

/* One taken cycle (right after its frames left): the confirm counter; true in the call that
 * programmed the mark. */
bool hdc_g4_drive_uds_cycle_taken(hdc_g4_drive_uds *u);

#endif
