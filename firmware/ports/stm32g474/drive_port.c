/* The drive application on the STM32G474: the one file of the port that calls the drive
 * API (drive.h). See drive_port.h. */
#include "drive_port.h"

#include "board.h"
#include "hdc_can.h"

#include <stddef.h>

/* The shortest period the WWDG can bracket with its margins at 170 MHz (wwdg.h rules (1)-(5)
 * hold for every period from 211 us; tests/stm32 checks 250 us .. 40 ms). */
#define MIN_JOINT_PERIOD_US 250U
#define MAX_JOINT_PERIOD_US 40000U  /* 1.5 periods must fit TIM6's 16-bit counter at 1 MHz */
#define RX_PER_POLL ((uint32_t)HDC_FDCAN_RX_RING)

const uint16_t *hdc_g4_drive_rx_ids(uint8_t *count)
{
    /* What the drive handles in hdc_drive_receive (drive.c): the acceptance filters pass these
     * and nothing else (tests/stm32 checks the list against drive.c's switch). */
    static const uint16_t DRIVE_RX_IDS[] = {
        HDC_CAN_EMERGENCY_STOP_FRAME_ID, HDC_CAN_DRIVE_COMMAND_FRAME_ID, HDC_CAN_SYNC_FRAME_ID,
        HDC_CAN_JOINT1_MEAS_FRAME_ID,    HDC_CAN_JOINT2_MEAS_FRAME_ID,   HDC_CAN_FORCE_MEAS_FRAME_ID,
        HDC_CAN_TASK_SETPOINT_FRAME_ID,  HDC_CAN_PARAM_REQUEST_FRAME_ID,
        HDC_CAN_TRACE_CONFIG_FRAME_ID,   HDC_CAN_TRACE_TRIGGER_FRAME_ID, HDC_CAN_TRACE_READ_FRAME_ID};
    if (count != NULL) {
        *count = (uint8_t)(sizeof(DRIVE_RX_IDS) / sizeof(DRIVE_RX_IDS[0]));
    }
    return DRIVE_RX_IDS;
}

static uint32_t cpu_cycles_to_ns(uint32_t cycles)
{
    /* 170 MHz: 1000/170 ns per cycle = 100/17 */
    const uint64_t ns = ((uint64_t)cycles * 100U) / 17U;
    return (ns > 0xFFFFFFFFULL) ? 0xFFFFFFFFUL : (uint32_t)ns;
}

/* ---- the parameter store behind the watchdog hold ---------------------------------------
 * A SAVE erases two pages and programs ~1 KiB inside one loop pass (tens of ms): before each
 * erase or program the WWDG is held (wwdg.h), and only while the arm is not under control
 * (the drive refuses SAVE then too; here a write is refused outright). */
static bool flash_writes_allowed(const hdc_g4_drive_port *port)
{
    return (port->drive.state != HDC_DRIVE_ARMED) && (port->drive.state != HDC_DRIVE_RUNNING);
}

static int guarded_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    const hdc_g4_drive_port *port = (const hdc_g4_drive_port *)ctx;
    return port->medium->ops->read(port->medium->ctx, offset, dst, len);
}

static int guarded_erase(void *ctx, uint32_t page)
{
    hdc_g4_drive_port *port = (hdc_g4_drive_port *)ctx;
    if (!flash_writes_allowed(port)) {
        return HDC_FLASH_E_IO;
    }
    hdc_g4_wwdg_hold(&port->wwdg);
    return port->medium->ops->erase_page(port->medium->ctx, page);
}

static int guarded_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len)
{
    hdc_g4_drive_port *port = (hdc_g4_drive_port *)ctx;
    if (!flash_writes_allowed(port)) {
        return HDC_FLASH_E_IO;
    }
    hdc_g4_wwdg_hold(&port->wwdg);
    return port->medium->ops->program(port->medium->ctx, offset, src, len);
}

