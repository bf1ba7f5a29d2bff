/* The drive's peers in a fuzz run (see host_side.h). */
#include "host_side.h"

#include <string.h>

#include "hdc_can.h"
#include "hdc_can_e2e.h"

#define NUMBER_MASK 0xFFFFFFUL /* request numbers count modulo 2^24 (e2e_p02.h) */

int fuzz_stream_of(uint32_t id)
{
    switch (id) {
    case HDC_CAN_ID_EMERGENCY_STOP:
        return HDC_RX_EMERGENCY_STOP;
    case HDC_CAN_ID_DRIVE_COMMAND:
        return HDC_RX_DRIVE_COMMAND;
    case HDC_CAN_ID_SYNC:
        return HDC_RX_SYNC;
    case HDC_CAN_ID_JOINT1_MEAS:
        return HDC_RX_JOINT1;
    case HDC_CAN_ID_JOINT2_MEAS:
        return HDC_RX_JOINT2;
    case HDC_CAN_ID_FORCE_MEAS:
        return HDC_RX_FORCE;
    case HDC_CAN_ID_TASK_SETPOINT:
        return HDC_RX_SETPOINT;
    case HDC_CAN_ID_PARAM_REQUEST:
        return HDC_RX_PARAM;
    case HDC_CAN_ID_TRACE_CONFIG:
        return HDC_RX_TRACE_CONFIG;
    case HDC_CAN_ID_TRACE_TRIGGER:
        return HDC_RX_TRACE_TRIGGER;
    case HDC_CAN_ID_TRACE_READ:
        return HDC_RX_TRACE_READ;
    default:
        return -1;
    }
}

void fuzz_host_init(fuzz_host *host)
{
    unsigned i;
    memset(host, 0, sizeof *host);
    for (i = 0U; i < (unsigned)HDC_RX_COUNT; ++i) {
        (void)hdc_e2e_p02_tx_init(&host->tx[i]);
    }
    host->cycle = (uint16_t)FUZZ_HOST_START_CYCLE;
    host->frame_cycle = host->cycle;
    /* the paper task's start configuration (hil/bench/firmware_config.start_configuration),
     * at rest, pressing 10 N on the surface; set-point 10 N and 0.2 m/s along it */
    host->position[0] = hdc_can_joint1_meas_position_encode(1.48868241f);
    host->position[1] = hdc_can_joint2_meas_position_encode(-1.89652581f);
    host->force[1] = hdc_can_force_meas_fy_encode(10.0f);
    host->force_axes = 2U;
    host->f_d = hdc_can_task_setpoint_f_d_encode(10.0f);
    host->v_d = hdc_can_task_setpoint_v_d_encode(0.2f);
}

/* The wire's part of a request number in the frame's `sequence` signal, and the counter. */
static bool put_request_number(hdc_can_frame *f, uint32_t wire_sequence)
{
    switch (f->id) {
    case HDC_CAN_ID_DRIVE_COMMAND: {
        struct hdc_can_drive_command_t m;
        if (hdc_can_drive_command_unpack(&m, f->data, f->dlc) != 0) {
            return false;
        }
        m.sequence = (uint16_t)wire_sequence;
        return hdc_can_drive_command_pack(f->data, &m, sizeof f->data) > 0;
    }
    case HDC_CAN_ID_PARAM_REQUEST: {
        struct hdc_can_param_request_t m;
        if (hdc_can_param_request_unpack(&m, f->data, f->dlc) != 0) {
            return false;
        }
        m.sequence = (uint16_t)wire_sequence;
        return hdc_can_param_request_pack(f->data, &m, sizeof f->data) > 0;
    }
    case HDC_CAN_ID_TRACE_READ: {
        struct hdc_can_trace_read_t m;
        if (hdc_can_trace_read_unpack(&m, f->data, f->dlc) != 0) {
            return false;
        }
        m.sequence = (uint16_t)wire_sequence;
        return hdc_can_trace_read_pack(f->data, &m, sizeof f->data) > 0;
    }
    default:
        return false;
    }
}

void fuzz_host_protect(fuzz_host *host, hdc_can_frame *f)
{
    const hdc_e2e_p02_config_t *e2e = hdc_can_e2e_config(f->id);
    const int stream = fuzz_stream_of(f->id);
    if (e2e == 0 || stream < 0 || f->dlc != e2e->length) {
        return;
    }
    if (e2e->cycle_bound != 0U) {
        (void)hdc_e2e_p02_protect_cycle(e2e, f->data, f->dlc, host->frame_cycle);
        return;
    }
    if (e2e->sequence_bits == 0U) {
        (void)hdc_e2e_p02_protect(e2e, &host->tx[stream], f->data, f->dlc);
        return;
    }
    {
        const uint32_t n = host->number[stream] & NUMBER_MASK;
        const uint32_t bits = e2e->sequence_bits;
        const uint8_t epoch = (uint8_t)((n >> (bits + 4U)) & 0xFFU);
        uint8_t c, data_id;
        if (!put_request_number(f, (n >> 4) & ((1UL << bits) - 1UL))) {
            return;
        }
        f->data[1] = (uint8_t)((f->data[1] & 0xF0U) | (n & 0x0FU));
        /* profile 2 with the epoch's low byte XORed into the data ID (e2e_p02.h) */
        data_id = (uint8_t)(e2e->data_id_list[n & 0x0FU] ^ epoch);
        c = hdc_e2e_crc8h2f(&f->data[1], (size_t)f->dlc - 1U, 0U, true);
        f->data[0] = hdc_e2e_crc8h2f(&data_id, 1U, c, false);
        host->number[stream] = (n + 1U) & NUMBER_MASK;
    }
}

