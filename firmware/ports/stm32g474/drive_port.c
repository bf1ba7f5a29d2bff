/* The drive application on the STM32G474: the one file of the port that calls the drive
 * API (drive.h). See drive_port.h. */
#include "drive_port.h"

#include "board.h"
#include "hdc_can.h"

#define MIN_JOINT_PERIOD_US 50U
#define MAX_JOINT_PERIOD_US 40000U  /* 1.5 periods must fit TIM6's 16-bit counter at 1 MHz */
#define RX_PER_POLL ((uint32_t)HDC_FDCAN_RX_RING)

/* What the drive handles in hdc_drive_receive (drive.c): the acceptance filters pass these
 * and nothing else (tests/stm32 checks the list against drive.c's switch). */
static const uint16_t DRIVE_RX_IDS[] = {
    HDC_CAN_EMERGENCY_STOP_FRAME_ID, HDC_CAN_DRIVE_COMMAND_FRAME_ID, HDC_CAN_SYNC_FRAME_ID,
    HDC_CAN_JOINT1_MEAS_FRAME_ID,    HDC_CAN_JOINT2_MEAS_FRAME_ID,   HDC_CAN_FORCE_MEAS_FRAME_ID,
    HDC_CAN_TASK_SETPOINT_FRAME_ID,  HDC_CAN_PARAM_REQUEST_FRAME_ID, HDC_CAN_TRACE_CONFIG_FRAME_ID,
    HDC_CAN_TRACE_TRIGGER_FRAME_ID,  HDC_CAN_TRACE_READ_FRAME_ID};

const uint16_t *hdc_g4_drive_rx_ids(uint8_t *count)
{
    if (count != 0) {
        *count = (uint8_t)(sizeof DRIVE_RX_IDS / sizeof DRIVE_RX_IDS[0]);
    }
    return DRIVE_RX_IDS;
}

static uint32_t cycles_to_ns(uint32_t cycles)
{
    /* 170 MHz: 1000/170 ns per cycle = 100/17 */
    const uint64_t ns = ((uint64_t)cycles * 100U) / 17U;
    return ns > 0xFFFFFFFFULL ? 0xFFFFFFFFUL : (uint32_t)ns;
}

hdc_status hdc_g4_drive_port_init(hdc_g4_drive_port *port, hdc_fdcan *can,
                                  const volatile uint32_t *joint_ticks, const hdc_flash *store,
                                  bool master)
{
    hdc_config cfg;
    hdc_drive_limits limits;
    hdc_status st;
    real_t period_us;
    if (port == 0 || can == 0 || joint_ticks == 0) {
        return HDC_E_NULL;
    }
    hdc_config_paper_defaults(&cfg);
    hdc_drive_default_limits(&cfg, &limits);
    st = hdc_drive_init(&port->drive, &cfg, &limits);
    if (st != HDC_OK) {
        return st;
    }
    hdc_drive_boot(&port->drive, store); /* the stored set over the defaults, or defaults */
    period_us = hdc_config_joint_period(&port->drive.cfg) * HDC_R(1e6);
    if (!(period_us >= (real_t)MIN_JOINT_PERIOD_US && period_us <= (real_t)MAX_JOINT_PERIOD_US)) {
        return HDC_E_JOINT_RATIO; /* also false for a NaN */
    }
    port->can = can;
    port->joint_ticks = joint_ticks;
    port->master = master;
    port->joint_period_us = (uint32_t)(period_us + HDC_R(0.5));
    port->last_ticks = *joint_ticks;
    port->sync_seen = false;
    port->cycle_open = false;
    port->cycle_opened_at = 0U;
    port->deadline_cycles = (port->joint_period_us * (HDC_G4_SYSCLK_HZ / 1000000UL) / 10U) * 6U;
    port->late_ticks = 0U;
    port->tx_refused = 0U;
    port->tick_max_ns = 0U;
    return HDC_OK;
}

uint32_t hdc_g4_drive_port_timer_us(const hdc_g4_drive_port *port)
{
    if (port == 0) {
        return 0U;
    }
    return port->master ? port->joint_period_us : port->joint_period_us + port->joint_period_us / 2U;
}

static void flush_tx(hdc_g4_drive_port *port)
{
    hdc_can_frame f;
    /* only pop what the TX FIFO can take: the rest waits in the drive's own queue */
    while (hdc_fdcan_tx_free(port->can) > 0U && hdc_drive_pop_tx(&port->drive, &f)) {
        hdc_fdcan_frame out;
        uint32_t i;
        out.id = f.id;
        out.dlc = f.dlc;
        for (i = 0U; i < 8U; ++i) {
            out.data[i] = f.data[i];
        }
        if (hdc_fdcan_send(port->can, &out) != HDC_FDCAN_OK) {
            port->tx_refused = (port->tx_refused == 0xFFFFFFFFUL) ? port->tx_refused : port->tx_refused + 1U;
        }
    }
}

static void report_tick(hdc_g4_drive_port *port, uint32_t t0)
{
    const uint32_t ns = cycles_to_ns(hdc_g4_cycles() - t0);
    hdc_drive_report_tick_time(&port->drive, ns);
    if (ns > port->tick_max_ns) {
        port->tick_max_ns = ns;
    }
}

static bool close_cycle(hdc_g4_drive_port *port)
{
    const uint32_t t0 = hdc_g4_cycles();
    hdc_drive_close_cycle(&port->drive);
    report_tick(port, t0);
    port->cycle_open = false;
    flush_tx(port);
    return true;
}

bool hdc_g4_drive_port_poll(hdc_g4_drive_port *port)
{
    bool completed = false;
    hdc_fdcan_frame rx;
    uint32_t n, ticks;
    if (port == 0) {
        return false;
    }
    for (n = 0U; n < RX_PER_POLL && hdc_fdcan_receive(port->can, &rx); ++n) {
        hdc_can_frame f;
        uint32_t i;
        f.id = rx.id;
        f.dlc = rx.dlc;
        for (i = 0U; i < 8U; ++i) {
            f.data[i] = rx.data[i];
        }
        if (f.id == HDC_CAN_SYNC_FRAME_ID && !port->master) {
            const uint32_t t0 = hdc_g4_cycles();
            hdc_drive_receive(&port->drive, &f); /* closes the cycle: the control step */
            report_tick(port, t0);
            hdc_g4_joint_timer_restart();
            port->sync_seen = true;
            completed = true;
        } else {
            hdc_drive_receive(&port->drive, &f);
        }
        flush_tx(port);
    }
    if (port->master && port->cycle_open &&
        (hdc_drive_cycle_complete(&port->drive) ||
         hdc_g4_cycles() - port->cycle_opened_at >= port->deadline_cycles)) {
        completed = close_cycle(port);
    }
    ticks = *port->joint_ticks;
    if (ticks != port->last_ticks) {
        if (ticks - port->last_ticks > 1U) {
            port->late_ticks++;
        }
        port->last_ticks = ticks;
        if (port->master) {
            if (port->cycle_open) {
                completed = close_cycle(port); /* overran its period: close before the next */
            }
            hdc_drive_open_cycle(&port->drive);
            port->cycle_opened_at = hdc_g4_cycles();
            port->cycle_open = true;
        } else {
            if (!port->sync_seen) {
                hdc_drive_sync_timeout(&port->drive);
                completed = true;
            }
            port->sync_seen = false;
        }
        flush_tx(port);
    }
    hdc_fdcan_service(port->can);
    return completed;
}
