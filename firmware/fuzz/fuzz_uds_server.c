/* libFuzzer harness: the bootloader's UDS server (uds_server.c in the bootloader profile,
 * boot_uds.c) and its ISO-TP reception (isotp.c), on the real core (boot_update, boot_image,
 * boot_slots, boot_security, boot_decide) over the 512 KiB RAM medium (ram_flash.h), whose
 * slot A holds a valid, confirmed image signed with the development key (uds_fixture.h,
 * written by make_uds_seeds.py from tools/keys/dev). The port's hooks are the harness's: a
 * fixed RNG output (so the fixture's unlock key fits the seed; the RNG can also fail), resets
 * carried out as new power-ons, a millisecond clock that only the input moves on (and a slow
 * medium: each page erase may take 0-40 ms of it). Every property is uds_monitor.h's. A run
 * has at most POWER_CYCLES power-ons after the first (each classifies both slots: Ed25519
 * verifies are most of its time); a reset past them ends it.
 *
 * Input: a start byte, then operations until the input ends.
 *   start: bits 0-1 slot B: 0 erased, 1 the fuzzer's bytes (u16 length, bytes), 2 the
 *          fixture's B image installed with an older sequence than A, 3 installed newer and
 *          untried (a trial boot of B); bit 2 the first power-on in the programming session
 *          (entered on request); bit 3 the medium's ECC mode; bits 4-5 where the clock starts
 *          (0, 0x7FFFF000, 0xFFFFF000, 0xFFFFFF00: the wrap of every timer)
 *   op:    low nibble what, high nibble arg:
 *     0 frame     u8 id (0 0x7E0, 1 0x7DF, 2 0x7E8, 3 0x7E1, else the next u16 & 0x7FF),
 *                 u8 DLC (0-15, as given), 8 data bytes; then one pass
 *     1 request   u16 length (1-4095), the bytes, sent as a tester does (SF, or FF and the
 *                 CFs once the server's FC said CTS); arg bit 0 functional (if it fits a SF),
 *                 bit 1 wait for the final answer (passes 1 ms apart), bit 2 short frames
 *                 (DLC = bytes used),
 *                 bit 3 a pass after every CF
 *     2 tick      u8 t: t ms (t < 200) or (t - 199) x 250 ms, a pass every 50 ms
 *     3 unlock    the 1 s power-on delay waited out, DSC 02, requestSeed, sendKey with the
 *                 fixture's key (arg bit 0: one bit of it flipped)
 *     4 erase     FF00 on the fixture image's size (arg 0), the whole slot (1), slot A (2),
 *                 the target's first page (3); bit 3 wait for the final answer
 *     5 download  RequestDownload of the fixture's B image, its blocks (arg bits 0-1: 2048,
 *                 1024, 256, 65 bytes), bit 2 one byte changed (u16 where, u8 xor), bit 3
 *                 then RequestTransferExit
 *     6 check     FF01
 *     7 reset     a power cycle: the power back, a new power-on (arg bit 0: programming)
 *     8 cut       the power goes after u8 n more flash operations (arg bit 0: that one torn)
 *     9 power     the power back and a new power-on, in the default session
 *    10 slow      each page erase takes (arg % 5) x 10 ms
 *    11 rng       the RNG fails (arg bit 0) or works
 *    12 fc        the tester's answer to the server's first frames: arg 0 CTS, 1 WAIT then
 *                 CTS, 2 overflow, 3 none
 *    13 passes    arg + 1 passes, no time passing
 *    14 block     TransferData: u8 counter, u16 offset, u16 length (% 2100) of the fixture's B
 *                 image (zeros past its end); arg bit 1 wait
 *    15 dids      ReadDataByIdentifier of all seven DIDs (a multi-frame answer)
 * At the end: passes until the server is idle, the power back, a last power-on, and slot A
 * compared with what the harness put there. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "boot_decide.h"
#include "boot_ids.h"
#include "boot_keys.h"
#include "boot_map.h"
#include "boot_slots.h"
#include "boot_uds.h"
#include "boot_update.h"
#include "fuzz_input.h"
#include "ram_flash.h"
#include "uds_fixture.h"
#include "uds_monitor.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

enum {
    PAGE = 2048,
    PAGES = HDC_BOOT_FLASH_BYTES / PAGE,
    UNIT = 8,
    TICK_STEP_MS = 50,           /* a pass at least this often: a slow port loop */
    POWER_CYCLES = 4,            /* power-ons after the first: each costs Ed25519 verifies */
    WAIT_PASSES = 1500,          /* > a whole slot's erase steps, and N_Bs (1 s) */
    SETTLE_PASSES = 400,
    SECURITY_DELAY_MS = 1000,
    MAX_BLOCK = 2048,
    PHYSICAL = 0x7E0,
    FUNCTIONAL = 0x7DF,
    RESPONSE = 0x7E8,
    FC_CTS = 0,
    FC_WAIT = 1,
    FC_OVERFLOW = 2,
    FC_NONE = 3
};

