/* The STM32G474 bootloader's port. See boot_port.h. */
#include "boot_port.h"

#include <stddef.h>
#include <string.h>

#include "board.h"
#include "boot_ids.h"
#include "boot_keys.h"
#include "boot_map.h"
#include "boot_slots.h"
#include "boot_state_did.h"

#ifndef HDC_G4_BOOT_VERSION
#define HDC_G4_BOOT_VERSION "0.0.0+unversioned"
#endif

#define CYCLES_PER_MS (HDC_G4_SYSCLK_HZ / 1000UL)
#define SRAM_START 0x20000000UL
#define SRAM_END 0x20018000UL   /* SRAM1 + SRAM2, 96 KiB */
#define CCM_START 0x10000000UL
#define CCM_END 0x10008000UL    /* CCM SRAM, 32 KiB */
#define VECTOR_WORDS 118UL      /* 16 system entries + 102 interrupts (startup.c) */

/* The boot info block (g4_boot_info.h), at 0x0800BF00 by boot.ld. */
__attribute__((section(".boot_info"), used))
static const hdc_g4_boot_info BOOT_INFO = {
    (uint32_t)HDC_G4_BOOT_INFO_MAGIC, (uint32_t)HDC_G4_BOOT_INFO_LAYOUT,
    (uint32_t)HDC_BOOT_HW_STM32G474_REV1, 0U, HDC_G4_BOOT_VERSION};

const hdc_g4_boot_info *hdc_g4_boot_info_block(void)
{
    return &BOOT_INFO;
}

const uint16_t *hdc_g4_boot_rx_ids(uint8_t *count)
{
    /* UDS only (design 4.1): the bootloader hears nothing of the drive's protocol */
    static const uint16_t BOOT_RX_IDS[] = {(uint16_t)HDC_UDS_PHYSICAL_ID,
                                           (uint16_t)HDC_UDS_FUNCTIONAL_ID};
    if (count != NULL) {
        *count = (uint8_t)(sizeof(BOOT_RX_IDS) / sizeof(BOOT_RX_IDS[0]));
    }
    return BOOT_RX_IDS;
}

/* ---- the millisecond clock (DWT cycles; wraps every 25 s, so read at least that often) -- */

static uint32_t boot_clock_ms(hdc_g4_boot *b)
{
    const uint32_t now = hdc_g4_cycles();
    const uint32_t delta = now - b->last_cycles;
    b->last_cycles = now;
    b->now_ms += delta / CYCLES_PER_MS;
    b->cycle_rest += delta % CYCLES_PER_MS;
    if (b->cycle_rest >= CYCLES_PER_MS) {
        b->cycle_rest -= CYCLES_PER_MS;
        b->now_ms++;
    }
    return b->now_ms;
}

/* ---- the hooks of the core and the UDS profile --------------------------------------- */

static void kick(void *ctx)
{
    (void)ctx;
    hdc_g4_watchdog_feed(); /* between page erases and hash chunks */
}

static bool random_bytes(void *ctx, uint8_t *dst, uint32_t len)
{
    hdc_g4_boot *b = (hdc_g4_boot *)ctx;
    return b->rng_ok && hdc_g4_rng_fill(&b->rng, dst, len);
}

static void on_reset(void *ctx)
{
    hdc_g4_boot *b = (hdc_g4_boot *)ctx;
    b->action = HDC_G4_BOOT_RESET;
}

/* S3 expired: with an image to boot (the one decided on, or one just installed), reset into
 * it; with none, stay and wait for a tester. */
static void on_session_timeout(void *ctx)
{
    hdc_g4_boot *b = (hdc_g4_boot *)ctx;
    if ((b->decision.boot != HDC_BOOT_SLOT_NONE) ||
        (b->update.state == HDC_BOOT_UPDATE_INSTALLED)) {
        b->action = HDC_G4_BOOT_RESET;
    }
}

/* ---- power-on ------------------------------------------------------------------------- */