void fuzz_host_skip(fuzz_host *host, int stream, uint32_t n)
{
    if (stream < 0 || stream >= (int)HDC_RX_COUNT) {
        return;
    }
    host->tx[stream].counter = (uint8_t)((host->tx[stream].counter + n) & 0x0FU);
    host->number[stream] = (host->number[stream] + n) & NUMBER_MASK;
}

void fuzz_host_remember(fuzz_host *host, const hdc_can_frame *f)
{
    host->sent[host->sent_count % (unsigned)FUZZ_HOST_HISTORY] = *f;
    host->sent_count++;
}

hdc_can_frame fuzz_host_frame(fuzz_host *host, uint32_t id, const uint8_t *data, int pack_result)
{
    hdc_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    if (pack_result > 0 && pack_result <= 8) {
        f.dlc = (uint8_t)pack_result;
        memcpy(f.data, data, (size_t)pack_result);
        fuzz_host_protect(host, &f);
    }
    return f;
}

hdc_can_frame fuzz_host_joint(fuzz_host *host, unsigned joint)
{
    uint8_t data[8];
    if (joint == 0U) {
        struct hdc_can_joint1_meas_t m;
        (void)hdc_can_joint1_meas_init(&m);
        m.position = host->position[0];
        m.velocity = host->velocity[0];
        return fuzz_host_frame(host, HDC_CAN_ID_JOINT1_MEAS, data,
                      hdc_can_joint1_meas_pack(data, &m, sizeof data));
    } else {
        struct hdc_can_joint2_meas_t m;
        (void)hdc_can_joint2_meas_init(&m);
        m.position = host->position[1];
        m.velocity = host->velocity[1];
        return fuzz_host_frame(host, HDC_CAN_ID_JOINT2_MEAS, data,
                      hdc_can_joint2_meas_pack(data, &m, sizeof data));
    }
}

hdc_can_frame fuzz_host_force(fuzz_host *host)
{
    uint8_t data[8];
    struct hdc_can_force_meas_t m;
    (void)hdc_can_force_meas_init(&m);
    m.fx = host->force[0];
    m.fy = host->force[1];
    return fuzz_host_frame(host, HDC_CAN_ID_FORCE_MEAS, data, hdc_can_force_meas_pack(data, &m, sizeof data));
}

hdc_can_frame fuzz_host_setpoint(fuzz_host *host)
{
    uint8_t data[8];
    struct hdc_can_task_setpoint_t m;
    (void)hdc_can_task_setpoint_init(&m);
    m.force_axes = host->force_axes;
    m.f_d = host->f_d;
    m.v_d = host->v_d;
    return fuzz_host_frame(host, HDC_CAN_ID_TASK_SETPOINT, data,
                  hdc_can_task_setpoint_pack(data, &m, sizeof data));
}

hdc_can_frame fuzz_host_sync(fuzz_host *host, uint16_t cycle)
{
    uint8_t data[8];
    struct hdc_can_sync_t m;
    (void)hdc_can_sync_init(&m);
    m.cycle = cycle;
    return fuzz_host_frame(host, HDC_CAN_ID_SYNC, data, hdc_can_sync_pack(data, &m, sizeof data));
}

hdc_can_frame fuzz_host_command(fuzz_host *host, uint8_t command)
{
    uint8_t data[8];
    struct hdc_can_drive_command_t m;
    (void)hdc_can_drive_command_init(&m);
    m.command = command;
    return fuzz_host_frame(host, HDC_CAN_ID_DRIVE_COMMAND, data,
                  hdc_can_drive_command_pack(data, &m, sizeof data));
}

hdc_can_frame fuzz_host_param(fuzz_host *host, uint8_t op, uint8_t param_id, float value)
{
    uint8_t data[8];
    struct hdc_can_param_request_t m;
    (void)hdc_can_param_request_init(&m);
    m.op = op;
    m.param_id = param_id;
    m.value = value;
    return fuzz_host_frame(host, HDC_CAN_ID_PARAM_REQUEST, data,
                  hdc_can_param_request_pack(data, &m, sizeof data));
}

hdc_can_frame fuzz_host_trace_read(fuzz_host *host, uint8_t op, uint16_t start, uint8_t count)
{
    uint8_t data[8];
    struct hdc_can_trace_read_t m;
    (void)hdc_can_trace_read_init(&m);
    m.op = op;
    m.start = start;
    m.count = count;
    return fuzz_host_frame(host, HDC_CAN_ID_TRACE_READ, data, hdc_can_trace_read_pack(data, &m, sizeof data));
}

hdc_can_frame fuzz_host_estop(fuzz_host *host, uint8_t reason)
{
    uint8_t data[8];
    struct hdc_can_emergency_stop_t m;
    (void)hdc_can_emergency_stop_init(&m);
    m.reason = reason;
    return fuzz_host_frame(host, HDC_CAN_ID_EMERGENCY_STOP, data,
                  hdc_can_emergency_stop_pack(data, &m, sizeof data));
}