/* slot A's whole image lies in its header page: the page is what the harness compares */
typedef char fixture_a_fits_its_header_page[(sizeof UDS_FIXTURE_IMAGE_A <= (size_t)PAGE) ? 1 : -1];

static const uint32_t CLOCK_ORIGINS[4] = {0U, 0x7FFFF000UL, 0xFFFFF000UL, 0xFFFFFF00UL};
static const uint16_t BLOCK_SIZES[4] = {2048U, 1024U, 256U, 65U};
static const uint8_t ALL_DIDS[15] = {0x22, 0xF1, 0x80, 0xF1, 0x86, 0xF1, 0x89, 0xF1,
                                     0x91, 0xF1, 0x8C, 0xFD, 0x00, 0xFD, 0x01};

typedef struct {
    hdc_ram_flash rf;
    hdc_flash ram;               /* the RAM medium itself: the harness's own writes */
    hdc_flash_ops ops;           /* the monitored medium the core gets */
    hdc_flash flash;
    hdc_boot_config cfg;
    hdc_boot_slot_info slots[2];
    hdc_boot_decision decision;
    hdc_boot_update update;
    hdc_boot_uds uds;
    uds_monitor mon;
    uint32_t now;
    uint32_t power_on_ms;
    uint32_t erase_ms;           /* simulated time per page erase */
    bool rng_ok;
    bool reset_requested;
    bool stopped;                /* a reset beyond POWER_CYCLES: the run ends */
    uint32_t power_cycles;
    bool programming;            /* this power-on entered on request */
    bool fc_due;                 /* the server sent a first frame: the tester answers */
    uint8_t fc_mode;
    uint8_t server_fc;           /* flow status of the server's last FC, 0xFF none */
    uint8_t header_page_a[PAGE]; /* slot A's header page as set up */
    uint8_t cells[HDC_BOOT_FLASH_BYTES];
    uint8_t ecc[HDC_BOOT_FLASH_BYTES / UNIT / 8];
} uds_run;

static uint32_t slot_offset(hdc_boot_slot slot)
{
    return hdc_boot_map_slot_base(slot) - (uint32_t)HDC_BOOT_FLASH_BASE;
}

/* ---- the monitored medium ---- */

static int mon_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    uds_run *r = (uds_run *)ctx;
    return r->ram.ops->read(r->ram.ctx, offset, dst, len);
}

static int mon_erase(void *ctx, uint32_t page)
{
    uds_run *r = (uds_run *)ctx;
    uds_monitor_erase(&r->mon, page, (uint32_t)PAGE);
    r->now += r->erase_ms;
    return r->ram.ops->erase_page(r->ram.ctx, page);
}

