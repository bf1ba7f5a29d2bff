/* The fuzz bench (see drive_bench.h). */
#include "drive_bench.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdc_can.h"
#include "param_service.h"
#include "param_store.h"

static void setup_failed(const fuzz_bench *b, const char *what)
{
    /* deterministic (no fuzz input is read before the start state): the first input shows it */
    fprintf(stderr, "FUZZ BENCH SETUP FAILED: %s (drive state %d, fault bits 0x%04x)\n", what,
            (int)b->drive.state, (unsigned)b->drive.fault_bits);
    abort();
}

static void start_drive(fuzz_bench *b)
{
    hdc_config cfg;
    hdc_drive_limits limits;
    if (b->has_store) {
        hdc_params_defaults(&cfg, &limits); /* what booting on an erased store gives */
    } else { /* as hdc-drive starts without --store (firmware/ports/linux/drive_main.c) */
        hdc_config_paper_defaults(&cfg);
        hdc_drive_default_limits(&cfg, &limits);
    }
    if (hdc_drive_init(&b->drive, &cfg, &limits) != HDC_OK) {
        setup_failed(b, "the drive refuses the table's defaults");
    }
    fuzz_monitor_init(&b->monitor);
}

void fuzz_bench_init(fuzz_bench *b, bool with_store)
{
    memset(b, 0, sizeof *b);
    fuzz_host_init(&b->host);
    b->has_store = with_store
                   && hdc_ram_flash_init(&b->medium, &b->store, 256U, 8U, 8U);
    start_drive(b);
}

void fuzz_bench_reboot(fuzz_bench *b)
{
    if (b->has_store) {
        hdc_ram_flash_cut_after(&b->medium, -1, false); /* the power is back */
    }
    b->master = false;
    start_drive(b);
    fuzz_bench_boot(b);
}

void fuzz_bench_receive(fuzz_bench *b, const hdc_can_frame *f)
{
    fuzz_host_remember(&b->host, f);
    fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_RECEIVE, f);
    hdc_drive_receive(&b->drive, f);
    fuzz_monitor_after(&b->monitor, &b->drive);
}

void fuzz_bench_send(fuzz_bench *b, hdc_can_frame f)
{
    fuzz_bench_receive(b, &f);
}

void fuzz_bench_boot(fuzz_bench *b)
{
    fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_BOOT, NULL);
    hdc_drive_boot(&b->drive, b->has_store ? &b->store : NULL);
    fuzz_monitor_after(&b->monitor, &b->drive);
}

void fuzz_bench_sync_timeout(fuzz_bench *b)
{
    fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_SYNC_TIMEOUT, NULL);
    hdc_drive_sync_timeout(&b->drive);
    fuzz_monitor_after(&b->monitor, &b->drive);
}

void fuzz_bench_shutdown(fuzz_bench *b)
{
    /* the zero torque it sends is checked like any other: non-zero outside RUNNING aborts */
    fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_SHUTDOWN, NULL);
    hdc_drive_shutdown(&b->drive);
    fuzz_monitor_after(&b->monitor, &b->drive);
}

void fuzz_bench_report_tick_time(fuzz_bench *b, uint32_t ns)
{
    fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_OTHER, NULL);
    hdc_drive_report_tick_time(&b->drive, ns);
    fuzz_monitor_after(&b->monitor, &b->drive);
}

/* The plant's frames of joint cycle `cycle` (the one the next SYNC, or close, ends). */
static void measurements(fuzz_bench *b, uint16_t cycle, uint8_t flags)
{
    const bool task = cycle % b->drive.cfg.joint_ratio == 0U;
    b->host.frame_cycle = cycle;
    if ((task && (flags & FUZZ_CYCLE_NO_FORCE) == 0U) || (flags & FUZZ_CYCLE_EXTRA_FORCE) != 0U) {
        fuzz_bench_send(b, fuzz_host_force(&b->host));
    }
    if (task && (flags & FUZZ_CYCLE_NO_SETPOINT) == 0U) {
        b->host.force_axes = b->drive.cfg.force_axes; /* the host knows what it configured */
        fuzz_bench_send(b, fuzz_host_setpoint(&b->host));
    }
    if ((flags & FUZZ_CYCLE_NO_JOINT1) == 0U) {
        fuzz_bench_send(b, fuzz_host_joint(&b->host, 0U));
    }
    if ((flags & FUZZ_CYCLE_NO_JOINT2) == 0U) {
        fuzz_bench_send(b, fuzz_host_joint(&b->host, 1U));
    }
}