hdc_status hdc_g4_drive_port_init(hdc_g4_drive_port *port, hdc_fdcan *can,
                                  const volatile uint32_t *joint_ticks, const hdc_flash *store,
                                  hdc_g4_wwdg_regs *wwdg_regs, bool master)
{
    static const hdc_flash_ops GUARDED_OPS = {guarded_read, guarded_erase, guarded_program};
    hdc_config cfg;
    hdc_drive_limits limits;
    hdc_status st;
    real_t period_us;
    if ((port == NULL) || (can == NULL) || (joint_ticks == NULL) || (wwdg_regs == NULL)) {
        return HDC_E_NULL;
    }
    hdc_config_paper_defaults(&cfg);
    hdc_drive_default_limits(&cfg, &limits);
    st = hdc_drive_init(&port->drive, &cfg, &limits);
    if (st != HDC_OK) {
        return st;
    }
    port->wwdg_regs = NULL;
    port->wwdg.regs = NULL; /* not started: a hold during the boot below does nothing */
    port->wwdg.held = false;
    port->wwdg.holds = 0U;
    port->medium = store;
    if (store != NULL) {
        port->guarded = *store;
        port->guarded.ops = &GUARDED_OPS;
        port->guarded.ctx = port;
    }
    /* the stored set over the defaults, or defaults */
    hdc_drive_boot(&port->drive, (store != NULL) ? &port->guarded : NULL);
    period_us = hdc_config_joint_period(&port->drive.cfg) * HDC_R(1e6);
    if (!((period_us >= (real_t)MIN_JOINT_PERIOD_US) && (period_us <= (real_t)MAX_JOINT_PERIOD_US))) {
        return HDC_E_JOINT_RATIO; /* also false for a NaN */
    }
    port->can = can;
    port->joint_ticks = joint_ticks;
    port->master = master;
    port->joint_period_us = (uint32_t)(period_us + HDC_R(0.5));
    if (!hdc_g4_wwdg_config_for(HDC_G4_SYSCLK_HZ, port->joint_period_us, &port->wwdg_cfg)) {
        return HDC_E_JOINT_RATIO; /* too short for the WWDG's counter step */
    }
    port->wwdg_regs = wwdg_regs;
    hdc_g4_seqmon_init(&port->seq, &port->wwdg, master);
    port->tick_cycle = 0U;
    port->tick_cycle_known = false;
    port->last_ticks = *joint_ticks;
    port->cycle_open = false;
    port->cycle_opened_at = 0U;
    port->deadline_cycles = (port->joint_period_us * (HDC_G4_SYSCLK_HZ / 1000000UL) / 10U) * 6U;
    port->late_ticks = 0U;
    port->tx_refused = 0U;
    port->tick_max_ns = 0U;
    port->sync_refused = 0U;
    port->sync_timeouts = 0U;
    port->uds.ready = false;
    port->uds_tx_due = false;
    port->uds_due_at = 0U;
    port->uds_due_cycles = (port->joint_period_us / 2U) * (HDC_G4_SYSCLK_HZ / 1000000UL);
    port->cycle_ran = false;
    port->uds_tx_frames = 0U;
    return HDC_OK;
}

/* A cycle's frames were handed to the FDCAN: one UDS frame may follow them within half a
 * period (later, the next cycle's TORQUE_CMD could be queued behind it). */
static void uds_due(hdc_g4_drive_port *port)
{
    port->uds_tx_due = true;
    port->uds_due_at = hdc_g4_cycles();
}

static bool port_drive_active(void *ctx)
{
    const hdc_g4_drive_port *port = (const hdc_g4_drive_port *)ctx;
    return (port->drive.state == HDC_DRIVE_ARMED) || (port->drive.state == HDC_DRIVE_RUNNING);
}

bool hdc_g4_drive_port_attach_uds(hdc_g4_drive_port *port, const hdc_g4_drive_uds_setup *setup)
{
    hdc_g4_drive_uds_setup s;
    if ((port == NULL) || (setup == NULL)) {
        return false;
    }
    s = *setup;
    s.drive_active = port_drive_active;
    s.ctx = port;
    return hdc_g4_drive_uds_init(&port->uds, &s);
}