bool hdc_g4_boot_start(hdc_g4_boot *b, const hdc_g4_boot_setup *setup)
{
    hdc_boot_uds_config ucfg;
    hdc_g4_flash_regs *flash_regs;
    volatile uint32_t *flash_array;
    hdc_g4_rng_regs *rng_regs;
    uint32_t i;
    if ((b == NULL) || (setup == NULL) || (setup->can == NULL) || (setup->flash_regs == NULL) ||
        (setup->flash_array == NULL)) {
        return false;
    }
    flash_regs = setup->flash_regs;
    flash_array = setup->flash_array;
    rng_regs = setup->rng_regs;
    (void)memset(b, 0, sizeof *b);
    b->can = setup->can;
    b->backup = setup->backup;
    b->last_cycles = hdc_g4_cycles();
    b->action = HDC_G4_BOOT_NONE;
    /* the whole array, writable in the two slots only: the slot writer refuses the rest
     * already, and this keeps the bootloader's pages, the reserved pages and the store out
     * of reach of any path through the core */
    if (hdc_g4_flash_open_window(&b->flash_state, flash_regs, flash_array, 0U,
                                 (uint32_t)HDC_G4_FLASH_SIZE, (uint32_t)HDC_G4_BOOT_WRITE_FROM,
                                 (uint32_t)HDC_G4_BOOT_WRITE_TO - (uint32_t)HDC_G4_BOOT_WRITE_FROM,
                                 setup->flash_poll_limit, &b->flash) != (int)HDC_FLASH_OK) {
        return false;
    }
    if (!hdc_boot_map_fits(&b->flash)) {
        return false;
    }
    b->rng_ok = (rng_regs != NULL) &&
                hdc_g4_rng_init(&b->rng, rng_regs, (uint32_t)HDC_G4_BOOT_RNG_POLLS);
    b->cfg.hardware_id = (uint32_t)HDC_BOOT_HW_STM32G474_REV1;
    b->cfg.keys = hdc_boot_built_in_keys();
    b->cfg.kick = kick;
    b->cfg.kick_ctx = b;
    b->power_on_result = hdc_boot_power_on(&b->flash, &b->cfg, b->slots, &b->decision);
    if (!hdc_boot_update_init(&b->update, &b->flash, &b->cfg, &b->decision, b->slots)) {
        return false;
    }
    (void)memset(&ucfg, 0, sizeof ucfg);
    ucfg.port.random = random_bytes;
    ucfg.port.reset = on_reset;
    ucfg.port.session_timeout = on_session_timeout;
    ucfg.port.ctx = b;
    ucfg.update = &b->update;
    ucfg.boot_cfg = &b->cfg;
    ucfg.decision = b->decision;
    ucfg.slots[0] = b->slots[0];
    ucfg.slots[1] = b->slots[1];
    ucfg.programming = setup->programming;
    for (i = 0U; i < (uint32_t)HDC_UDS_VERSION_BYTES; ++i) {
        ucfg.boot_version[i] = (uint8_t)BOOT_INFO.version[i];
    }
    (void)memcpy(ucfg.serial, setup->uid, sizeof ucfg.serial);
    if (!hdc_boot_uds_init(&b->uds, &ucfg, boot_clock_ms(b))) {
        return false;
    }
    /* an image to boot and nobody asked for the bootloader: listen first (design 3.2) */
    b->listening = !setup->programming && (b->decision.boot != HDC_BOOT_SLOT_NONE);
    b->listen_start_ms = b->now_ms;
    return true;
}

/* ---- one pass -------------------------------------------------------------------------- */

hdc_g4_boot_action hdc_g4_boot_pass(hdc_g4_boot *b)
{
    hdc_fdcan_frame rx;
    hdc_isotp_frame f;
    uint32_t now;
    uint32_t n;
    uint32_t i;
    if (b == NULL) {
        return HDC_G4_BOOT_NONE;
    }
    now = boot_clock_ms(b);
    b->passes = (b->passes == 0xFFFFFFFFUL) ? b->passes : (b->passes + 1U);
    for (n = 0U; (n < (uint32_t)HDC_FDCAN_RX_RING) && hdc_fdcan_receive(b->can, &rx); ++n) {
        f.id = rx.id;
        f.dlc = rx.dlc;
        for (i = 0U; i < 8U; ++i) {
            f.data[i] = rx.data[i];
        }
        (void)hdc_boot_uds_receive(&b->uds, &f, now);
    }
    hdc_boot_uds_poll(&b->uds, now);
    now = boot_clock_ms(b); /* the poll may have erased or hashed for a while */
    while ((hdc_fdcan_tx_free(b->can) > 0U) && hdc_boot_uds_pop_frame(&b->uds, now, &f)) {
        hdc_fdcan_frame out;
        out.id = f.id;
        out.dlc = f.dlc;
        for (i = 0U; i < 8U; ++i) {
            out.data[i] = f.data[i];
        }
        (void)hdc_fdcan_send(b->can, &out); /* bus-off: the tester's timeout covers it */
    }
    hdc_fdcan_service(b->can);
    if (b->action != HDC_G4_BOOT_NONE) {
        return b->action;
    }
    if (b->listening) {
        if (hdc_boot_uds_session(&b->uds) == (uint8_t)HDC_UDS_SESSION_PROGRAMMING) {
            b->listening = false; /* a tester caught the window: stay until it is done */
        } else if ((now - b->listen_start_ms) >= (uint32_t)HDC_G4_BOOT_LISTEN_MS) {
            b->listening = false;
            return HDC_G4_BOOT_JUMP;
        } else {
            /* still listening */
        }
    }
    return HDC_G4_BOOT_NONE;
}

