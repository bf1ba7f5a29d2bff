/* The application's UDS profile and its confirm counter (app_uds.h). */
#include "app_uds.h"

#include <stddef.h>
#include <string.h>

#include "boot_slots.h"

/* Test-only switch: an image that never confirms itself (the rollback test's N+1). */
#ifndef HDC_BOOT_NEVER_CONFIRM
#define HDC_BOOT_NEVER_CONFIRM 0
#endif

enum { U32_BYTES = 4 };

static uint8_t app_copy_value(uint8_t *dst, uint16_t cap, const uint8_t *src, uint16_t n,
                          uint16_t *len)
{
    if (cap < n) {
        return (uint8_t)HDC_UDS_NRC_RESPONSE_TOO_LONG;
    }
    (void)memcpy(dst, src, (size_t)n);
    *len = n;
    return (uint8_t)HDC_UDS_OK;
}

static bool app_drive_active(const hdc_app_uds *app)
{
    return app->cfg.port.drive_active(app->cfg.port.ctx);
}

static uint8_t app_session_check(void *ctx, uint8_t session)
{
    const hdc_app_uds *app = (const hdc_app_uds *)ctx;
    if ((session == (uint8_t)HDC_UDS_SESSION_PROGRAMMING) && app_drive_active(app)) {
        return (uint8_t)HDC_UDS_NRC_CONDITIONS_NOT_CORRECT;
    }
    return (uint8_t)HDC_UDS_OK;
}

static uint8_t app_reset_check(void *ctx, uint8_t reset_type)
{
    const hdc_app_uds *app = (const hdc_app_uds *)ctx;
    (void)reset_type;
    return app_drive_active(app) ? (uint8_t)HDC_UDS_NRC_CONDITIONS_NOT_CORRECT : (uint8_t)HDC_UDS_OK;
}

static uint8_t app_read_did(void *ctx, uint16_t did, uint8_t *dst, uint16_t cap, uint16_t *len)
{
    const hdc_app_uds *app = (const hdc_app_uds *)ctx;
    const hdc_app_uds_info *info = &app->cfg.info;
    uint8_t value[HDC_BOOT_STATE_DID_BYTES];
    uint8_t nrc;
    switch (did) {
    case HDC_UDS_DID_BOOT_VERSION:
        nrc = app_copy_value(dst, cap, info->boot_version, (uint16_t)HDC_UDS_VERSION_BYTES, len);
        break;
    case HDC_UDS_DID_SW_VERSION:
        nrc = app_copy_value(dst, cap, info->sw_version, (uint16_t)HDC_UDS_VERSION_BYTES, len);
        break;
    case HDC_UDS_DID_HW_ID:
        value[0] = (uint8_t)(info->hardware_id >> 24);
        value[1] = (uint8_t)((info->hardware_id >> 16) & 0xFFU);
        value[2] = (uint8_t)((info->hardware_id >> 8) & 0xFFU);
        value[3] = (uint8_t)(info->hardware_id & 0xFFU);
        nrc = app_copy_value(dst, cap, value, (uint16_t)U32_BYTES, len);
        break;
    case HDC_UDS_DID_SERIAL:
        nrc = app_copy_value(dst, cap, info->serial, (uint16_t)HDC_UDS_SERIAL_BYTES, len);
        break;
    case HDC_UDS_DID_BOOT_STATE:
        hdc_boot_state_encode(&info->boot_state, value);
        nrc = app_copy_value(dst, cap, value, (uint16_t)HDC_BOOT_STATE_DID_BYTES, len);
        break;
    case HDC_UDS_DID_KEYS:
        nrc = app_copy_value(dst, cap, info->key_fingerprints, (uint16_t)HDC_UDS_KEYS_BYTES, len);
        break;
    default:
        nrc = (uint8_t)HDC_UDS_NRC_OUT_OF_RANGE;
        break;
    }
    return nrc;
}

/* The answer has left: leave now, unless the drive was armed meanwhile (it never leaves
 * ARMED/RUNNING for a diagnostic request, even one it already answered). */
static void app_event(void *ctx, hdc_uds_event event)
{
    hdc_app_uds *app = (hdc_app_uds *)ctx;
    if ((event != HDC_UDS_EVENT_ENTER_PROGRAMMING) && (event != HDC_UDS_EVENT_RESET)) {
        return;   /* S3 expiry: the application has nothing to undo */
    }
    if (app_drive_active(app)) {
        if (app->late_refusals != 0xFFFFFFFFU) {
            app->late_refusals++;
        }
        return;
    }
    if (event == HDC_UDS_EVENT_ENTER_PROGRAMMING) {
        app->cfg.port.enter_bootloader(app->cfg.port.ctx);
    } else {
        app->cfg.port.reset(app->cfg.port.ctx);
    }
}