void hdc_g4_drive_port_start_watchdog(hdc_g4_drive_port *port)
{
    if ((port != NULL) && (port->wwdg_regs != NULL)) {
        hdc_g4_wwdg_start(&port->wwdg, port->wwdg_regs, &port->wwdg_cfg);
    }
}

uint32_t hdc_g4_drive_port_timer_us(const hdc_g4_drive_port *port)
{
    if (port == NULL) {
        return 0U;
    }
    return port->master ? port->joint_period_us : (port->joint_period_us + (port->joint_period_us / 2U));
}

/* Once the monitor has tripped the WWDG the part is resetting: nothing more may run (on the
 * part nothing does; in the host tests the fake records the reset and the port goes inert). */
static bool tripped(const hdc_g4_drive_port *port)
{
    return port->seq.failed;
}

static void flush_tx(hdc_g4_drive_port *port)
{
    hdc_can_frame f;
    if (tripped(port)) {
        return;
    }
    /* only pop what the TX FIFO can take: the rest waits in the drive's own queue */
    while ((hdc_fdcan_tx_free(port->can) > 0U) && hdc_drive_pop_tx(&port->drive, &f)) {
        hdc_fdcan_frame out;
        uint32_t i;
        out.id = f.id;
        out.dlc = f.dlc;
        for (i = 0U; i < 8U; ++i) {
            out.data[i] = f.data[i];
        }
        if (hdc_fdcan_send(port->can, &out) != HDC_FDCAN_OK) {
            port->tx_refused = (port->tx_refused == 0xFFFFFFFFUL) ? port->tx_refused : (port->tx_refused + 1U);
        }
    }
}

static void report_tick(hdc_g4_drive_port *port, uint32_t t0)
{
    const uint32_t ns = cpu_cycles_to_ns(hdc_g4_cycles() - t0);
    hdc_drive_report_tick_time(&port->drive, ns);
    if (ns > port->tick_max_ns) {
        port->tick_max_ns = ns;
    }
}

/* ---- checkpoints from the drive's own evidence ------------------------------------------ */

typedef struct {
    uint8_t torque;  /* E2E counters of TORQUE_CMD and DRIVE_STATUS: each moves by one per */
    uint8_t status;  /* frame protected, whether or not the TX queue had room */
    uint32_t cycles; /* joint cycles the drive ran (wrapping) */
    hdc_drive_state state;
} tick_evidence;

static tick_evidence evidence(const hdc_drive *drive)
{
    tick_evidence e;
    e.torque = drive->tx_torque.counter;
    e.status = drive->tx_status.counter;
    e.cycles = drive->cycles;
    e.state = drive->state;
    return e;
}

/* The checkpoints of a joint tick the port asked for (a SYNC handed over, a master cycle
 * closed): the drive ran one joint cycle and protected one TORQUE_CMD (joint tick), and
 * DRIVE_STATUS once on a task cycle (task tick). What it did is passed as it happened: a
 * second torque is a repeated joint tick, a status on another cycle a task tick not due, and
 * the monitor trips on those. False when the drive ran no cycle (a refused SYNC); then the
 * only frames it may have sent are those of a fault the SYNC caused (its E2E state machine
 * INVALID: one zero TORQUE_CMD and one DRIVE_STATUS, said at once), anything else trips. */
