/* libFuzzer harness: the drive's frame receive path, in sequences, from every drive state.
 *
 * Input: a start state (fuzz_start, one byte), then operations until the input ends. Each
 * operation is a byte (low nibble: what; high nibble: a small argument) and its fields:
 *   RAW        any ID (one of the DBC's, or any 11- or 29-bit value), DLC 0..15, 8 bytes
 *   PROTECTED  a frame of one of the drive's messages with these 8 bytes, given the right
 *              E2E counter, request number or cycle and CRC by the host (optionally after lost
 *              frames, of another cycle than the next SYNC's, or with a wrong DLC)
 *   CYCLE      1..16 plant cycles: measurements, task frames, SYNC (some left out, lost
 *              SYNCs, a repeated SYNC)
 *   TIMEOUT    1..16 joint periods without SYNC (hdc_drive_sync_timeout)
 *   COMMAND    DRIVE_COMMAND: new, stale (a repeated number), too far ahead, any value
 *   PARAM      PARAM_REQUEST: read, write, save, restore defaults of a table parameter
 *   TRACE      a trace read, status, abort, or a configuration / trigger with or without
 *              its PREPARE
 *   REPLAY     one of the last 8 frames again, as it was or with one bit flipped
 *   BOOT       hdc_drive_boot (acts only in BOOT and ESTOP) and a tick time report
 *   REBOOT     power cycle, optionally with a bit of the parameter store flipped first
 *   PLANT      new measurement or set-point values (raw wire values)
 *   SHUTDOWN   the orderly stop; the run ends there
 * Every call into the drive is checked by the safety monitor (safety_monitor.h). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "drive_bench.h"
#include "fuzz_input.h"
#include "hdc_can.h"
#include "hdc_can_e2e.h"
#include "param_choice.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

enum {
    OP_RAW,
    OP_PROTECTED,
    OP_CYCLE,
    OP_TIMEOUT,
    OP_COMMAND,
    OP_PARAM,
    OP_TRACE,
    OP_REPLAY,
    OP_BOOT,
    OP_REBOOT,
    OP_PLANT,
    OP_SHUTDOWN,
    OP_COUNT
};

/* Every frame of the DBC: the ones the drive receives first. */
static const uint32_t DBC_IDS[16] = {
    HDC_CAN_ID_EMERGENCY_STOP, HDC_CAN_ID_DRIVE_COMMAND, HDC_CAN_ID_SYNC,
    HDC_CAN_ID_JOINT1_MEAS,    HDC_CAN_ID_JOINT2_MEAS,   HDC_CAN_ID_FORCE_MEAS,
    HDC_CAN_ID_TASK_SETPOINT,  HDC_CAN_ID_PARAM_REQUEST, HDC_CAN_ID_TRACE_CONFIG,
    HDC_CAN_ID_TRACE_TRIGGER,  HDC_CAN_ID_TRACE_READ,    HDC_CAN_ID_TORQUE_CMD,
    HDC_CAN_ID_DRIVE_STATUS,   HDC_CAN_ID_PARAM_RESPONSE, HDC_CAN_ID_TRACE_DATA,
    HDC_CAN_ID_TRACE_STATUS};
enum { RECEIVED_IDS = 11 };

static void raw_frame(fuzz_bench *b, fuzz_input *in)
{
    hdc_can_frame f;
    const uint8_t sel = fuzz_u8(in);
    memset(&f, 0, sizeof f);
    if (sel < 0xF0U) {
        f.id = DBC_IDS[sel % 16U];
    } else if (sel < 0xFFU) {
        f.id = (uint32_t)fuzz_u16(in) & 0x7FFU;
    } else {
        f.id = fuzz_u32(in);
    }
    f.dlc = (uint8_t)(fuzz_u8(in) & 0x0FU); /* 9..15: what a CAN FD controller could hand over */
    fuzz_bytes(in, f.data, sizeof f.data);
    fuzz_bench_receive(b, &f);
}