static int mon_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len)
{
    uds_run *r = (uds_run *)ctx;
    uds_monitor_program(&r->mon, offset, len);
    return r->ram.ops->program(r->ram.ctx, offset, src, len);
}

/* ---- the port's hooks ---- */

static bool port_random(void *ctx, uint8_t *dst, uint32_t len)
{
    const uds_run *r = (const uds_run *)ctx;
    uint32_t i;
    if (!r->rng_ok) {
        return false;
    }
    for (i = 0U; i < len; ++i) {
        dst[i] = UDS_FIXTURE_RANDOM[i % sizeof UDS_FIXTURE_RANDOM];
    }
    return true;
}

static void port_reset(void *ctx)
{
    ((uds_run *)ctx)->reset_requested = true;
}

static void port_session_timeout(void *ctx)
{
    uds_run *r = (uds_run *)ctx;
    if (r->programming && (r->decision.boot != HDC_BOOT_SLOT_NONE)) {
        r->reset_requested = true;   /* as both ports: back to the image */
    }
}

/* A power-on: the power back, classify and decide (a trial writes its tried mark, unwatched:
 * the server's writes are what the monitor judges), the download and the UDS server. */
static void power_on(uds_run *r, bool programming)
{
    hdc_boot_uds_config ucfg;
    static const char VERSION[] = "hdc-boot fuzz";
    r->power_cycles++;
    r->mon.armed = false;
    hdc_ram_flash_cut_after(&r->rf, -1, false);
    (void)hdc_boot_power_on(&r->flash, &r->cfg, r->slots, &r->decision);
    uds_monitor_power_on(&r->mon, r->decision.boot, r->decision.target);
    if (!hdc_boot_update_init(&r->update, &r->flash, &r->cfg, &r->decision, r->slots)) {
        uds_violation("a power-on with an image has no download target");
    }
    memset(&ucfg, 0, sizeof ucfg);
    ucfg.port.random = port_random;
    ucfg.port.reset = port_reset;
    ucfg.port.session_timeout = port_session_timeout;
    ucfg.port.ctx = r;
    ucfg.update = &r->update;
    ucfg.boot_cfg = &r->cfg;
    ucfg.decision = r->decision;
    ucfg.slots[0] = r->slots[0];
    ucfg.slots[1] = r->slots[1];
    ucfg.programming = programming;
    memcpy(ucfg.boot_version, VERSION, sizeof VERSION);
    memcpy(ucfg.serial, UDS_FIXTURE_UID, sizeof ucfg.serial);
    if (!hdc_boot_uds_init(&r->uds, &ucfg, r->now)) {
        uds_violation("the bootloader's UDS profile refused its configuration");
    }
    r->power_on_ms = r->now;
    r->programming = programming;
    r->reset_requested = false;
    r->fc_due = false;
}

/* ---- the tester's side of the bus ---- */

static void feed(uds_run *r, uint32_t id, uint8_t dlc, const uint8_t d[8])
{
    hdc_isotp_frame f;
    f.id = id;
    f.dlc = dlc;
    memcpy(f.data, d, sizeof f.data);
    (void)hdc_boot_uds_receive(&r->uds, &f, r->now);
}

static void answer_first_frame(uds_run *r)
{
    uint8_t d[8];
    if (r->fc_mode == (uint8_t)FC_NONE) {
        return;   /* the server's N_Bs runs out */
    }
    memset(d, 0xAA, sizeof d);
    d[0] = (uint8_t)(0x30U | ((r->fc_mode == (uint8_t)FC_OVERFLOW) ? 2U : 0U));
    d[1] = 0U;
    d[2] = 0U;
    if (r->fc_mode == (uint8_t)FC_WAIT) {
        d[0] = 0x31U;
        feed(r, (uint32_t)PHYSICAL, 8U, d);
        d[0] = 0x30U;   /* then clear to send */
    }
    feed(r, (uint32_t)PHYSICAL, 8U, d);
}

