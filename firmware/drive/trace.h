/* The drive's trace buffer: an oscilloscope inside the drive.
 *
 * The console picks up to HDC_TRACE_CHANNELS signals (indices into the drive's signal vector,
 * protocol/trace.toml), a decimation, a trigger and a pre-trigger length; the drive calls
 * hdc_trace_sample() every joint tick with the whole signal vector, and the module records the
 * chosen channels into a fixed RAM buffer (HDC_TRACE_CAPACITY float32 values, shared by the
 * channels: capacity / channels samples each). Recording is a ring while waiting for the
 * trigger (it keeps the pre-trigger history), then runs until the buffer holds `length`
 * samples with the trigger at `pretrigger`. The console then reads it out in time order.
 *
 * Triggers: IMMEDIATE (on arm); RISING / FALLING (the source signal crosses `level`);
 * STEP (|x_k - x_{k-1}| > level on the source: a set-point step); FAULT (the drive's fault
 * flag goes true). Everything is validated; a bad setting is refused and changes nothing. */
#ifndef HDC_TRACE_H
#define HDC_TRACE_H

#include <stdbool.h>
#include <stdint.h>

enum { HDC_TRACE_CHANNELS = 4, HDC_TRACE_CAPACITY = 4096, HDC_TRACE_MAX_SIGNALS = 64 };

typedef enum {
    HDC_TRACE_IDLE = 0,      /* not armed; a finished or aborted capture stays readable */
    HDC_TRACE_WAITING = 1,   /* armed, recording pre-trigger history, trigger not seen yet */
    HDC_TRACE_RECORDING = 2, /* triggered, recording the post-trigger part */
    HDC_TRACE_DONE = 3       /* buffer complete: read it */
} hdc_trace_state;

typedef enum {
    HDC_TRACE_TRIG_IMMEDIATE = 0,
    HDC_TRACE_TRIG_RISING = 1,
    HDC_TRACE_TRIG_FALLING = 2,
    HDC_TRACE_TRIG_STEP = 3,
    HDC_TRACE_TRIG_FAULT = 4
} hdc_trace_trigger_mode;

typedef enum {
    HDC_TRACE_OK = 0,
    HDC_TRACE_E_ARG = 1,     /* NULL, or a value out of range (signal index, channel count, ...) */
    HDC_TRACE_E_BUSY = 2,    /* refused while a capture is armed or running: abort first */
    HDC_TRACE_E_NO_DATA = 3, /* read outside the recorded samples */
    HDC_TRACE_E_STALE = 4    /* drive.c: a request not newer than the last, or not granted */
} hdc_trace_result;

typedef struct {
    /* settings */
    uint8_t channels;                          /* 1..HDC_TRACE_CHANNELS */
    uint8_t signal[HDC_TRACE_CHANNELS];        /* signal index per channel */
    uint16_t decimation;                       /* record every n-th joint tick, 1..1000 */
    hdc_trace_trigger_mode mode;
    uint8_t source;                            /* signal index the trigger watches */
    float level;
    uint16_t pretrigger;                       /* samples before the trigger, < length */

    /* capture */
    hdc_trace_state state;
    uint16_t length;                           /* samples per channel: capacity / channels */
    uint16_t head;                             /* next sample slot (ring) */
    uint16_t recorded;                         /* samples in the buffer, <= length */
    uint16_t post_left;                        /* samples still to record after the trigger */
    uint16_t trigger_sample;                   /* time-ordered index of the trigger sample */
    uint16_t decim_count;
    float previous;                            /* source value at the last joint tick */
    bool have_previous;
    bool fault_previous;
    float buf[HDC_TRACE_CAPACITY];
} hdc_trace;

void hdc_trace_init(hdc_trace *tr);

/* Channels and decimation; refused (E_BUSY) while WAITING or RECORDING. */
hdc_trace_result hdc_trace_configure(hdc_trace *tr, uint8_t channels, const uint8_t signal[],
                                     uint16_t decimation);

/* Trigger and pre-trigger samples (< length), then arm: starts a capture (WAITING). */
hdc_trace_result hdc_trace_arm(hdc_trace *tr, hdc_trace_trigger_mode mode, uint8_t source,
                               float level, uint16_t pretrigger);

void hdc_trace_abort(hdc_trace *tr);

/* One joint tick: signals[0..n_signals) is the drive's signal vector; fault is the drive's
 * fault flag (for the FAULT trigger). */
void hdc_trace_sample(hdc_trace *tr, const float signals[], uint8_t n_signals, bool fault);

/* Value `index` of the capture in time order, channel-interleaved: sample index / channels,
 * channel index % channels; sample 0 is the oldest. Only while DONE or IDLE after a capture. */
hdc_trace_result hdc_trace_read(const hdc_trace *tr, uint16_t index, float *value);

/* Values readable now (recorded samples * channels; 0 while a capture runs). */
uint16_t hdc_trace_readable(const hdc_trace *tr);

#endif
