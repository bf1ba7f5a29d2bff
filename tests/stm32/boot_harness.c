/* Host harness for the STM32G474 bootloader's port (boot_port.c) on the register-level fakes:
 * FDCAN1, the whole flash array, RNG, RCC/PWR/TAMP. The two board calls boot_port.c makes
 * (the DWT cycle counter, the IWDG feed) are stubbed: the cycle counter is the fake's PCLK1
 * clock, moved on by every read (cycle_step), so the listen window and the UDS timers see
 * time pass; the feeds are counted. */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "boot_harness.h"
#include "boot_port.h"
#include "fake_g4.h"
#include "g4_mailbox.h"
#include "g4_rng.h"

static uint32_t cycle_step = 17000U; /* 100 us per read */
static uint32_t feeds;
static hdc_g4_boot boot;
static hdc_g4_rng rng;

uint32_t hdc_g4_cycles(void)
{
    fake_clock_advance(cycle_step);
    return fake_clock_now();
}

void hdc_g4_watchdog_feed(void) { feeds++; }

hdc_fdcan *h_can_driver(void);              /* fake_g4.c */
hdc_g4_flash_regs *h_flash_regs_token(void);
volatile uint32_t *h_flash_array(void);
hdc_g4_rcc_regs *h_rcc_token(void);
hdc_g4_pwr_regs *h_pwr_token(void);
hdc_g4_tamp_regs *h_tamp_token(void);
hdc_g4_rng_regs *h_rng_token(void);

static hdc_g4_backup backup(void)
{
    hdc_g4_backup b;
    b.tamp = h_tamp_token();
    b.pwr = h_pwr_token();
    b.rcc = h_rcc_token();
    return b;
}

void h_boot_set_cycle_step(uint32_t cycles) { cycle_step = cycles; }
uint32_t h_boot_watchdog_feeds(void) { return feeds; }

/* What boot_main does after the clocks: FDCAN on the UDS ids, then the port's start. */
int h_boot_start(int programming)
{
    hdc_g4_boot_setup setup;
    uint8_t n;
    const uint16_t *ids = hdc_g4_boot_rx_ids(&n);
    int st = h_can_init(ids, n, 170000000UL, 1000000UL, 0);
    uint32_t i;
    if (st != 0) {
        return 100 + st;
    }
    feeds = 0U;
    memset(&boot, 0xA5, sizeof boot); /* RAM after a reset holds anything */
    memset(&setup, 0, sizeof setup);
    setup.can = h_can_driver();
    setup.flash_regs = h_flash_regs_token();
    setup.flash_array = h_flash_array();
    setup.flash_poll_limit = 100000U;
    setup.rng_regs = h_rng_token();
    setup.backup = backup();
    for (i = 0U; i < sizeof setup.uid; ++i) {
        setup.uid[i] = (uint8_t)(0x10U + i);
    }
    setup.programming = programming != 0;
    return hdc_g4_boot_start(&boot, &setup) ? 0 : 1;
}

int h_boot_pass(void) { return (int)hdc_g4_boot_pass(&boot); }
int h_boot_leave(void) { return hdc_g4_boot_leave_for_slot(&boot) ? 1 : 0; }
uint32_t h_boot_uds_session(void) { return hdc_boot_uds_session(&boot.uds); }

uint32_t h_boot_stat(const char *name)
{
    if (strcmp(name, "rule") == 0) return (uint32_t)boot.decision.rule;
    if (strcmp(name, "boot") == 0) return (uint32_t)(int32_t)boot.decision.boot;
    if (strcmp(name, "target") == 0) return (uint32_t)(int32_t)boot.decision.target;
    if (strcmp(name, "protected") == 0) return (uint32_t)(int32_t)boot.decision.protected_slot;
    if (strcmp(name, "write_tried") == 0) return boot.decision.write_tried;
    if (strcmp(name, "power_on_result") == 0) return (uint32_t)boot.power_on_result;
    if (strcmp(name, "listening") == 0) return boot.listening;
    if (strcmp(name, "rng_ok") == 0) return boot.rng_ok;
    if (strcmp(name, "now_ms") == 0) return boot.now_ms;
    if (strcmp(name, "update_state") == 0) return (uint32_t)boot.update.state;
    if (strcmp(name, "last_refusal") == 0) return (uint32_t)boot.update.last_refusal;
    if (strcmp(name, "ecc_errors") == 0) return boot.flash_state.ecc_errors;
    if (strcmp(name, "write_offset") == 0) return boot.flash_state.write_offset;
    if (strcmp(name, "write_size") == 0) return boot.flash_state.write_size;
    return 0xDEADBEEFUL;
}

