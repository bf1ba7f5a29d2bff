/* Host harness for drive_port.c: the drive application on the FDCAN, flash and WWDG fakes,
 * with the two board calls drive_port.c makes (cycle counter, timer restart) stubbed. The
 * cycle counter is the fake's PCLK1 clock: each read moves it on (10 us by default), so time
 * passes while the port computes, and the WWDG sees it. */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "drive_port.h"
#include "fake_g4.h"
#include "g4_flash.h"
#include "port_harness.h"

static uint32_t cycle_step = 1700U;
static uint32_t timer_restarts;
static uint32_t system_resets;
static volatile uint32_t joint_ticks;
static hdc_g4_drive_port port;
static hdc_fdcan *port_can;
static hdc_g4_flash store_state;
static hdc_flash store;

uint32_t hdc_g4_cycles(void)
{
    fake_clock_advance(cycle_step);
    return fake_clock_now();
}

void hdc_g4_joint_timer_restart(void) { timer_restarts++; }

/* The part's reset (SYSRESETREQ) is the test's to play: counted, and the port goes on. */
void hdc_g4_system_reset(void) { system_resets++; }

hdc_fdcan *h_can_driver(void);               /* fake_g4.c */
hdc_g4_flash_regs *h_flash_regs_token(void);
volatile uint32_t *h_flash_region(void);
hdc_g4_wwdg_regs *h_wwdg_token(void);
volatile uint32_t *h_flash_array(void);
hdc_g4_rcc_regs *h_rcc_token(void);
hdc_g4_pwr_regs *h_pwr_token(void);
hdc_g4_tamp_regs *h_tamp_token(void);

static uint32_t slot_base = 0x0800C000UL; /* the image under test runs from slot A */

/* What main() does after a reset: the FDCAN (drive and UDS ids), the store's medium, the
 * port, its UDS, the watchdog. */
static int boot(int master)
{
    uint8_t n;
    uint8_t m;
    uint16_t ids[64];
    const uint16_t *drive = hdc_g4_drive_rx_ids(&n);
    const uint16_t *uds = hdc_g4_uds_rx_ids(&m);
    hdc_g4_drive_uds_setup setup;
    uint32_t i;
    int st;
    for (i = 0U; i < n; ++i) {
        ids[i] = drive[i];
    }
    for (i = 0U; i < m; ++i) {
        ids[n + i] = uds[i];
    }
    st = h_can_init(ids, (uint32_t)n + m, 170000000UL, 1000000UL, 0);
    if (st != 0) {
        return 100 + st;
    }
    system_resets = 0U;
    port_can = h_can_driver();
    joint_ticks = 0U;
    timer_restarts = 0U;
    st = hdc_g4_flash_open(&store_state, h_flash_regs_token(), h_flash_region(), 0x7E000UL,
                           0x2000UL, 100000UL, &store);
    if (st != 0) {
        return 200 + st;
    }
    memset(&port, 0xA5, sizeof port); /* RAM after a reset holds anything */
    st = (int)hdc_g4_drive_port_init(&port, port_can, &joint_ticks, &store, h_wwdg_token(),
                                     master != 0);
    if (st != 0) {
        return st;
    }
    memset(&setup, 0, sizeof setup);
    setup.flash_regs = h_flash_regs_token();
    setup.flash_array = h_flash_array();
    setup.flash_poll_limit = 100000UL;
    setup.slot_base = slot_base;
    setup.backup.tamp = h_tamp_token();
    setup.backup.pwr = h_pwr_token();
    setup.backup.rcc = h_rcc_token();
    for (i = 0U; i < sizeof setup.uid; ++i) {
        setup.uid[i] = (uint8_t)(0x40U + i);
    }
    if (!hdc_g4_drive_port_attach_uds(&port, &setup)) {
        return 300;
    }
    hdc_g4_drive_port_start_watchdog(&port);
    return 0;
}

/* Power-on: every fake at its reset state, the store erased-looking (0x5A: no valid copy). */
int h_port_init(int master)
{
    cycle_step = 1700U;
    slot_base = 0x0800C000UL;
    fake_wwdg_reset(0U);
    fake_flash_reset(1);
    fake_backup_reset();
    fake_backup_power_loss();
    return boot(master);
}

/* After a watchdog reset: the peripherals at their reset values, the flash as it was. */
int h_port_reboot(int master)
{
    fake_can_reset();
    fake_wwdg_ack_reset();
    fake_backup_reset();
    return boot(master);
}

