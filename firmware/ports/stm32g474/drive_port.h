/* The drive application (firmware/drive/drive.h) on the STM32G474: every call into the drive
 * API is in drive_port.c, so a change of that API touches one file of this port.
 *
 * Follower mode (default): each SYNC frame runs a control cycle (hdc_drive_receive answers
 * it with TORQUE_CMD); the joint timer is a SYNC watchdog restarted at every SYNC the drive
 * takes (an update raised before the restart is dropped with it), so a timer update means
 * 1.5 joint periods passed without one: hdc_drive_sync_timeout.
 * Cycle master mode (HDC_G4_CYCLE_MASTER=1): every timer update opens a cycle (SYNC out);
 * the cycle closes when the joint measurements are in or at 60 % of the period.
 *
 * The window watchdog (wwdg.h) checks each cycle's program sequence, checkpoints passed here
 * from what the drive did (the drive API has no checkpoint hook):
 *   measure     the frames before the cycle's SYNC are with the drive (follower), or the
 *               joint measurements are in or the deadline has come (master);
 *   joint tick  the drive took a new cycle number and protected exactly one TORQUE_CMD (its
 *               E2E counter moved by one);
 *   task tick   it protected DRIVE_STATUS, which it sends on every task cycle and on no
 *               other in a tick (cycle % joint_ratio == 0 says whether one is due);
 *   transmit    the cycle's frames were handed to the FDCAN.
 * The follower refreshes the WWDG at the end of each SYNC cycle and of each SYNC timeout; the
 * master at each timer update, for the cycle before. A SYNC the drive does not take (E2E,
 * repeated, out of range) is no cycle: the joint timer is not restarted for it, so the SYNC
 * timeout comes 1.5 periods after the last good one (and hdc_drive_sync_timeout counts it).
 *
 * UDS (drive_uds.h), outside the cycle's checkpoints: 0x7E0/0x7DF frames go to the application
 * profile; after a cycle's frames were handed to the FDCAN (a SYNC cycle, a SYNC timeout, a
 * master cycle), one UDS frame may go out, and only into an empty TX FIFO, so it never waits
 * ahead of a TORQUE_CMD; each taken SYNC (a cycle whose WWDG feed succeeded) counts for the
 * confirm, whose one mark write follows right after that cycle's frames.
 *
 * hdc_g4_drive_port_poll returns true when a control cycle completed and its sequence was
 * right (a SYNC cycle, a handled SYNC timeout, a master cycle boundary): the only moment main
 * feeds the independent watchdog. After a sequence error the WWDG has been tripped: on the
 * part the reset has already happened; off it (host tests) the port stays inert. */
#ifndef HDC_G4_DRIVE_PORT_H
#define HDC_G4_DRIVE_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "drive.h"
#include "drive_uds.h"
#include "fdcan.h"
#include "flash.h"
#include "wwdg.h"

typedef struct {
    hdc_drive drive;
    hdc_fdcan *can;
    const volatile uint32_t *joint_ticks; /* the TIM6 ISR's counter */
    bool master;
    uint32_t joint_period_us;
    uint32_t last_ticks;
    bool cycle_open;           /* master: SYNC sent, cycle not closed yet */
    uint32_t cycle_opened_at;  /* master: DWT cycles */
    uint32_t deadline_cycles;  /* master: 60 % of the joint period */
    /* diagnostics for a debugger (the protocol carries the drive's own counters) */
    uint32_t late_ticks;       /* timer updates the loop saw more than one at a time */
    uint32_t tx_refused;       /* frames the FDCAN refused (bus-off) */
    uint32_t tick_max_ns;      /* longest control step measured */
    uint32_t sync_refused;     /* SYNC frames the drive did not take: no cycle */
    uint32_t sync_timeouts;    /* follower: timer updates handled as a SYNC timeout */
    /* the window watchdog and the sequence monitor */
    hdc_g4_wwdg_regs *wwdg_regs;
    hdc_g4_wwdg_config wwdg_cfg;  /* from the joint period */
    hdc_g4_wwdg wwdg;
    hdc_g4_seqmon seq;
    uint16_t tick_cycle;       /* the cycle number of the last joint tick */
    bool tick_cycle_known;
    /* the parameter store as the drive sees it: the medium behind the watchdog hold */
    const hdc_flash *medium;
    hdc_flash guarded;
    /* UDS: the application profile, and its TX rule */
    hdc_g4_drive_uds uds;
    bool uds_tx_due;           /* a cycle's frames left: one UDS frame may follow them */
    uint32_t uds_due_at;       /* DWT cycles when they did */
    uint32_t uds_due_cycles;   /* half a joint period: the UDS frame's window */
    bool cycle_ran;            /* master: the period before the next feed closed a cycle */
    uint32_t uds_tx_frames;    /* UDS frames sent */
} hdc_g4_drive_port;

/* The standard IDs the drive receives: the acceptance filter list for FDCAN1. */
const uint16_t *hdc_g4_drive_rx_ids(uint8_t *count);

/* Configuration (paper defaults), drive init, boot from the parameter store (store may be
 * NULL: no store), the joint period and the WWDG configuration for it. HDC_OK or the drive's
 * error; HDC_E_JOINT_RATIO also for a period the WWDG cannot bracket. The port must not move
 * afterwards (the drive keeps a pointer to its guarded store). */
hdc_status hdc_g4_drive_port_init(hdc_g4_drive_port *port, hdc_fdcan *can,
                                  const volatile uint32_t *joint_ticks, const hdc_flash *store,
                                  hdc_g4_wwdg_regs *wwdg_regs, bool master);

/* The application's UDS (after init; without it UDS frames are dropped). setup's
 * drive_active/ctx are the port's own. False if drive_uds refuses the setup. */
bool hdc_g4_drive_port_attach_uds(hdc_g4_drive_port *port, const hdc_g4_drive_uds_setup *setup);

/* Starts the WWDG (after the joint timer and the IWDG: from here a stalled loop resets). */
void hdc_g4_drive_port_start_watchdog(hdc_g4_drive_port *port);

/* The timer period the port wants (us): the joint period, or 1.5 of it as SYNC watchdog. */
uint32_t hdc_g4_drive_port_timer_us(const hdc_g4_drive_port *port);

/* One pass of the main loop; true when a control cycle completed. */
bool hdc_g4_drive_port_poll(hdc_g4_drive_port *port);

#endif