/* cls, reason, candidate, tried, confirmed, sequence, version code of slot 0 (A) / 1 (B) */
int h_boot_slot_info(uint32_t slot, uint32_t *out)
{
    const hdc_boot_slot_info *s;
    if (slot > 1U) {
        return 0;
    }
    s = &boot.slots[slot];
    out[0] = (uint32_t)s->cls;
    out[1] = (uint32_t)s->reason;
    out[2] = s->candidate;
    out[3] = s->tried;
    out[4] = s->confirmed;
    out[5] = s->sequence;
    out[6] = s->header.version_code;
    return 1;
}

/* The download state machine straight (what the UDS server calls). */
uint32_t h_boot_update_erase(uint32_t address, uint32_t size)
{
    return hdc_boot_update_erase(&boot.update, address, size);
}
uint32_t h_boot_update_begin(uint32_t address, uint32_t size)
{
    return hdc_boot_update_begin(&boot.update, address, size);
}
uint32_t h_boot_update_block(const uint8_t *data, uint32_t len)
{
    return hdc_boot_update_block(&boot.update, data, len);
}
uint32_t h_boot_update_end(void) { return hdc_boot_update_end(&boot.update); }

/* Reset-then-jump: what the reset handler decides (the jump itself is assembly). */
int h_boot_at_reset(uint32_t *cmd, uint32_t *vtor, uint32_t *msp, uint32_t *pc)
{
    hdc_g4_backup b = backup();
    hdc_g4_jump j;
    bool ok = false;
    memset(&j, 0, sizeof j);
    *cmd = (uint32_t)hdc_g4_boot_at_reset(&b, h_flash_array(), &j, &ok);
    *vtor = j.vtor;
    *msp = j.msp;
    *pc = j.pc;
    return ok ? 1 : 0;
}


/* ---- the mailbox, the hand-off and the RNG alone ---- */
void h_mailbox_put(uint32_t cmd)
{
    hdc_g4_backup b = backup();
    hdc_g4_mailbox_put(&b, (hdc_g4_mailbox_command)cmd);
}

uint32_t h_mailbox_take(void)
{
    hdc_g4_backup b = backup();
    return (uint32_t)hdc_g4_mailbox_take(&b);
}

void h_handoff_put(const uint32_t *fields, const uint8_t *fingerprints)
{
    hdc_g4_backup b = backup();
    hdc_g4_handoff h;
    uint32_t i;
    h.state.running_slot = (uint8_t)fields[0];
    h.state.run_state = (uint8_t)fields[1];
    h.state.target_slot = (uint8_t)fields[2];
    h.state.last_refusal = (uint8_t)fields[3];
    h.state.target_base = fields[4];
    for (i = 0U; i < 2U; ++i) {
        h.state.slot[i].cls = (uint8_t)fields[5U + 5U * i];
        h.state.slot[i].reason = (uint8_t)fields[6U + 5U * i];
        h.state.slot[i].marks = (uint8_t)fields[7U + 5U * i];
        h.state.slot[i].version_code = fields[8U + 5U * i];
        h.state.slot[i].sequence = fields[9U + 5U * i];
    }
    memcpy(h.key_fingerprints, fingerprints, sizeof h.key_fingerprints);
    hdc_g4_handoff_put(&b, &h);
}

int h_handoff_get(uint32_t *fields, uint8_t *fingerprints)
{
    hdc_g4_backup b = backup();
    hdc_g4_handoff h;
    uint32_t i;
    if (!hdc_g4_handoff_get(&b, &h)) {
        return 0;
    }
    fields[0] = h.state.running_slot;
    fields[1] = h.state.run_state;
    fields[2] = h.state.target_slot;
    fields[3] = h.state.last_refusal;
    fields[4] = h.state.target_base;
    for (i = 0U; i < 2U; ++i) {
        fields[5U + 5U * i] = h.state.slot[i].cls;
        fields[6U + 5U * i] = h.state.slot[i].reason;
        fields[7U + 5U * i] = h.state.slot[i].marks;
        fields[8U + 5U * i] = h.state.slot[i].version_code;
        fields[9U + 5U * i] = h.state.slot[i].sequence;
    }
    memcpy(fingerprints, h.key_fingerprints, sizeof h.key_fingerprints);
    return 1;
}

int h_rng_init(void) { return hdc_g4_rng_init(&rng, h_rng_token(), 1000U) ? 1 : 0; }
int h_rng_fill(uint8_t *dst, uint32_t len) { return hdc_g4_rng_fill(&rng, dst, len) ? 1 : 0; }

uint32_t h_rng_stat(const char *name)
{
    if (strcmp(name, "failures") == 0) return rng.failures;
    if (strcmp(name, "restarts") == 0) return rng.restarts;
    return 0xDEADBEEFUL;
}