static bool check_tick(hdc_g4_drive_port *port, const tick_evidence *before)
{
    const hdc_drive *d = &port->drive;
    const uint32_t torques = ((uint32_t)d->tx_torque.counter - before->torque) & 0xFU;
    const uint32_t statuses = ((uint32_t)d->tx_status.counter - before->status) & 0xFU;
    const uint32_t ran = d->cycles - before->cycles;
    const bool task_cycle = (d->cfg.joint_ratio == 0U) || ((d->cycle % d->cfg.joint_ratio) == 0U);
    const bool faulted = ((before->state == HDC_DRIVE_ARMED) || (before->state == HDC_DRIVE_RUNNING))
                         && (d->state == HDC_DRIVE_FAULT);
    uint32_t i;
    if (ran == 0U) {
        if (((torques != 0U) || (statuses != 0U))
            && !(faulted && (torques == 1U) && (statuses == 1U))) {
            hdc_g4_seqmon_fail(&port->seq); /* frames of a tick without a cycle */
        }
        return false;
    }
    if (ran != 1U) {
        hdc_g4_seqmon_fail(&port->seq); /* one call, one cycle */
        return true;
    }
    port->tick_cycle = d->cycle;
    port->tick_cycle_known = true;
    for (i = 0U; i < torques; ++i) {
        hdc_g4_seqmon_joint_tick(&port->seq, task_cycle);
    }
    for (i = 0U; i < statuses; ++i) {
        hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_TASK_TICK);
    }
    return true;
}

/* The end of a cycle: refresh the WWDG (or trip it). True when the cycle was in order. */
static bool feed(hdc_g4_drive_port *port)
{
    return hdc_g4_seqmon_feed(&port->seq) != HDC_G4_FEED_TRIPPED;
}

/* Master: measurements in (or the deadline), the joint tick, its frames out. The refresh is
 * at the next timer update. */
static void close_cycle(hdc_g4_drive_port *port)
{
    const tick_evidence before = evidence(&port->drive);
    const uint32_t t0 = hdc_g4_cycles();
    hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_MEASURE);
    hdc_drive_close_cycle(&port->drive);
    report_tick(port, t0);
    if (!check_tick(port, &before)) {
        hdc_g4_seqmon_fail(&port->seq); /* a closed cycle always ticks */
    }
    port->cycle_open = false;
    flush_tx(port);
    hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_TRANSMIT);
    port->cycle_ran = true;
    uds_due(port);
}

/* Follower: SYNC(k) closes cycle k: the measurements before it are with the drive. */
static bool sync_cycle(hdc_g4_drive_port *port, const hdc_can_frame *f)
{
    const tick_evidence before = evidence(&port->drive);
    const uint32_t t0 = hdc_g4_cycles();
    hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_MEASURE);
    hdc_drive_receive(&port->drive, f); /* the control step */
    report_tick(port, t0);
    if (!check_tick(port, &before)) {
        /* not a cycle: the timer runs on to the SYNC timeout of the last good SYNC */
        hdc_g4_seqmon_abandon(&port->seq);
        port->sync_refused = (port->sync_refused == 0xFFFFFFFFUL) ? port->sync_refused
                                                                  : (port->sync_refused + 1U);
        flush_tx(port);
        return false;
    }
    /* a new 1.5-period window from this SYNC; a timer update raised before the restart
     * belongs to the window this SYNC has just closed: it is not a timeout */
    hdc_g4_joint_timer_restart();
    port->last_ticks = *port->joint_ticks;
    flush_tx(port);
    hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_TRANSMIT);
    uds_due(port);
    if (!feed(port)) {
        return false;
    }
    (void)hdc_g4_drive_uds_cycle_taken(&port->uds); /* a taken SYNC; its frames have left */
    return true;
}

/* UDS after the cycle work, outside its checkpoints: the pass of the profile, then at most
 * one frame, into an empty TX FIFO, once per cycle whose frames were handed over. */
