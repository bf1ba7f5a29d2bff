/* The other end of the drive's bus in a fuzz run: the host, the plant and the cycle master,
 * sending frames the way a correct peer does (generated pack functions, E2E profile 2 with a
 * counter per stream and, on the request streams, a request number newer than the last).
 *
 * The harnesses mix these frames with raw fuzz bytes: a correct peer is what takes the drive
 * into ARMED and RUNNING (a random frame passes its CRC-8 once in 256 and its counter check
 * rarely), and the raw and replayed frames are what the drive must survive there. */
#ifndef HDC_FUZZ_HOST_SIDE_H
#define HDC_FUZZ_HOST_SIDE_H

#include <stdbool.h>
#include <stdint.h>

#include "drive.h"

enum {
    FUZZ_HOST_HISTORY = 8,     /* frames kept for replays */
    FUZZ_HOST_START_CYCLE = 7  /* first SYNC cycle: a task cycle (10) soon after */
};

typedef struct {
    hdc_e2e_p02_tx_state_t tx[HDC_RX_COUNT]; /* the counter of each stream the drive receives */
    uint32_t number[HDC_RX_COUNT];            /* request streams: the next request number */
    uint16_t cycle;                           /* the next SYNC cycle */
    uint16_t frame_cycle;                     /* the joint cycle of the cycle-bound frames
                                                 (measurements, set-point) sent now */
    int32_t position[2];                      /* the plant's joint measurement, raw wire units */
    int32_t velocity[2];
    int32_t force[2];
    uint8_t force_axes;                       /* TASK_SETPOINT */
    int16_t f_d;
    int16_t v_d;
    hdc_can_frame sent[FUZZ_HOST_HISTORY];    /* the last frames sent, for replays */
    unsigned sent_count;
} fuzz_host;

/* The drive's receive stream of a frame ID, or -1 for an ID the drive does not receive. */
int fuzz_stream_of(uint32_t id);

/* A peer at the start of the paper's task (the tip on the surface, 10 N contact force). */
void fuzz_host_init(fuzz_host *host);

/* E2E protection of f (f->id, f->dlc and the payload set) as this peer sends it: the
 * stream's next counter; on a request stream the next request number in the frame's
 * `sequence` signal and its epoch in the CRC; on a cycle-bound stream frame_cycle
 * (hdc_e2e_p02_protect_cycle). A frame whose DLC is not its message's length is left as it
 * is (the drive must refuse it). */
void fuzz_host_protect(fuzz_host *host, hdc_can_frame *f);

/* Frames skipped on a stream (lost on the bus): the next one carries a counter, or request
 * number, n further on. (A cycle-bound stream's counter is its cycle: nothing to skip.) */
void fuzz_host_skip(fuzz_host *host, int stream, uint32_t n);

/* Remembers f for replays; the oldest frame is forgotten. */
void fuzz_host_remember(fuzz_host *host, const hdc_can_frame *f);

/* A frame packed by a generated *_pack() (pack_result: its return, the length or < 0) and
 * protected; a frame of DLC 0 if packing failed. */
hdc_can_frame fuzz_host_frame(fuzz_host *host, uint32_t id, const uint8_t *data, int pack_result);

/* Protected frames with the given content. */
hdc_can_frame fuzz_host_joint(fuzz_host *host, unsigned joint);
hdc_can_frame fuzz_host_force(fuzz_host *host);
hdc_can_frame fuzz_host_setpoint(fuzz_host *host);
hdc_can_frame fuzz_host_sync(fuzz_host *host, uint16_t cycle);
hdc_can_frame fuzz_host_command(fuzz_host *host, uint8_t command);
hdc_can_frame fuzz_host_param(fuzz_host *host, uint8_t op, uint8_t param_id, float value);
hdc_can_frame fuzz_host_trace_read(fuzz_host *host, uint8_t op, uint16_t start, uint8_t count);
hdc_can_frame fuzz_host_estop(fuzz_host *host, uint8_t reason);

#endif