static void protected_frame(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    hdc_can_frame f;
    const hdc_e2e_p02_config_t *e2e;
    const uint8_t dlc_sel = fuzz_u8(in);
    memset(&f, 0, sizeof f);
    f.id = DBC_IDS[(unsigned)fuzz_u8(in) % (unsigned)RECEIVED_IDS];
    e2e = hdc_can_e2e_config(f.id);
    f.dlc = (dlc_sel & 0xF0U) == 0U || e2e == NULL ? (e2e != NULL ? e2e->length : 8U)
                                                   : (uint8_t)(dlc_sel & 0x0FU);
    fuzz_bytes(in, f.data, sizeof f.data);
    if (e2e != NULL && e2e->cycle_bound != 0U) { /* of a cycle -4 .. +11 from the next SYNC's */
        b->host.frame_cycle = (uint16_t)(((uint32_t)b->host.cycle + (uint32_t)HDC_SYNC_CYCLE_MODULUS
                                          + arg - 4U) % (uint32_t)HDC_SYNC_CYCLE_MODULUS);
    } else {
        fuzz_host_skip(&b->host, fuzz_stream_of(f.id), arg); /* frames lost before this one */
    }
    fuzz_host_protect(&b->host, &f);
    fuzz_bench_receive(b, &f);
}

static void command(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    const uint8_t cmd = (uint8_t)(arg & 0x03U);
    switch (arg >> 2) {
    case 0U:
        fuzz_bench_command(b, cmd);
        break;
    case 1U: /* the last number again: stale */
        fuzz_host_skip(&b->host, HDC_RX_DRIVE_COMMAND, 0xFFFFFFU);
        fuzz_bench_command(b, cmd);
        break;
    case 2U: /* lost requests, or far ahead (outside the window) */
        fuzz_host_skip(&b->host, HDC_RX_DRIVE_COMMAND, fuzz_u16(in));
        fuzz_bench_command(b, cmd);
        break;
    default: /* any command value */
        fuzz_bench_command(b, fuzz_u8(in));
        break;
    }
}

static void param(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    const uint8_t id = fuzz_param_id(in);
    const float value = fuzz_param_value(in, id);
    fuzz_bench_send(b, fuzz_host_param(&b->host, (uint8_t)(arg & 0x03U), id, value));
}

static void trace_config(fuzz_bench *b, fuzz_input *in)
{
    uint8_t data[8];
    struct hdc_can_trace_config_t m;
    (void)hdc_can_trace_config_init(&m);
    m.channels = fuzz_u8(in);
    m.signal1 = fuzz_u8(in);
    m.signal2 = fuzz_u8(in);
    m.signal3 = fuzz_u8(in);
    m.signal4 = fuzz_u8(in);
    m.decimation = fuzz_u16(in);
    fuzz_bench_send(b, fuzz_host_frame(&b->host, HDC_CAN_ID_TRACE_CONFIG, data,
                                       hdc_can_trace_config_pack(data, &m, sizeof data)));
}

static void trace_trigger(fuzz_bench *b, fuzz_input *in)
{
    uint8_t data[8];
    struct hdc_can_trace_trigger_t m;
    (void)hdc_can_trace_trigger_init(&m);
    m.mode = fuzz_u8(in);
    m.source = fuzz_u8(in);
    m.pretrigger = fuzz_u8(in);
    m.level = fuzz_f32(in);
    fuzz_bench_send(b, fuzz_host_frame(&b->host, HDC_CAN_ID_TRACE_TRIGGER, data,
                                       hdc_can_trace_trigger_pack(data, &m, sizeof data)));
}

static void trace(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    const uint8_t prepare = HDC_CAN_TRACE_READ_OP_PREPARE_CHOICE;
    switch (arg % 6U) {
    case 0U:
        fuzz_bench_send(b, fuzz_host_trace_read(&b->host, prepare, 0U, 0U));
        trace_config(b, in);
        break;
    case 1U:
        fuzz_bench_send(b, fuzz_host_trace_read(&b->host, prepare, 0U, 0U));
        trace_trigger(b, in);
        break;
    case 2U: {
        const uint16_t start = fuzz_u16(in);
        fuzz_bench_send(b, fuzz_host_trace_read(&b->host, HDC_CAN_TRACE_READ_OP_READ_CHOICE,
                                                start, fuzz_u8(in)));
        break;
    }
    case 3U:
        fuzz_bench_send(b, fuzz_host_trace_read(&b->host, HDC_CAN_TRACE_READ_OP_STATUS_CHOICE,
                                                0U, 0U));
        break;
    case 4U:
        fuzz_bench_send(b, fuzz_host_trace_read(&b->host, HDC_CAN_TRACE_READ_OP_ABORT_CHOICE,
                                                0U, 0U));
        break;
    default: /* no PREPARE: refused as stale */
        if ((fuzz_u8(in) & 1U) != 0U) {
            trace_config(b, in);
        } else {
            trace_trigger(b, in);
        }
        break;
    }
}