bool hdc_g4_boot_leave_for_slot(const hdc_g4_boot *b)
{
    hdc_g4_handoff h;
    if ((b == NULL) || (b->decision.boot == HDC_BOOT_SLOT_NONE)) {
        return false;
    }
    hdc_boot_state_from_decision(&b->decision, b->slots, b->decision.boot, false, &h.state);
    (void)memcpy(h.key_fingerprints, b->uds.key_fingerprints, sizeof h.key_fingerprints);
    hdc_g4_handoff_put(&b->backup, &h);
    hdc_g4_mailbox_put(&b->backup, (b->decision.boot == HDC_BOOT_SLOT_A) ? HDC_G4_MAILBOX_BOOT_A
                                                                        : HDC_G4_MAILBOX_BOOT_B);
    return true;
}

/* ---- reset-then-jump ------------------------------------------------------------------- */

/* A slot's first two vectors: a stack in SRAM or CCM SRAM, 8-aligned (AAPCS), and a Thumb
 * reset handler past the table, inside the slot. */
static bool vectors_plausible(uint32_t slot_base, uint32_t msp, uint32_t pc)
{
    const uint32_t table = slot_base + (uint32_t)HDC_BOOT_HEADER_AREA_BYTES;
    const uint32_t code = pc & ~(uint32_t)1U;
    const bool sram = (msp > SRAM_START) && (msp <= SRAM_END);
    const bool ccm = (msp > CCM_START) && (msp <= CCM_END);
    return (sram || ccm) && ((msp % 8U) == 0U) && ((pc & 1U) == 1U) &&
           (code >= (table + (4U * VECTOR_WORDS))) && (code < (slot_base + (uint32_t)HDC_BOOT_SLOT_BYTES));
}

hdc_g4_mailbox_command hdc_g4_boot_at_reset(const hdc_g4_backup *b,
                                            volatile uint32_t *flash_array, hdc_g4_jump *jump,
                                            bool *jump_ok)
{
    const hdc_g4_mailbox_command cmd = hdc_g4_mailbox_take(b);
    hdc_boot_slot slot;
    uint32_t table;
    uint32_t word;
    uint64_t sp;
    uint64_t pc;
    if ((jump == NULL) || (jump_ok == NULL)) {
        return cmd;
    }
    *jump_ok = false;
    if (((cmd != HDC_G4_MAILBOX_BOOT_A) && (cmd != HDC_G4_MAILBOX_BOOT_B)) || (flash_array == NULL)) {
        return cmd;
    }
    slot = (cmd == HDC_G4_MAILBOX_BOOT_A) ? HDC_BOOT_SLOT_A : HDC_BOOT_SLOT_B;
    table = hdc_boot_map_slot_base(slot) + (uint32_t)HDC_BOOT_HEADER_AREA_BYTES;
    word = (table - (uint32_t)HDC_BOOT_FLASH_BASE) / 4U;
    sp = hdc_g4_ecc_load(&flash_array[word]);
    pc = hdc_g4_ecc_load(&flash_array[word + 1U]);
    if (((sp >> 32) != 0U) || ((pc >> 32) != 0U)) {
        return cmd; /* an ECC error in the table: the bootloader decides again */
    }
    jump->vtor = table;
    jump->msp = (uint32_t)sp;
    jump->pc = (uint32_t)pc;
    *jump_ok = vectors_plausible(hdc_boot_map_slot_base(slot), jump->msp, jump->pc);
    return cmd;
}