void fuzz_bench_cycle(fuzz_bench *b, uint8_t flags, uint8_t lost)
{
    const uint32_t modulus = (uint32_t)HDC_SYNC_CYCLE_MODULUS;
    uint16_t cycle = b->host.cycle;
    if (b->master) {
        fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_OPEN_CYCLE, NULL);
        hdc_drive_open_cycle(&b->drive);
        fuzz_monitor_after(&b->monitor, &b->drive);
        measurements(b, b->drive.cycle, flags);
        {
            /* the port closes early once the cycle is complete; a cycle closed incomplete is a
             * deadline miss */
            const bool complete = hdc_drive_cycle_complete(&b->drive);
            const uint32_t misses = b->drive.deadline_misses;
            fuzz_monitor_before(&b->monitor, &b->drive, FUZZ_CALL_CLOSE_CYCLE, NULL);
            hdc_drive_close_cycle(&b->drive);
            fuzz_monitor_after(&b->monitor, &b->drive);
            if (complete != (b->drive.deadline_misses == misses)) {
                fuzz_violation(&b->drive, "a complete cycle counted as a deadline miss, or not");
            }
        }
        return;
    }
    if ((flags & FUZZ_CYCLE_LOST_SYNCS) != 0U) {
        cycle = (uint16_t)(((uint32_t)cycle + lost) % modulus);
    }
    if ((flags & FUZZ_CYCLE_REPEAT_SYNC) != 0U) {
        cycle = (uint16_t)(((uint32_t)b->host.cycle + modulus - 1U) % modulus);
    }
    measurements(b, cycle, flags);
    fuzz_bench_send(b, fuzz_host_sync(&b->host, cycle));
    if ((flags & FUZZ_CYCLE_REPEAT_SYNC) == 0U) {
        b->host.cycle = (uint16_t)(((uint32_t)cycle + 1U) % modulus);
    }
}

void fuzz_bench_command(fuzz_bench *b, uint8_t command)
{
    fuzz_bench_send(b, fuzz_host_command(&b->host, command));
}

static void expect(const fuzz_bench *b, hdc_drive_state state, const char *what)
{
    if (b->drive.state != state) {
        setup_failed(b, what);
    }
}

/* A saved set whose payload then lost a bit: our magic, a bad CRC, no other copy. */
static void damage_store(fuzz_bench *b)
{
    uint8_t payload[HDC_PARAMS_STORED_BYTES];
    const uint32_t n = hdc_params_serialise(&b->drive.cfg, &b->drive.limits, payload,
                                            (uint32_t)sizeof payload);
    if (!b->has_store || hdc_store_save(&b->store, payload, n) != HDC_STORE_OK) {
        setup_failed(b, "cannot save to the RAM store");
    }
    b->medium.mem[16U + 3U] ^= 0x01U; /* a payload byte (after the 16-byte header span) */
}

/* Cycles until the streams are fresh and trusted (their E2E state machines VALID): the
 * measurements before the first SYNC cannot be judged (the drive does not know the cycle),
 * the next two make the joint streams VALID. */
static void warm_up(fuzz_bench *b)
{
    unsigned i;
    for (i = 0U; i < 3U; ++i) {
        fuzz_bench_cycle(b, FUZZ_CYCLE_EXTRA_FORCE, 0U);
    }
}

static void arm(fuzz_bench *b)
{
    warm_up(b);
    fuzz_bench_command(b, HDC_CAN_DRIVE_COMMAND_COMMAND_ARM_CHOICE);
    expect(b, HDC_DRIVE_ARMED, "ARM refused");
}

static void run_up(fuzz_bench *b)
{
    unsigned i;
    arm(b);
    fuzz_bench_command(b, HDC_CAN_DRIVE_COMMAND_COMMAND_START_CHOICE);
    for (i = 0U; i < 12U && b->drive.state == HDC_DRIVE_ARMED; ++i) {
        fuzz_bench_cycle(b, 0U, 0U);
    }
    expect(b, HDC_DRIVE_RUNNING, "START did not take effect");
}

void fuzz_bench_start(fuzz_bench *b, fuzz_start start)
{
    fuzz_bench_init(b, start != FUZZ_START_NO_STORE);
    if (start == FUZZ_START_BOOT) {
        return;
    }
    if (start == FUZZ_START_STORE_FAULT) {
        damage_store(b);
    }
    fuzz_bench_boot(b);
    switch (start) {
    case FUZZ_START_IDLE:
    case FUZZ_START_NO_STORE:
        expect(b, HDC_DRIVE_IDLE, "did not boot to IDLE");
        break;
    case FUZZ_START_STORE_FAULT:
        expect(b, HDC_DRIVE_FAULT, "a damaged store did not latch FAULT STORE");
        break;
    case FUZZ_START_IDLE_STREAMS:
        warm_up(b);
        break;
    case FUZZ_START_ARMED:
    case FUZZ_START_START_PENDING:
        arm(b);
        if (start == FUZZ_START_START_PENDING) {
            fuzz_bench_command(b, HDC_CAN_DRIVE_COMMAND_COMMAND_START_CHOICE);
            if (!b->drive.start_requested) {
                setup_failed(b, "START refused");
            }
        }
        break;
    case FUZZ_START_MASTER:
        b->master = true;
        run_up(b);
        break;
    default: /* RUNNING and what follows from it */
        run_up(b);
        if (start == FUZZ_START_FAULT) {
            unsigned i;
            for (i = 0U; i < 4U; ++i) {
                fuzz_bench_cycle(b, FUZZ_CYCLE_NO_JOINT1 | FUZZ_CYCLE_NO_JOINT2, 0U);
            }
            expect(b, HDC_DRIVE_FAULT, "lost measurements did not fault");
        } else if (start == FUZZ_START_ESTOP) {
            fuzz_bench_send(b, fuzz_host_estop(&b->host, 1U));
            expect(b, HDC_DRIVE_ESTOP, "EMERGENCY_STOP did not stop");
        }
        break;
    }
}
