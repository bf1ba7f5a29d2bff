/* The application's UDS on the STM32G474 drive port. See drive_uds.h. */
#include "drive_uds.h"

#include <stddef.h>
#include <string.h>

#include "board.h"
#include "boot_ids.h"
#include "boot_image.h"
#include "boot_state_did.h"
#include "g4_boot_info.h"
#include "isotp.h"

#define CYCLES_PER_MS (HDC_G4_SYSCLK_HZ / 1000UL)
/* An accepted reset waits for its answer to leave the TX FIFO, at most this long. */
#define RESET_DRAIN_MS 20U

const uint16_t *hdc_g4_uds_rx_ids(uint8_t *count)
{
    static const uint16_t UDS_RX_IDS[] = {(uint16_t)HDC_UDS_PHYSICAL_ID,
                                          (uint16_t)HDC_UDS_FUNCTIONAL_ID};
    if (count != NULL) {
        *count = (uint8_t)(sizeof(UDS_RX_IDS) / sizeof(UDS_RX_IDS[0]));
    }
    return UDS_RX_IDS;
}

bool hdc_g4_is_uds_id(uint32_t id)
{
    return (id == (uint32_t)HDC_UDS_PHYSICAL_ID) || (id == (uint32_t)HDC_UDS_FUNCTIONAL_ID);
}

static uint32_t uds_clock_ms(hdc_g4_drive_uds *u)
{
    const uint32_t now = hdc_g4_cycles();
    const uint32_t delta = now - u->last_cycles;
    u->last_cycles = now;
    u->now_ms += delta / CYCLES_PER_MS;
    u->cycle_rest += delta % CYCLES_PER_MS;
    if (u->cycle_rest >= CYCLES_PER_MS) {
        u->cycle_rest -= CYCLES_PER_MS;
        u->now_ms++;
    }
    return u->now_ms;
}

/* ---- the profile's port hooks ----------------------------------------------------------
 * An accepted DSC 02 or ECUReset is not carried out in the hook: the port finishes the pass,
 * lets the answer leave and checks the drive state once more (hdc_g4_drive_uds_poll). */

static bool hook_drive_active(void *ctx)
{
    const hdc_g4_drive_uds *u = (const hdc_g4_drive_uds *)ctx;
    return u->drive_active(u->active_ctx);
}

static void hook_enter_bootloader(void *ctx)
{
    hdc_g4_drive_uds *u = (hdc_g4_drive_uds *)ctx;
    u->enter_programming = true;
    u->reset_pending = true;
    u->reset_asked_ms = u->now_ms;
}

static void hook_reset(void *ctx)
{
    hdc_g4_drive_uds *u = (hdc_g4_drive_uds *)ctx;
    u->enter_programming = false;
    u->reset_pending = true;
    u->reset_asked_ms = u->now_ms;
}

/* ---- start-up: the DIDs' values ---------------------------------------------------------- */

static bool read_flash(const hdc_g4_drive_uds *u, uint32_t address, uint8_t *dst, uint32_t len)
{
    return u->flash.ops->read(u->flash.ctx, address - (uint32_t)HDC_BOOT_FLASH_BASE, dst, len) ==
           (int)HDC_FLASH_OK;
}

static hdc_boot_mark_state mark_state(const hdc_g4_drive_uds *u, uint32_t offset,
                                      const uint8_t *exact)
{
    const uint32_t base = hdc_boot_map_slot_base(u->slot);
    uint8_t m[HDC_BOOT_MARK_BYTES];
    uint32_t i;
    bool erased = true;
    if (!read_flash(u, base + offset, m, (uint32_t)HDC_BOOT_MARK_BYTES)) {
        return HDC_BOOT_MARK_UNREADABLE; /* an ECC error: a torn mark */
    }
    for (i = 0U; i < (uint32_t)HDC_BOOT_MARK_BYTES; ++i) {
        erased = erased && (m[i] == 0xFFU);
    }
    if (erased) {
        return HDC_BOOT_MARK_ERASED;
    }
    return ((exact != NULL) && (memcmp(m, exact, sizeof m) == 0)) ? HDC_BOOT_MARK_SET
                                                                  : HDC_BOOT_MARK_BAD;
}

/* This slot's marks as flash holds them: the running image's own truth, whatever the
 * hand-off says (the confirm counter writes the mark only if it is not there yet). */
