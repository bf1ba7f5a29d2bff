/* The application's UDS profile (design 4.2, application column) and its confirm counter.
 *
 * Served: DSC 01/03 (positive), DSC 02 (positive, then the port resets into the bootloader's
 * programming session), ECUReset 01/03, ReadDataByIdentifier (F180, F186, F189, F191, F18C,
 * FD00, FD01), TesterPresent. Everything else 0x11. DSC 02 and ECUReset are refused with 0x22
 * while the drive is ARMED or RUNNING, and checked again when their answer has left: the
 * drive never leaves ARMED/RUNNING for a diagnostic request.
 *
 * Bounded per pass: hdc_app_uds_poll takes at most one request, and nothing it does touches
 * flash; the port pops at most one frame per joint cycle, only when its TX FIFO is empty, right
 * after the cycle's frames (design 4.1, "application TX rule").
 *
 * Confirm (design 3.2, Q5): the port calls hdc_app_uds_cycle_taken once per taken SYNC, right
 * after that cycle's TORQUE_CMD left. After confirm_cycles of them (HDC_BOOT_CONFIRM_CYCLES,
 * any drive state) it programs the confirmed mark of the running slot, once (one double word,
 * boot_slots.h's hdc_boot_mark_confirmed), if that slot is not confirmed yet. Built with
 * -DHDC_BOOT_NEVER_CONFIRM=1 (a test-only switch) it never does. */
#ifndef HDC_APP_UDS_H
#define HDC_APP_UDS_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_map.h"
#include "boot_state_did.h"
#include "flash.h"
#include "isotp.h"
#include "uds_server.h"

enum {
    HDC_APP_UDS_RX_BYTES = 64,     /* longer requests get FC overflow */
    HDC_APP_UDS_TX_BYTES = 256     /* the longest answer: all seven DIDs in one request, 149 B */
};

/* What the port provides. */
typedef struct {
    /* True while the drive is ARMED or RUNNING. Required. */
    bool (*drive_active)(void *ctx);
    /* The positive answer to DSC 02 has left and the drive is not active: set the mailbox
     * ("programming requested") and reset into the bootloader. Required. */
    void (*enter_bootloader)(void *ctx);
    /* The positive answer to ECUReset has left and the drive is not active: reset. Required. */
    void (*reset)(void *ctx);
    void *ctx;
} hdc_app_uds_port;

/* The DIDs' values, read by the port at start-up. */
typedef struct {
    uint8_t boot_version[HDC_UDS_VERSION_BYTES];  /* F180: the boot info block's string */
    uint8_t sw_version[HDC_UDS_VERSION_BYTES];    /* F189: the running image's header */
    uint32_t hardware_id;                         /* F191 */
    uint8_t serial[HDC_UDS_SERIAL_BYTES];         /* F18C: the device UID */
    hdc_boot_state_record boot_state;             /* FD00 (running_slot: the slot we run from) */
    uint8_t key_fingerprints[HDC_UDS_KEYS_BYTES]; /* FD01 */
} hdc_app_uds_info;

typedef struct {
    hdc_app_uds_port port;
    hdc_app_uds_info info;
    const hdc_flash *flash;        /* the whole-array medium (boot_map.h) for the confirm mark;
                                      NULL: never confirm */
    uint32_t confirm_cycles;       /* HDC_BOOT_CONFIRM_CYCLES; 0: never confirm */
} hdc_app_uds_config;

typedef struct {
    hdc_uds_server server;
    hdc_uds_ops ops;               /* the server's ops point here (not a const table, see
                                      uds_server.h) */
    hdc_app_uds_config cfg;
    uint32_t cycles_taken;         /* counts up to confirm_cycles, then stops */
    bool confirm_done;             /* the mark was written (or tried) once: never again */
    int confirm_result;            /* hdc_flash result of that write */
    uint32_t late_refusals;        /* answered positively, but the drive had become active */
    uint8_t rx_buf[HDC_APP_UDS_RX_BYTES];
    uint8_t tx_buf[HDC_APP_UDS_TX_BYTES];
} hdc_app_uds;

/* False if a required port hook is missing or the server refuses its configuration. */
bool hdc_app_uds_init(hdc_app_uds *app, const hdc_app_uds_config *cfg, uint32_t now_ms);

/* Frames in and out, and the pass (see uds_server.h). */
bool hdc_app_uds_receive(hdc_app_uds *app, const hdc_isotp_frame *frame, uint32_t now_ms);
void hdc_app_uds_poll(hdc_app_uds *app, uint32_t now_ms);
bool hdc_app_uds_pop_frame(hdc_app_uds *app, uint32_t now_ms, hdc_isotp_frame *out);

/* One taken SYNC. True in the one call that programmed the confirmed mark (whatever the
 * result: see confirm_result); FD00 then says CONFIRMED if it succeeded. */
bool hdc_app_uds_cycle_taken(hdc_app_uds *app);

#endif
