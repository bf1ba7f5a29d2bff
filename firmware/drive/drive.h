/* The drive application: the CAN protocol around the control core.
 *
 * Portable like the core (no OS, no hardware): a port hands it received frames and takes the
 * frames it queues. It validates every frame (E2E profile 2, length, range, selection), runs
 * the drive's states, supervises the measurement and set-point streams, and answers each
 * SYNC(k) with TORQUE_CMD(k) computed from the measurements of cycle k.
 *
 * Cycle (protocol/README.md, "Timing"): the plant sends JOINTn_MEAS of cycle k (and in task
 * cycles, k % joint_ratio == 0, FORCE_MEAS; the host TASK_SETPOINT), then SYNC(k) closes the
 * cycle. A joint measurement missing at SYNC is bridged by repeating the last torque for at
 * most limits.meas_hold_max cycles; after that the drive faults: zero torque, latched.
 *
 * States (DBC drive_state): DISABLED -> (enable, fresh streams) ARMED -> (start; takes
 * effect at the next task cycle) RUNNING; any fault -> FAULT; EMERGENCY_STOP -> ESTOP from
 * any state, whatever the frame's E2E status. FAULT and ESTOP command zero torque until
 * clear_fault (-> DISABLED). Only RUNNING commands non-zero torque. */
#ifndef HDC_DRIVE_H
#define HDC_DRIVE_H

#include <stdbool.h>
#include <stdint.h>

#include "e2e_p02.h"
#include "hdc/controller.h"

typedef enum {
    HDC_DRIVE_DISABLED = 0,
    HDC_DRIVE_ARMED = 1,
    HDC_DRIVE_RUNNING = 2,
    HDC_DRIVE_FAULT = 3,
    HDC_DRIVE_ESTOP = 4
} hdc_drive_state;

/* fault_bits of DRIVE_STATUS */
typedef enum {
    HDC_FAULT_MEAS_LOST = 0x0001,     /* joint measurements missing beyond meas_hold_max */
    HDC_FAULT_FORCE_LOST = 0x0002,    /* no usable FORCE_MEAS for force_max_age cycles */
    HDC_FAULT_SETPOINT_LOST = 0x0004, /* no usable TASK_SETPOINT for setpoint_max_age cycles */
    HDC_FAULT_SYNC_LOST = 0x0008,     /* the port saw no SYNC for sync_timeout_cycles */
    HDC_FAULT_CONTROLLER = 0x0010,    /* the core refused its configuration or an input */
    HDC_FAULT_ESTOP = 0x0020,         /* EMERGENCY_STOP received */
    HDC_FAULT_OUTPUT = 0x0040         /* the core's torque was not finite */
} hdc_drive_fault;

typedef struct {
    uint32_t id;
    uint8_t dlc;
    uint8_t data[8];
} hdc_can_frame;

typedef struct {
    uint16_t meas_hold_max;       /* cycles a missing joint measurement is bridged */
    uint16_t force_max_age;       /* cycles since the last usable force frame, while running */
    uint16_t setpoint_max_age;    /* cycles since the last usable set-point, while running */
    uint16_t sync_timeout_cycles; /* joint periods without SYNC before SYNC_LOST (port-timed) */
} hdc_drive_limits;

/* Received streams, each with its own E2E receiver state */
typedef enum {
    HDC_RX_EMERGENCY_STOP = 0,
    HDC_RX_DRIVE_COMMAND = 1,
    HDC_RX_SYNC = 2,
    HDC_RX_JOINT1 = 3,
    HDC_RX_JOINT2 = 4,
    HDC_RX_FORCE = 5,
    HDC_RX_SETPOINT = 6,
    HDC_RX_COUNT = 7
} hdc_drive_rx_stream;

enum { HDC_DRIVE_TX_QUEUE = 8, HDC_SYNC_CYCLE_MODULUS = 60000 };

typedef struct {
    hdc_config cfg;
    hdc_drive_limits limits;
    hdc_controller ctl;
    hdc_drive_state state;
    uint16_t fault_bits;

    hdc_e2e_p02_rx_state_t rx[HDC_RX_COUNT];
    hdc_e2e_p02_tx_state_t tx_torque;
    hdc_e2e_p02_tx_state_t tx_status;
    hdc_e2e_p02_tx_state_t tx_sync;   /* cycle master mode only */

    hdc_measurement meas;      /* latest usable values */
    uint8_t joint_fresh;       /* bit i: joint i measured since the last SYNC */
    bool force_fresh;
    uint16_t force_age;        /* SYNC cycles since the last usable force frame */
    hdc_setpoint setpoint;
    bool setpoint_fresh;
    bool setpoint_valid;
    uint16_t setpoint_age;
    uint16_t cycle;            /* last SYNC cycle */
    bool cycle_known;
    uint16_t meas_missing_run; /* consecutive cycles without complete joint measurements */
    uint16_t sync_missing_run; /* consecutive port timeouts without SYNC */
    bool start_requested;

    /* counters for DRIVE_STATUS and diagnostics (saturating) */
    uint32_t e2e_errors;
    uint32_t value_rejects;
    uint32_t deadline_misses;
    uint32_t cycles;
    uint16_t joint_tick_time;  /* 0.1 us units, reported by the port; 0 = not measured */
    hdc_command last_cmd;

    hdc_can_frame txq[HDC_DRIVE_TX_QUEUE];
    uint8_t tx_head;
    uint8_t tx_len;
    uint32_t tx_overflows;
} hdc_drive;

void hdc_drive_default_limits(const hdc_config *cfg, hdc_drive_limits *limits);

/* Validates the configuration (the core's rules, plus joint_ratio dividing the SYNC cycle
 * modulus and a 2-joint arm for the protocol's frames); starts DISABLED. */
hdc_status hdc_drive_init(hdc_drive *drive, const hdc_config *cfg, const hdc_drive_limits *limits);

/* Handle one received frame. Unknown IDs are ignored; bad frames are counted, never used. */
void hdc_drive_receive(hdc_drive *drive, const hdc_can_frame *frame);

/* The port calls this once per joint period in which no SYNC arrived (own timer). */
void hdc_drive_sync_timeout(hdc_drive *drive);

/* Cycle master mode (the drive keeps the time): open the next cycle by queueing SYNC(k+1)
 * (the plant samples on it); later, when the joint measurements are in or the port's
 * deadline has come, close it (what receiving SYNC does in follower mode). */
void hdc_drive_open_cycle(hdc_drive *drive);
void hdc_drive_close_cycle(hdc_drive *drive);

/* True when every joint measurement of the open cycle has arrived. */
bool hdc_drive_cycle_complete(const hdc_drive *drive);

/* Orderly stop (SIGTERM, power down): DISABLED, and a TORQUE_CMD of zero queued. */
void hdc_drive_shutdown(hdc_drive *drive);

/* Next frame to transmit; false when the queue is empty. */
bool hdc_drive_pop_tx(hdc_drive *drive, hdc_can_frame *frame);

/* Execution time of the last joint tick, ns (reported in DRIVE_STATUS). */
void hdc_drive_report_tick_time(hdc_drive *drive, uint32_t ns);

#endif