static uint8_t own_marks(const hdc_g4_drive_uds *u)
{
    uint8_t confirmed[HDC_BOOT_MARK_BYTES];
    uint8_t marks = 0U;
    hdc_boot_mark_value(HDC_BOOT_MARK_KIND_CONFIRMED, confirmed);
    if (mark_state(u, (uint32_t)HDC_BOOT_MARK_INSTALLED, NULL) != HDC_BOOT_MARK_ERASED) {
        marks |= (uint8_t)HDC_BOOT_STATE_MARK_INSTALLED;
    }
    if (mark_state(u, (uint32_t)HDC_BOOT_MARK_TRIED, NULL) != HDC_BOOT_MARK_ERASED) {
        marks |= (uint8_t)HDC_BOOT_STATE_MARK_TRIED;
    }
    if (mark_state(u, (uint32_t)HDC_BOOT_MARK_CONFIRMED, confirmed) == HDC_BOOT_MARK_SET) {
        marks |= (uint8_t)HDC_BOOT_STATE_MARK_CONFIRMED;
    }
    return marks;
}

static void boot_version(const hdc_g4_drive_uds *u, uint8_t out[HDC_UDS_VERSION_BYTES])
{
    uint8_t block[HDC_G4_BOOT_INFO_USED_BYTES];
    uint32_t magic;
    (void)memset(out, 0, (size_t)HDC_UDS_VERSION_BYTES);
    if (!read_flash(u, (uint32_t)HDC_BOOT_INFO_BASE, block, sizeof block)) {
        return;
    }
    magic = (uint32_t)block[0] | ((uint32_t)block[1] << 8) | ((uint32_t)block[2] << 16) |
            ((uint32_t)block[3] << 24);
    if (magic == (uint32_t)HDC_G4_BOOT_INFO_MAGIC) {
        (void)memcpy(out, &block[HDC_G4_BOOT_INFO_VERSION_OFFSET], (size_t)HDC_UDS_VERSION_BYTES);
    }
}

static void fill_info(hdc_g4_drive_uds *u, hdc_app_uds_info *info)
{
    hdc_g4_handoff h;
    hdc_boot_state_record *rec = &info->boot_state;
    const hdc_boot_slot other = hdc_boot_map_other(u->slot);
    uint8_t marks;
    (void)memset(info, 0, sizeof *info);
    boot_version(u, info->boot_version);
    (void)read_flash(u, hdc_boot_map_slot_base(u->slot) + 0x40U, info->sw_version,
                     (uint32_t)HDC_UDS_VERSION_BYTES); /* header field 0x040 */
    info->hardware_id = (uint32_t)HDC_BOOT_HW_STM32G474_REV1;
    u->handoff_found = hdc_g4_handoff_get(&u->backup, &h) &&
                       (h.state.running_slot == (uint8_t)u->slot);
    if (u->handoff_found) {
        *rec = h.state;
        (void)memcpy(info->key_fingerprints, h.key_fingerprints, sizeof info->key_fingerprints);
    } else {
        /* started without the bootloader's word (a debugger): which slot, and its marks */
        rec->target_slot = (uint8_t)other;
        rec->target_base = hdc_boot_map_slot_base(other);
        rec->slot[other].cls = (uint8_t)HDC_BOOT_EMPTY;
    }
    marks = own_marks(u);
    rec->running_slot = (uint8_t)u->slot;
    rec->slot[u->slot].marks = marks;
    if ((marks & (uint8_t)HDC_BOOT_STATE_MARK_CONFIRMED) != 0U) {
        if (!u->handoff_found) {
            rec->run_state = (uint8_t)HDC_BOOT_RUN_CONFIRMED;
        }
    } else if (!u->handoff_found) {
        rec->run_state = (uint8_t)HDC_BOOT_RUN_TRIAL;
    } else {
        /* the bootloader's word on trial, degraded or rolled back stands */
    }
}