/* One pass of a port's loop: poll, every frame out (checked), the tester's flow control. */
static void pass(uds_run *r)
{
    hdc_isotp_frame f;
    hdc_boot_uds_poll(&r->uds, r->now);
    while (hdc_boot_uds_pop_frame(&r->uds, r->now, &f)) {
        uds_monitor_frame(&r->mon, &f, r->now);
        if ((f.data[0] >> 4) == 1U) {
            r->fc_due = true;
        } else if ((f.data[0] >> 4) == 3U) {
            r->server_fc = (uint8_t)(f.data[0] & 0x0FU);
        } else {
            /* single and consecutive frames: nothing to answer */
        }
    }
    uds_monitor_tick(&r->mon, r->now);
    if (r->fc_due) {
        r->fc_due = false;
        answer_first_frame(r);
    }
    if (r->reset_requested) {
        r->reset_requested = false;
        if (r->power_cycles <= (uint32_t)POWER_CYCLES) {
            power_on(r, false);
        } else {
            r->stopped = true;   /* no more passes on a server that asked for a reset */
        }
    }
}

/* A power cycle the input asks for, while the budget lasts. */
static void power_cycle(uds_run *r, bool programming)
{
    if (r->power_cycles <= (uint32_t)POWER_CYCLES) {
        power_on(r, programming);
    }
}

static void tick(uds_run *r, uint32_t ms)
{
    uint32_t left = ms;
    while ((left > 0U) && !r->stopped) {
        const uint32_t step = (left < (uint32_t)TICK_STEP_MS) ? left : (uint32_t)TICK_STEP_MS;
        r->now += step;
        left -= step;
        pass(r);
    }
}

/* Passes, 1 ms apart, until the server gave a final answer or has nothing left to do. */
static void wait_answer(uds_run *r, uint32_t finals_before)
{
    uint32_t i;
    for (i = 0U; (i < (uint32_t)WAIT_PASSES) && (r->mon.finals == finals_before) &&
                 !hdc_uds_server_idle(&r->uds.server) && !r->stopped;
         ++i) {
        r->now++;
        pass(r);
    }
}

enum { REQ_FUNCTIONAL = 1, REQ_WAIT = 2, REQ_SHORT = 4, REQ_CF_PASS = 8 };

static void send_request(uds_run *r, const uint8_t *msg, uint32_t n, uint8_t flags)
{
    const uint32_t finals = r->mon.finals;
    const bool functional = ((flags & (uint8_t)REQ_FUNCTIONAL) != 0U) && (n <= 7U);
    const uint32_t id = functional ? (uint32_t)FUNCTIONAL : (uint32_t)PHYSICAL;
    uint8_t d[8];
    uint32_t off;
    uint32_t k;
    uint8_t sn = 1U;
    memset(d, 0xAA, sizeof d);
    if (n <= 7U) {
        d[0] = (uint8_t)n;
        memcpy(&d[1], msg, n);
        feed(r, id, ((flags & (uint8_t)REQ_SHORT) != 0U) ? (uint8_t)(1U + n) : 8U, d);
        pass(r);
    } else {
        d[0] = (uint8_t)(0x10U | (n >> 8));
        d[1] = (uint8_t)(n & 0xFFU);
        memcpy(&d[2], msg, 6U);
        r->server_fc = 0xFFU;
        feed(r, id, 8U, d);
        pass(r);
        if (r->server_fc != 0U) {
            return;   /* no clear-to-send: overflow, or the server still holds a request */
        }
        for (off = 6U; off < n; off += k) {
            k = ((n - off) < 7U) ? (n - off) : 7U;
            memset(d, 0xAA, sizeof d);
            d[0] = (uint8_t)(0x20U | sn);
            memcpy(&d[1], &msg[off], k);
            feed(r, id, ((flags & (uint8_t)REQ_SHORT) != 0U) ? (uint8_t)(1U + k) : 8U, d);
            sn = (uint8_t)((sn + 1U) & 0x0FU);
            if ((flags & (uint8_t)REQ_CF_PASS) != 0U) {
                pass(r);
            }
        }
        pass(r);
    }
    if ((flags & (uint8_t)REQ_WAIT) != 0U) {
        wait_answer(r, finals);
    }
}