/* Power-on on a flash the test has prepared (h_port_init wipes it). */
int h_port_start(int master, uint32_t slot)
{
    cycle_step = 1700U;
    slot_base = (slot == 0U) ? 0x0800C000UL : 0x08040000UL;
    fake_wwdg_reset(0U);
    fake_can_reset();
    fake_backup_reset();
    fake_flash_power_on();
    return boot(master);
}

uint32_t h_port_rx_id(uint32_t i)
{
    uint8_t n;
    const uint16_t *ids = hdc_g4_drive_rx_ids(&n);
    return i < n ? ids[i] : 0xFFFFFFFFUL;
}

int h_port_poll(void) { return hdc_g4_drive_port_poll(&port) ? 1 : 0; }
void h_port_tick(void) { joint_ticks = joint_ticks + 1U; }
void h_port_set_cycle_step(uint32_t cycles) { cycle_step = cycles; }
uint32_t h_port_timer_us(void) { return hdc_g4_drive_port_timer_us(&port); }
uint32_t h_port_joint_period_us(void) { return port.joint_period_us; }
uint32_t h_port_state(void) { return (uint32_t)port.drive.state; }
uint32_t h_port_timer_restarts(void) { return timer_restarts; }
uint32_t h_port_tick_time(void) { return port.drive.joint_tick_time; }

uint32_t h_port_stat(const char *name)
{
    if (strcmp(name, "refreshed") == 0) return port.seq.refreshed;
    if (strcmp(name, "deferred") == 0) return port.seq.deferred;
    if (strcmp(name, "abandoned") == 0) return port.seq.abandoned;
    if (strcmp(name, "failed") == 0) return port.seq.failed;
    if (strcmp(name, "bad_checkpoint") == 0) return port.seq.bad_checkpoint;
    if (strcmp(name, "bad_expected") == 0) return port.seq.bad_expected;
    if (strcmp(name, "resync") == 0) return port.seq.resync;
    if (strcmp(name, "sync_refused") == 0) return port.sync_refused;
    if (strcmp(name, "sync_timeouts") == 0) return port.sync_timeouts;
    if (strcmp(name, "holds") == 0) return port.wwdg.holds;
    if (strcmp(name, "held") == 0) return port.wwdg.held;
    if (strcmp(name, "late_ticks") == 0) return port.late_ticks;
    if (strcmp(name, "cycle") == 0) return port.drive.cycle;
    if (strcmp(name, "joint_ratio") == 0) return port.drive.cfg.joint_ratio;
    if (strcmp(name, "uds_ready") == 0) return port.uds.ready;
    if (strcmp(name, "uds_tx_frames") == 0) return port.uds_tx_frames;
    if (strcmp(name, "uds_frames_in") == 0) return port.uds.frames_in;
    if (strcmp(name, "handoff_found") == 0) return port.uds.handoff_found;
    if (strcmp(name, "cycles_taken") == 0) return port.uds.app.cycles_taken;
    if (strcmp(name, "confirm_done") == 0) return port.uds.app.confirm_done;
    if (strcmp(name, "confirm_result") == 0) return (uint32_t)port.uds.app.confirm_result;
    if (strcmp(name, "system_resets") == 0) return system_resets;
    if (strcmp(name, "reset_pending") == 0) return port.uds.reset_pending;
    if (strcmp(name, "late_refusals") == 0) return port.uds.late_refusals;
    if (strcmp(name, "run_state") == 0) return port.uds.app.cfg.info.boot_state.run_state;
    if (strcmp(name, "own_marks") == 0) return port.uds.app.cfg.info.boot_state.slot[port.uds.slot].marks;
    if (strcmp(name, "uds_session") == 0) return hdc_uds_server_session(&port.uds.app.server);
    return 0xDEADBEEFUL;
}

/* wdgtb, t, w, step, early, open, close, late (ns) of the port's WWDG configuration */
uint32_t h_port_wwdg_config(uint32_t i)
{
    const hdc_g4_wwdg_config *c = &port.wwdg_cfg;
    const uint32_t v[8] = {c->wdgtb, c->t, c->w, c->step_ns, c->early_ns, c->open_ns,
                           c->close_ns, c->late_ns};
    return i < 8U ? v[i] : 0xFFFFFFFFUL;
}

/* Fault injection: a corrupted monitor (a skipped checkpoint, a flipped signature bit). */
void h_port_seq_poke(uint32_t expected, uint32_t signature_xor)
{
    if (expected != 0xFFFFFFFFUL) {
        port.seq.expected = (uint8_t)expected;
    }
    port.seq.signature ^= signature_xor;
}