bool hdc_g4_drive_uds_init(hdc_g4_drive_uds *u, const hdc_g4_drive_uds_setup *setup)
{
    hdc_app_uds_config cfg;
    hdc_g4_flash_regs *flash_regs;
    volatile uint32_t *flash_array;
    uint32_t header_page;
    if ((u == NULL) || (setup == NULL) || (setup->drive_active == NULL) ||
        (setup->flash_regs == NULL) || (setup->flash_array == NULL)) {
        return false;
    }
    flash_regs = setup->flash_regs;
    flash_array = setup->flash_array;
    (void)memset(u, 0, sizeof *u);
    u->slot = hdc_boot_map_slot_of(setup->slot_base, (uint32_t)HDC_BOOT_HEADER_AREA_BYTES);
    if ((u->slot == HDC_BOOT_SLOT_NONE) || (hdc_boot_map_slot_base(u->slot) != setup->slot_base)) {
        return false;
    }
    u->backup = setup->backup;
    u->drive_active = setup->drive_active;
    u->active_ctx = setup->ctx;
    u->last_cycles = hdc_g4_cycles();
    /* the whole array; writable: the first page of this slot (its header area and marks) */
    header_page = hdc_g4_flash_page_size(flash_regs);
    if (hdc_g4_flash_open_window(&u->flash_state, flash_regs, flash_array, 0U,
                                 (uint32_t)HDC_G4_FLASH_SIZE,
                                 setup->slot_base - (uint32_t)HDC_BOOT_FLASH_BASE, header_page,
                                 setup->flash_poll_limit, &u->flash) != (int)HDC_FLASH_OK) {
        return false;
    }
    (void)memset(&cfg, 0, sizeof cfg);
    cfg.port.drive_active = hook_drive_active;
    cfg.port.enter_bootloader = hook_enter_bootloader;
    cfg.port.reset = hook_reset;
    cfg.port.ctx = u;
    fill_info(u, &cfg.info);
    (void)memcpy(cfg.info.serial, setup->uid, sizeof cfg.info.serial);
    cfg.flash = &u->flash;
    cfg.confirm_cycles = (uint32_t)HDC_BOOT_CONFIRM_CYCLES;
    u->ready = hdc_app_uds_init(&u->app, &cfg, uds_clock_ms(u));
    return u->ready;
}

void hdc_g4_drive_uds_receive(hdc_g4_drive_uds *u, uint32_t id, uint8_t dlc, const uint8_t *data)
{
    hdc_isotp_frame f;
    uint32_t i;
    if ((u == NULL) || !u->ready || (data == NULL)) {
        return;
    }
    f.id = id;
    f.dlc = (dlc > 8U) ? 8U : dlc;
    for (i = 0U; i < 8U; ++i) {
        f.data[i] = (i < f.dlc) ? data[i] : 0U;
    }
    u->frames_in = (u->frames_in == 0xFFFFFFFFUL) ? u->frames_in : (u->frames_in + 1U);
    (void)hdc_app_uds_receive(&u->app, &f, uds_clock_ms(u));
}

void hdc_g4_drive_uds_poll(hdc_g4_drive_uds *u, bool tx_empty)
{
    uint32_t now;
    if ((u == NULL) || !u->ready) {
        return;
    }
    now = uds_clock_ms(u);
    hdc_app_uds_poll(&u->app, now);
    if (!u->reset_pending || (!tx_empty && ((now - u->reset_asked_ms) < RESET_DRAIN_MS))) {
        return;
    }
    u->reset_pending = false;
    if (u->drive_active(u->active_ctx)) {
        u->late_refusals = (u->late_refusals == 0xFFFFFFFFUL) ? u->late_refusals
                                                              : (u->late_refusals + 1U);
        return; /* armed meanwhile: a diagnostic request never takes the arm out of control */
    }
    if (u->enter_programming) {
        hdc_g4_mailbox_put(&u->backup, HDC_G4_MAILBOX_PROGRAMMING);
    }
    u->reset_requests = (u->reset_requests == 0xFFFFFFFFUL) ? u->reset_requests
                                                            : (u->reset_requests + 1U);
    hdc_g4_system_reset(); /* on the part: does not return */
}

bool hdc_g4_drive_uds_pop(hdc_g4_drive_uds *u, uint32_t *id, uint8_t *dlc, uint8_t data[8])
{
    hdc_isotp_frame f;
    uint32_t i;
    if ((u == NULL) || !u->ready || (id == NULL) || (dlc == NULL) || (data == NULL) ||
        !hdc_app_uds_pop_frame(&u->app, uds_clock_ms(u), &f)) {
        return false;
    }
    *id = f.id;
    *dlc = f.dlc;
    for (i = 0U; i < 8U; ++i) {
        data[i] = f.data[i];
    }
    u->frames_out = (u->frames_out == 0xFFFFFFFFUL) ? u->frames_out : (u->frames_out + 1U);
    return true;
}

bool hdc_g4_drive_uds_cycle_taken(hdc_g4_drive_uds *u)
{
    return (u != NULL) && u->ready && hdc_app_uds_cycle_taken(&u->app);
}