static void put_u32be(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* ---- the operations ---- */

static void op_frame(uds_run *r, fuzz_input *in)
{
    static const uint32_t IDS[4] = {PHYSICAL, FUNCTIONAL, RESPONSE, 0x7E1};
    const uint8_t sel = fuzz_u8(in);
    uint32_t id = (sel < 4U) ? IDS[sel] : ((uint32_t)fuzz_u16(in) & 0x7FFU);
    uint8_t dlc = (uint8_t)(fuzz_u8(in) & 0x0FU);
    uint8_t d[8];
    fuzz_bytes(in, d, sizeof d);
    feed(r, id, dlc, d);
    pass(r);
}

static void op_request(uds_run *r, fuzz_input *in, uint8_t arg)
{
    uint8_t msg[HDC_ISOTP_MAX_MESSAGE];
    const uint32_t n = 1U + ((uint32_t)fuzz_u16(in) % (uint32_t)HDC_ISOTP_MAX_MESSAGE);
    fuzz_bytes(in, msg, n);
    send_request(r, msg, n, arg);
}

static void op_unlock(uds_run *r, uint8_t arg)
{
    static const uint8_t DSC_PROGRAMMING[2] = {0x10, 0x02};
    static const uint8_t SEED[2] = {0x27, 0x01};
    uint8_t key[2U + sizeof UDS_FIXTURE_KEY];
    const uint32_t since = r->now - r->power_on_ms;
    if (since < (uint32_t)SECURITY_DELAY_MS) {
        tick(r, (uint32_t)SECURITY_DELAY_MS - since);
    }
    send_request(r, DSC_PROGRAMMING, sizeof DSC_PROGRAMMING, REQ_WAIT);
    send_request(r, SEED, sizeof SEED, REQ_WAIT);
    key[0] = 0x27;
    key[1] = 0x02;
    memcpy(&key[2], UDS_FIXTURE_KEY, sizeof UDS_FIXTURE_KEY);
    if ((arg & 1U) != 0U) {
        key[2U + (arg >> 1)] ^= 0x10U;
    }
    send_request(r, key, sizeof key, REQ_WAIT);
}

static void op_erase(uds_run *r, uint8_t arg)
{
    uint8_t req[13] = {0x31, 0x01, 0xFF, 0x00, 0x44};
    uint32_t address = hdc_boot_map_slot_base(HDC_BOOT_SLOT_B);
    uint32_t size = (uint32_t)sizeof UDS_FIXTURE_IMAGE_B;
    switch (arg & 3U) {
    case 1U:
        size = (uint32_t)HDC_BOOT_SLOT_BYTES;
        break;
    case 2U:
        address = hdc_boot_map_slot_base(HDC_BOOT_SLOT_A);
        break;
    case 3U:
        size = (uint32_t)PAGE;
        break;
    default:
        break;
    }
    put_u32be(&req[5], address);
    put_u32be(&req[9], size);
    send_request(r, req, sizeof req, ((arg & 8U) != 0U) ? (uint8_t)REQ_WAIT : 0U);
}

static void op_download(uds_run *r, fuzz_input *in, uint8_t arg)
{
    uint8_t req[11] = {0x34, 0x00, 0x44};
    uint8_t block[2U + MAX_BLOCK];
    const uint32_t len = (uint32_t)sizeof UDS_FIXTURE_IMAGE_B;
    const uint32_t bs = BLOCK_SIZES[arg & 3U];
    uint32_t where = len;   /* no byte changed */
    uint8_t mask = 0U;
    uint32_t off;
    uint8_t counter = 1U;
    static const uint8_t EXIT[1] = {0x37};
    if ((arg & 4U) != 0U) {
        where = (uint32_t)fuzz_u16(in) % len;
        mask = (uint8_t)(fuzz_u8(in) | 1U);
    }
    put_u32be(&req[3], hdc_boot_map_slot_base(HDC_BOOT_SLOT_B));
    put_u32be(&req[7], len);
    send_request(r, req, sizeof req, REQ_WAIT);
    for (off = 0U; off < len; off += bs) {
        const uint32_t n = ((len - off) < bs) ? (len - off) : bs;
        block[0] = 0x36;
        block[1] = counter;
        memcpy(&block[2], &UDS_FIXTURE_IMAGE_B[off], n);
        if ((where >= off) && (where < (off + n))) {
            block[2U + (where - off)] ^= mask;
        }
        send_request(r, block, 2U + n, REQ_WAIT);
        counter = (uint8_t)(counter + 1U);
    }
    if ((arg & 8U) != 0U) {
        send_request(r, EXIT, sizeof EXIT, REQ_WAIT);
    }
}

static void op_block(uds_run *r, fuzz_input *in, uint8_t arg)
{
    uint8_t block[2U + 2100U];
    const uint8_t counter = fuzz_u8(in);
    const uint32_t off = fuzz_u16(in);
    const uint32_t n = (uint32_t)fuzz_u16(in) % 2100U;
    uint32_t i;
    block[0] = 0x36;
    block[1] = counter;
    for (i = 0U; i < n; ++i) {
        block[2U + i] = ((off + i) < (uint32_t)sizeof UDS_FIXTURE_IMAGE_B) ? UDS_FIXTURE_IMAGE_B[off + i] : 0U;
    }
    send_request(r, block, 2U + n, (uint8_t)(arg & (uint8_t)REQ_WAIT));
}

static void start(uds_run *r, fuzz_input *in)
{
    const uint8_t s = fuzz_u8(in);
    const uint32_t b = slot_offset(HDC_BOOT_SLOT_B);
    const uint32_t a = slot_offset(HDC_BOOT_SLOT_A);
    uint32_t n;
    memset(r, 0, offsetof(uds_run, cells));
    if (!hdc_ram_flash_init_on(&r->rf, &r->ram, r->cells, (uint32_t)sizeof r->cells, r->ecc,
                               (uint32_t)sizeof r->ecc, (uint32_t)PAGE, (uint32_t)PAGES, (uint32_t)UNIT)) {
        uds_violation("the harness's medium does not fit the RAM flash");
    }
    hdc_ram_flash_set_ecc(&r->rf, (s & 8U) != 0U);
    r->ops.read = mon_read;
    r->ops.erase_page = mon_erase;
    r->ops.program = mon_program;
    r->flash = r->ram;
    r->flash.ops = &r->ops;
    r->flash.ctx = r;
    r->cfg.hardware_id = (uint32_t)HDC_BOOT_HW_LINUX_X86_64;
    r->cfg.keys = hdc_boot_built_in_keys();
    r->now = CLOCK_ORIGINS[(s >> 4) & 3U];
    r->rng_ok = true;
    r->fc_mode = (uint8_t)FC_CTS;
    /* slot A: the confirmed image every power-on must be able to fall back to */
    memcpy(&r->cells[a], UDS_FIXTURE_IMAGE_A, sizeof UDS_FIXTURE_IMAGE_A);
    if ((hdc_boot_mark_installed(&r->ram, HDC_BOOT_SLOT_A, 1U) != (int)HDC_FLASH_OK) ||
        (hdc_boot_mark_tried(&r->ram, HDC_BOOT_SLOT_A) != (int)HDC_FLASH_OK) ||
        (hdc_boot_mark_confirmed(&r->ram, HDC_BOOT_SLOT_A) != (int)HDC_FLASH_OK)) {
        uds_violation("the harness could not set slot A up");
    }
    memcpy(r->header_page_a, &r->cells[a], sizeof r->header_page_a);
    switch (s & 3U) {
    case 1U:
        n = (uint32_t)fuzz_u16(in) % ((uint32_t)HDC_BOOT_SLOT_BYTES + 1U);
        fuzz_bytes(in, &r->cells[b], n);
        break;
    case 2U:
    case 3U:
        memcpy(&r->cells[b], UDS_FIXTURE_IMAGE_B, sizeof UDS_FIXTURE_IMAGE_B);
        if (hdc_boot_mark_installed(&r->ram, HDC_BOOT_SLOT_B, ((s & 3U) == 2U) ? 0U : 2U) != (int)HDC_FLASH_OK) {
            uds_violation("the harness could not set slot B up");
        }
        break;
    default:
        break;
    }
    uds_monitor_init(&r->mon, r->cells, (uint32_t)HDC_BOOT_HW_LINUX_X86_64, UDS_FIXTURE_IMAGE_KEY);
    uds_monitor_trust(&r->mon, HDC_BOOT_SLOT_A, r->header_page_a, (uint32_t)sizeof r->header_page_a);
    power_on(r, (s & 4U) != 0U);
}

static void finish(uds_run *r)
{
    const uint32_t a = slot_offset(HDC_BOOT_SLOT_A);
    uint32_t i;
    for (i = 0U; (i < (uint32_t)SETTLE_PASSES) && !hdc_uds_server_idle(&r->uds.server) &&
                 !r->stopped;
         ++i) {
        r->now += (uint32_t)TICK_STEP_MS;
        pass(r);
    }
    power_on(r, false);
    if (memcmp(&r->cells[a], r->header_page_a, sizeof r->header_page_a) != 0) {
        uds_violation("slot A (the confirmed image) changed");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uds_run r;
    fuzz_input in;
    fuzz_input_init(&in, data, size);
    start(&r, &in);
    while (fuzz_input_more(&in) && !r.stopped) {
        const uint8_t op = fuzz_u8(&in);
        const uint8_t arg = (uint8_t)(op >> 4);
        switch (op & 15U) {
        case 0U:
            op_frame(&r, &in);
            break;
        case 1U:
            op_request(&r, &in, arg);
            break;
        case 2U: {
            const uint32_t t = fuzz_u8(&in);
            tick(&r, (t < 200U) ? t : ((t - 199U) * 250U));
            break;
        }
        case 3U:
            op_unlock(&r, arg);
            break;
        case 4U:
            op_erase(&r, arg);
            break;
        case 5U:
            op_download(&r, &in, arg);
            break;
        case 6U: {
            static const uint8_t CHECK[4] = {0x31, 0x01, 0xFF, 0x01};
            send_request(&r, CHECK, sizeof CHECK, REQ_WAIT);
            break;
        }
        case 7U:
            power_cycle(&r, (arg & 1U) != 0U);
            break;
        case 8U:
            hdc_ram_flash_cut_after(&r.rf, (int32_t)fuzz_u8(&in), (arg & 1U) != 0U);
            break;
        case 9U:
            power_cycle(&r, false);
            break;
        case 10U:
            r.erase_ms = (uint32_t)(arg % 5U) * 10U;
            break;
        case 11U:
            r.rng_ok = (arg & 1U) == 0U;
            break;
        case 12U:
            r.fc_mode = (uint8_t)(arg & 3U);
            break;
        case 13U: {
            uint32_t i;
            for (i = 0U; i <= arg; ++i) {
                pass(&r);
            }
            break;
        }
        case 14U:
            op_block(&r, &in, arg);
            break;
        default:
            send_request(&r, ALL_DIDS, sizeof ALL_DIDS, REQ_WAIT);
            break;
        }
    }
    finish(&r);
    return 0;
}