bool hdc_app_uds_init(hdc_app_uds *app, const hdc_app_uds_config *cfg, uint32_t now_ms)
{
    hdc_uds_config scfg;
    if ((app == NULL) || (cfg == NULL)) {
        return false;
    }
    (void)memset(app, 0, sizeof *app);
    if ((cfg->port.drive_active == NULL) || (cfg->port.enter_bootloader == NULL) ||
        (cfg->port.reset == NULL)) {
        return false;
    }
    app->cfg = *cfg;
    app->ops.session_check = app_session_check;
    app->ops.reset_check = app_reset_check;
    app->ops.read_did = app_read_did;
    app->ops.event = app_event;
    hdc_uds_server_defaults(&scfg, HDC_UDS_PROFILE_APPLICATION, app->rx_buf,
                            (uint16_t)sizeof app->rx_buf, app->tx_buf,
                            (uint16_t)sizeof app->tx_buf, &app->ops, app);
    return hdc_uds_server_init(&app->server, &scfg, now_ms);
}

bool hdc_app_uds_receive(hdc_app_uds *app, const hdc_isotp_frame *frame, uint32_t now_ms)
{
    return (app != NULL) && hdc_uds_server_receive(&app->server, frame, now_ms);
}

void hdc_app_uds_poll(hdc_app_uds *app, uint32_t now_ms)
{
    if (app != NULL) {
        hdc_uds_server_poll(&app->server, now_ms);
    }
}

bool hdc_app_uds_pop_frame(hdc_app_uds *app, uint32_t now_ms, hdc_isotp_frame *out)
{
    return (app != NULL) && hdc_uds_server_pop_frame(&app->server, now_ms, out);
}

static hdc_boot_slot running_slot(const hdc_app_uds *app)
{
    uint8_t code = app->cfg.info.boot_state.running_slot;
    hdc_boot_slot slot;
    if (code == 0U) {
        slot = HDC_BOOT_SLOT_A;
    } else if (code == 1U) {
        slot = HDC_BOOT_SLOT_B;
    } else {
        slot = HDC_BOOT_SLOT_NONE;
    }
    return slot;
}

bool hdc_app_uds_cycle_taken(hdc_app_uds *app)
{
    hdc_boot_slot slot;
    hdc_boot_slot other;
    hdc_boot_state_record *rec;
    if ((app == NULL) || app->confirm_done || (app->cfg.confirm_cycles == 0U) ||
        (app->cfg.flash == NULL)) {
        return false;
    }
    app->cycles_taken++;
    if (app->cycles_taken < app->cfg.confirm_cycles) {
        return false;
    }
    app->confirm_done = true;   /* once, whatever happens below: bounded, never a retry loop */
    slot = running_slot(app);
    rec = &app->cfg.info.boot_state;
    if ((HDC_BOOT_NEVER_CONFIRM != 0) || (slot == HDC_BOOT_SLOT_NONE) ||
        ((rec->slot[slot].marks & (uint8_t)HDC_BOOT_STATE_MARK_CONFIRMED) != 0U)) {
        return false;   /* a confirmed image has nothing to write */
    }
    app->confirm_result = hdc_boot_mark_confirmed(app->cfg.flash, slot);
    if (app->confirm_result == (int)HDC_FLASH_OK) {
        rec->slot[slot].marks = (uint8_t)(rec->slot[slot].marks | (uint8_t)HDC_BOOT_STATE_MARK_CONFIRMED);
        rec->run_state = (uint8_t)HDC_BOOT_RUN_CONFIRMED;
        /* the confirmed slot is now the one to keep (the newest confirmed candidate), so
         * a download goes to the other: what the next power-on's decision says (FD00 must
         * not keep naming the slot that was on trial) */
        if (slot == HDC_BOOT_SLOT_A) {
            other = HDC_BOOT_SLOT_B;
            rec->target_slot = 1U;
        } else {
            other = HDC_BOOT_SLOT_A;
            rec->target_slot = 0U;
        }
        rec->target_base = hdc_boot_map_slot_base(other);
    }
    return true;
}