static void replay(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    const unsigned kept = b->host.sent_count < (unsigned)FUZZ_HOST_HISTORY
                              ? b->host.sent_count : (unsigned)FUZZ_HOST_HISTORY;
    const uint8_t back = fuzz_u8(in);
    hdc_can_frame f;
    if (kept == 0U) {
        return;
    }
    f = b->host.sent[(b->host.sent_count - 1U - (unsigned)back % kept)
                     % (unsigned)FUZZ_HOST_HISTORY];
    if ((arg & 1U) != 0U) { /* corrupted on the bus */
        const uint8_t bit = fuzz_u8(in);
        f.data[(bit >> 3) & 7U] ^= (uint8_t)(1U << (bit & 7U));
    }
    fuzz_bench_receive(b, &f);
}

static void plant(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    fuzz_host *h = &b->host;
    switch (arg % 4U) {
    case 0U:
        h->position[0] = (int32_t)fuzz_u32(in);
        h->velocity[0] = (int32_t)fuzz_u32(in);
        h->position[1] = (int32_t)fuzz_u32(in);
        h->velocity[1] = (int32_t)fuzz_u32(in);
        break;
    case 1U:
        h->force[0] = (int32_t)fuzz_u32(in);
        h->force[1] = (int32_t)fuzz_u32(in);
        break;
    case 2U:
        h->f_d = (int16_t)fuzz_u16(in);
        h->v_d = (int16_t)fuzz_u16(in);
        break;
    default: { /* back to the task's values, counters kept */
        fuzz_host fresh;
        fuzz_host_init(&fresh);
        memcpy(h->position, fresh.position, sizeof h->position);
        memcpy(h->velocity, fresh.velocity, sizeof h->velocity);
        memcpy(h->force, fresh.force, sizeof h->force);
        h->f_d = fresh.f_d;
        h->v_d = fresh.v_d;
        break;
    }
    }
}

static void reboot(fuzz_bench *b, fuzz_input *in, uint8_t arg)
{
    if ((arg & 1U) != 0U && b->has_store) { /* a bad cell, or a bit flipped by radiation */
        const uint16_t at = (uint16_t)(fuzz_u16(in) % b->medium.size);
        b->medium.mem[at] ^= (uint8_t)(1U << (arg >> 1 & 7U));
    }
    fuzz_bench_reboot(b);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_bench b;
    fuzz_input in;
    bool running = true;
    fuzz_input_init(&in, data, size);
    fuzz_bench_start(&b, (fuzz_start)(fuzz_u8(&in) % (uint8_t)FUZZ_START_COUNT));
    while (running && fuzz_input_more(&in)) {
        const uint8_t op = fuzz_u8(&in);
        const uint8_t arg = (uint8_t)(op >> 4);
        unsigned i;
        switch (op & 0x0FU) {
        case OP_RAW:
            raw_frame(&b, &in);
            break;
        case OP_PROTECTED:
            protected_frame(&b, &in, arg);
            break;
        case OP_CYCLE: {
            const uint8_t flags = fuzz_u8(&in);
            const uint8_t lost = (uint8_t)(1U + fuzz_u8(&in) % 8U);
            for (i = 0U; i <= arg; ++i) {
                fuzz_bench_cycle(&b, flags, lost);
            }
            break;
        }
        case OP_TIMEOUT:
            for (i = 0U; i <= arg; ++i) {
                fuzz_bench_sync_timeout(&b);
            }
            break;
        case OP_COMMAND:
            command(&b, &in, arg);
            break;
        case OP_PARAM:
            param(&b, &in, arg);
            break;
        case OP_TRACE:
            trace(&b, &in, arg);
            break;
        case OP_REPLAY:
            replay(&b, &in, arg);
            break;
        case OP_BOOT:
            fuzz_bench_boot(&b);
            fuzz_bench_report_tick_time(&b, fuzz_u32(&in));
            break;
        case OP_REBOOT:
            reboot(&b, &in, arg);
            break;
        case OP_PLANT:
            plant(&b, &in, arg);
            break;
        case OP_SHUTDOWN:
            fuzz_bench_shutdown(&b);
            running = false;
            break;
        default: /* 12..15: one more plant cycle, the commonest thing on the bus */
            fuzz_bench_cycle(&b, 0U, 1U);
            break;
        }
    }
    return 0;
}