static void serve_uds(hdc_g4_drive_port *port)
{
    uint32_t id;
    uint8_t dlc;
    uint8_t data[8];
    bool empty;
    if (!port->uds.ready || tripped(port)) {
        return;
    }
    flush_tx(port); /* the drive's own frames first, always */
    empty = hdc_fdcan_tx_free(port->can) == (uint32_t)HDC_FDCAN_TX_BUFFERS;
    hdc_g4_drive_uds_poll(&port->uds, empty);
    if (port->uds_tx_due && ((hdc_g4_cycles() - port->uds_due_at) >= port->uds_due_cycles)) {
        port->uds_tx_due = false; /* too late in this period: wait for the next cycle */
    }
    if (port->uds_tx_due && empty && hdc_g4_drive_uds_pop(&port->uds, &id, &dlc, data)) {
        hdc_fdcan_frame out;
        uint32_t i;
        out.id = id;
        out.dlc = dlc;
        for (i = 0U; i < 8U; ++i) {
            out.data[i] = data[i];
        }
        if (hdc_fdcan_send(port->can, &out) == HDC_FDCAN_OK) {
            port->uds_tx_frames = (port->uds_tx_frames == 0xFFFFFFFFUL) ? port->uds_tx_frames
                                                                        : (port->uds_tx_frames + 1U);
        } else {
            port->tx_refused = (port->tx_refused == 0xFFFFFFFFUL) ? port->tx_refused : (port->tx_refused + 1U);
        }
        port->uds_tx_due = false;
    }
}

bool hdc_g4_drive_port_poll(hdc_g4_drive_port *port)
{
    bool completed = false;
    hdc_fdcan_frame rx;
    uint32_t n;
    uint32_t ticks;
    if ((port == NULL) || tripped(port)) {
        return false;
    }
    for (n = 0U; n < RX_PER_POLL && !tripped(port) && hdc_fdcan_receive(port->can, &rx); ++n) {
        hdc_can_frame f;
        uint32_t i;
        f.id = rx.id;
        f.dlc = rx.dlc;
        for (i = 0U; i < 8U; ++i) {
            f.data[i] = rx.data[i];
        }
        if (hdc_g4_is_uds_id(f.id)) {
            hdc_g4_drive_uds_receive(&port->uds, f.id, f.dlc, f.data);
        } else if ((f.id == HDC_CAN_SYNC_FRAME_ID) && !port->master) {
            completed = sync_cycle(port, &f) || completed;
        } else {
            hdc_drive_receive(&port->drive, &f);
            flush_tx(port);
        }
    }
    if (tripped(port)) {
        return false;
    }
    if (port->master && port->cycle_open &&
        (hdc_drive_cycle_complete(&port->drive) ||
         ((hdc_g4_cycles() - port->cycle_opened_at) >= port->deadline_cycles))) {
        close_cycle(port);
    }
    ticks = *port->joint_ticks;
    if (ticks != port->last_ticks) {
        if ((ticks - port->last_ticks) > 1U) {
            port->late_ticks++;
        }
        port->last_ticks = ticks;
        if (port->master) {
            if (port->cycle_open) {
                close_cycle(port); /* overran its period: close before the next */
            }
            completed = feed(port); /* the cycle boundary: the period before, in order? */
            if (tripped(port)) {
                return false;
            }
            if (completed && port->cycle_ran) {
                (void)hdc_g4_drive_uds_cycle_taken(&port->uds); /* the cycle it sent SYNC for */
            }
            port->cycle_ran = false;
            hdc_drive_open_cycle(&port->drive);
            port->cycle_opened_at = hdc_g4_cycles();
            port->cycle_open = true;
        } else {
            /* 1.5 periods without a SYNC the drive took */
            port->sync_timeouts = (port->sync_timeouts == 0xFFFFFFFFUL) ? port->sync_timeouts
                                                                        : (port->sync_timeouts + 1U);
            hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_TIMEOUT);
            hdc_drive_sync_timeout(&port->drive);
            flush_tx(port);
            hdc_g4_seqmon_pass(&port->seq, HDC_G4_CP_TRANSMIT);
            uds_due(port);
            completed = feed(port);
            if (tripped(port)) {
                return false;
            }
        }
        flush_tx(port);
    }
    serve_uds(port);
    hdc_fdcan_service(port->can);
    return completed;
}
