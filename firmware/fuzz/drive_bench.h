/* A drive on a fuzz bench: the drive, its parameter store on a RAM medium, its peers
 * (host_side.h) and the safety monitor around every call (safety_monitor.h).
 *
 * Everything lives in one struct on the harness's stack and is rebuilt for every input, so
 * runs never share state (and the firmware's no-mutable-globals rule holds here too). The
 * start states are reached the way a host reaches them: valid frames, E2E-protected. */
#ifndef HDC_FUZZ_DRIVE_BENCH_H
#define HDC_FUZZ_DRIVE_BENCH_H

#include <stdbool.h>
#include <stdint.h>

#include "drive.h"
#include "host_side.h"
#include "ram_flash.h"
#include "safety_monitor.h"

/* Where a run starts. */
typedef enum {
    FUZZ_START_BOOT,          /* hdc_drive_init only */
    FUZZ_START_IDLE,          /* booted on an erased store */
    FUZZ_START_IDLE_STREAMS,  /* IDLE, measurement streams running (ARM would be accepted) */
    FUZZ_START_ARMED,
    FUZZ_START_START_PENDING, /* ARMED, START accepted, waiting for the task cycle */
    FUZZ_START_RUNNING,
    FUZZ_START_FAULT,         /* RUNNING, then the joint measurements lost: MEAS_LOST */
    FUZZ_START_ESTOP,         /* RUNNING, then EMERGENCY_STOP */
    FUZZ_START_STORE_FAULT,   /* booted on a store whose only copy is damaged: FAULT STORE */
    FUZZ_START_MASTER,        /* RUNNING as the cycle master (the drive sends SYNC) */
    FUZZ_START_NO_STORE,      /* IDLE without a store, as hdc-drive starts: SAVE is refused */
    FUZZ_START_COUNT
} fuzz_start;

/* What a plant cycle sends (bits of fuzz_bench_cycle's flags). */
enum {
    FUZZ_CYCLE_NO_JOINT1 = 0x01,
    FUZZ_CYCLE_NO_JOINT2 = 0x02,
    FUZZ_CYCLE_EXTRA_FORCE = 0x04,  /* force in a cycle that is not a task cycle */
    FUZZ_CYCLE_NO_FORCE = 0x08,
    FUZZ_CYCLE_NO_SETPOINT = 0x10,
    FUZZ_CYCLE_LOST_SYNCS = 0x20,   /* the cycle master skipped (lost) cycles before this SYNC */
    FUZZ_CYCLE_REPEAT_SYNC = 0x40   /* the same cycle number again */
};

typedef struct {
    hdc_drive drive;
    fuzz_host host;
    fuzz_monitor monitor;
    hdc_ram_flash medium;
    hdc_flash store;
    bool has_store;
    bool master;       /* the drive is the cycle master (open/close cycle) */
} fuzz_bench;

/* A fresh drive, not booted: on an erased RAM store (256-byte pages x 8, 8-byte write units)
 * with the table's defaults when with_store, else as hdc-drive without a store starts (the
 * paper defaults, hdc_drive_default_limits). */
void fuzz_bench_init(fuzz_bench *b, bool with_store);

/* Power cycle: the drive restarts on what its store holds (the monitor restarts with it). */
void fuzz_bench_reboot(fuzz_bench *b);

/* Takes the bench to a start state with valid frames; aborts if the drive does not get there
 * (a harness that cannot reach RUNNING would pass vacuously). */
void fuzz_bench_start(fuzz_bench *b, fuzz_start start);

/* Monitored calls into the drive. */
void fuzz_bench_receive(fuzz_bench *b, const hdc_can_frame *f);
void fuzz_bench_boot(fuzz_bench *b);
void fuzz_bench_sync_timeout(fuzz_bench *b);
void fuzz_bench_shutdown(fuzz_bench *b);
void fuzz_bench_report_tick_time(fuzz_bench *b, uint32_t ns);

/* A protected frame from the host (fuzz_host_protect) sent to the drive. */
void fuzz_bench_send(fuzz_bench *b, hdc_can_frame f);

/* One joint cycle of the plant (measurements, on task cycles force and set-point) closed by
 * the cycle master's SYNC or, in master mode, by the drive's own open and close; lost is the
 * number of cycles skipped with FUZZ_CYCLE_LOST_SYNCS. */
void fuzz_bench_cycle(fuzz_bench *b, uint8_t flags, uint8_t lost);

/* A DRIVE_COMMAND from the host, newest number. */
void fuzz_bench_command(fuzz_bench *b, uint8_t command);

#endif
