/* The drive application (firmware/drive/drive.h) on the STM32G474: every call into the drive
 * API is in drive_port.c, so a change of that API touches one file of this port.
 *
 * Follower mode (default): each SYNC frame runs a control cycle (hdc_drive_receive answers
 * it with TORQUE_CMD); the joint timer is a SYNC watchdog restarted at every SYNC, so a
 * timer update means 1.5 joint periods passed without SYNC: hdc_drive_sync_timeout.
 * Cycle master mode (HDC_G4_CYCLE_MASTER=1): every timer update opens a cycle (SYNC out);
 * the cycle closes when the joint measurements are in or at 60 % of the period.
 *
 * hdc_g4_drive_port_poll returns true when a control cycle completed (a SYNC cycle, a
 * handled SYNC timeout, a closed master cycle): the only moment main feeds the watchdog. */
#ifndef HDC_G4_DRIVE_PORT_H
#define HDC_G4_DRIVE_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "drive.h"
#include "fdcan.h"
#include "flash.h"

typedef struct {
    hdc_drive drive;
    hdc_fdcan *can;
    const volatile uint32_t *joint_ticks; /* the TIM6 ISR's counter */
    bool master;
    uint32_t joint_period_us;
    uint32_t last_ticks;
    bool sync_seen;            /* follower: a SYNC since the last timer update */
    bool cycle_open;           /* master: SYNC sent, cycle not closed yet */
    uint32_t cycle_opened_at;  /* master: DWT cycles */
    uint32_t deadline_cycles;  /* master: 60 % of the joint period */
    /* diagnostics for a debugger (the protocol carries the drive's own counters) */
    uint32_t late_ticks;       /* timer updates the loop saw more than one at a time */
    uint32_t tx_refused;       /* frames the FDCAN refused (bus-off) */
    uint32_t tick_max_ns;      /* longest control step measured */
} hdc_g4_drive_port;

/* The standard IDs the drive receives: the acceptance filter list for FDCAN1. */
const uint16_t *hdc_g4_drive_rx_ids(uint8_t *count);

/* Configuration (paper defaults), drive init, boot from the parameter store (store may be
 * NULL: no store), the joint period. HDC_OK or the drive's error. */
hdc_status hdc_g4_drive_port_init(hdc_g4_drive_port *port, hdc_fdcan *can,
                                  const volatile uint32_t *joint_ticks, const hdc_flash *store,
                                  bool master);

/* The timer period the port wants (us): the joint period, or 1.5 of it as SYNC watchdog. */
uint32_t hdc_g4_drive_port_timer_us(const hdc_g4_drive_port *port);

/* One pass of the main loop; true when a control cycle completed. */
bool hdc_g4_drive_port_poll(hdc_g4_drive_port *port);

#endif
