/* The drive's trace buffer (see trace.h for the interface).
 *
 * Decisions on the points trace.h leaves open, and why:
 *
 * - Defaults: hdc_trace_init() leaves a valid configuration (1 channel, signal 0,
 *   decimation 1), so arming right after init records something sensible instead of failing.
 * - Signal indices are validated against HDC_TRACE_MAX_SIGNALS at configure / arm time (the
 *   module does not know the drive's vector length then). At sample time a channel whose index
 *   is >= n_signals records NaN, and a trigger source >= n_signals reads as NaN (which never
 *   satisfies a comparison, so it cannot fire): a short vector never reads out of bounds and
 *   shows up on the console as a gap rather than as plausible-looking numbers.
 * - The level must be finite for every mode (even those that ignore it) and > 0 for STEP, where
 *   level 0 would fire on any noise. IMMEDIATE needs pretrigger 0; pretrigger < length always.
 * - Pre-trigger history is required: the trigger is not evaluated until `pretrigger` samples
 *   are in the ring. An edge during that fill is not remembered. So every finished capture has
 *   exactly `length` samples with the trigger sample at index `pretrigger`, the console's time
 *   axis never changes shape, and a capture never claims history it does not have.
 * - Edges are evaluated on every joint tick (previous = source at the last joint tick), not only
 *   on decimated ticks, so a short step or a spike between two recorded samples is not missed.
 *   A trigger between decimated ticks is latched (state RECORDING, no post-trigger sample yet)
 *   and the next sample on the decimation grid is the trigger sample: the grid stays uniform
 *   through the trigger, so sample i is (i - trigger_sample) * decimation ticks from it, with
 *   the event at most decimation - 1 ticks before the trigger sample.
 * - Edge triggers need a previous value: the first tick after arming only records it. So a
 *   signal already above a RISING level at arming does not fire, and FAULT is edge-only: a fault
 *   that is already standing when the capture starts does not fire (the capture would show no
 *   transition); the trigger waits for the flag to go false and then true again.
 * - NaN on the source never fires RISING / FALLING / STEP (comparisons with NaN are false).
 * - configure() discards the previous capture (its layout no longer matches the channels);
 *   arm() discards it too. A refused call (E_ARG, E_BUSY) changes nothing.
 * - read() while WAITING / RECORDING is refused with E_BUSY (a capture is running); outside the
 *   recorded values it is E_NO_DATA. An aborted capture stays readable, time-ordered: an abort
 *   while waiting leaves the ring history; trigger_sample is then `recorded` (past the end),
 *   meaning "no trigger sample in this capture".
 *
 * Buffer layout: slot s (0..length) holds one sample of every channel at buf[s * channels + c];
 * head is the next slot to write; the oldest of `recorded` samples is at head - recorded
 * (mod length). No allocation, no recursion, no globals: everything lives in *tr. */
#include "trace.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

enum { TRACE_DECIMATION_MAX = 1000 };

static bool is_capturing(const hdc_trace *tr)
{
    return (tr->state == HDC_TRACE_WAITING) || (tr->state == HDC_TRACE_RECORDING);
}

/* Forget the capture (not the settings). */
static void clear_capture(hdc_trace *tr)
{
    tr->head = 0;
    tr->recorded = 0;
    tr->post_left = 0;
    tr->trigger_sample = 0;
    tr->decim_count = 0;
    tr->previous = 0.0f;
    tr->have_previous = false;
    tr->fault_previous = false;
}

void hdc_trace_init(hdc_trace *tr)
{
    if (tr == NULL) {
        return;
    }
    (void)memset(tr, 0, sizeof(*tr));
    tr->channels = 1;
    tr->decimation = 1;
    tr->length = (uint16_t)HDC_TRACE_CAPACITY;
    tr->mode = HDC_TRACE_TRIG_IMMEDIATE;
    tr->state = HDC_TRACE_IDLE;
    clear_capture(tr);
}

hdc_trace_result hdc_trace_configure(hdc_trace *tr, uint8_t channels, const uint8_t signal[],
                                     uint16_t decimation)
{
    uint8_t c;

    if ((tr == NULL) || (signal == NULL)) {
        return HDC_TRACE_E_ARG;
    }
    if (is_capturing(tr)) {
        return HDC_TRACE_E_BUSY;
    }
    if ((channels < 1u) || (channels > (uint8_t)HDC_TRACE_CHANNELS)) {
        return HDC_TRACE_E_ARG;
    }
    if ((decimation < 1u) || (decimation > (uint16_t)TRACE_DECIMATION_MAX)) {
        return HDC_TRACE_E_ARG;
    }
    /* validate everything before writing anything: a refused call changes nothing */
    for (c = 0; c < channels; ++c) {
        if (signal[c] >= (uint8_t)HDC_TRACE_MAX_SIGNALS) {
            return HDC_TRACE_E_ARG;
        }
    }
    for (c = 0; c < (uint8_t)HDC_TRACE_CHANNELS; ++c) {
        tr->signal[c] = (c < channels) ? signal[c] : 0u;
    }
    tr->channels = channels;
    tr->decimation = decimation;
    tr->length = (uint16_t)(HDC_TRACE_CAPACITY / channels);
    tr->state = HDC_TRACE_IDLE;
    clear_capture(tr);
    return HDC_TRACE_OK;
}

hdc_trace_result hdc_trace_arm(hdc_trace *tr, hdc_trace_trigger_mode mode, uint8_t source,
                               float level, uint16_t pretrigger)
{
    if (tr == NULL) {
        return HDC_TRACE_E_ARG;
    }
    if (is_capturing(tr)) {
        return HDC_TRACE_E_BUSY;
    }
    /* the switch (not a range compare) also refuses an out-of-range value cast to the enum */
    switch (mode) {
    case HDC_TRACE_TRIG_IMMEDIATE:
        if (pretrigger != 0u) {
            return HDC_TRACE_E_ARG;   /* there is no history at the moment of arming */
        }
        break;
    case HDC_TRACE_TRIG_RISING:
    case HDC_TRACE_TRIG_FALLING:
    case HDC_TRACE_TRIG_FAULT:
        break;
    case HDC_TRACE_TRIG_STEP:
        if (!(level > 0.0f)) {
            return HDC_TRACE_E_ARG;   /* also refuses NaN */
        }
        break;
    default:
        return HDC_TRACE_E_ARG;
    }
    if (!isfinite(level) || (source >= (uint8_t)HDC_TRACE_MAX_SIGNALS) ||
        (pretrigger >= tr->length)) {
        return HDC_TRACE_E_ARG;
    }

    tr->mode = mode;
    tr->source = source;
    tr->level = level;
    tr->pretrigger = pretrigger;
    clear_capture(tr);
    if (mode == HDC_TRACE_TRIG_IMMEDIATE) {
        /* triggered at arming: the first sample on the grid (the next tick) is the trigger */
        tr->state = HDC_TRACE_RECORDING;
        tr->post_left = tr->length;
    } else {
        tr->state = HDC_TRACE_WAITING;
    }
    return HDC_TRACE_OK;
}

void hdc_trace_abort(hdc_trace *tr)
{
    if (tr == NULL) {
        return;
    }
    if ((tr->state == HDC_TRACE_WAITING) ||
        ((tr->state == HDC_TRACE_RECORDING) &&
         (tr->post_left == (uint16_t)(tr->length - tr->pretrigger)))) {
        /* no trigger sample recorded (waiting, or triggered between decimated ticks) */
        tr->trigger_sample = tr->recorded;
    }
    tr->state = HDC_TRACE_IDLE;
    tr->post_left = 0;
}

/* Did the trigger condition occur between the last joint tick and this one? */
static bool trigger_fires(const hdc_trace *tr, float x, bool fault)
{
    const float p = tr->previous;
    const float level = tr->level;

    switch (tr->mode) {
    case HDC_TRACE_TRIG_RISING:
        return (p < level) && (level <= x);
    case HDC_TRACE_TRIG_FALLING:
        return (p > level) && (level >= x);
    case HDC_TRACE_TRIG_STEP:
        return fabsf(x - p) > level;
    case HDC_TRACE_TRIG_FAULT:
        return fault && !tr->fault_previous;
    case HDC_TRACE_TRIG_IMMEDIATE:
    default:
        return false;   /* IMMEDIATE is handled at arming */
    }
}

/* Write one sample of every channel into slot head; the ring drops the oldest when full. */
static void record_sample(hdc_trace *tr, const float signals[], uint8_t n_signals)
{
    const uint16_t base = (uint16_t)(tr->head * tr->channels);
    uint8_t c;

    for (c = 0; c < tr->channels; ++c) {
        const uint8_t s = tr->signal[c];
        tr->buf[base + c] = (s < n_signals) ? signals[s] : NAN;
    }
    tr->head = (uint16_t)((tr->head + 1u) % tr->length);
    if (tr->recorded < tr->length) {
        tr->recorded++;
    } else if ((tr->state == HDC_TRACE_RECORDING) &&
               (tr->post_left < (uint16_t)(tr->length - tr->pretrigger))) {
        /* the oldest sample fell out: the trigger sample moved one place towards the start.
         * (It never falls out itself: at most length - pretrigger - 1 samples follow it.) */
        tr->trigger_sample--;
    } else {
        /* the ring is full and no trigger sample is recorded yet: nothing to move */
    }
}

void hdc_trace_sample(hdc_trace *tr, const float signals[], uint8_t n_signals, bool fault)
{
    float x;
    bool on_grid;
    uint8_t n = n_signals;

    if ((tr == NULL) || !is_capturing(tr)) {
        return;
    }
    if (signals == NULL) {
        n = 0;   /* every channel reads NaN rather than dereferencing NULL */
    }
    x = (tr->source < n) ? signals[tr->source] : NAN;

    /* Trigger: every joint tick, once the pre-trigger history exists. */
    if ((tr->state == HDC_TRACE_WAITING) && tr->have_previous && (tr->recorded >= tr->pretrigger) &&
        trigger_fires(tr, x, fault)) {
        tr->state = HDC_TRACE_RECORDING;
        tr->post_left = (uint16_t)(tr->length - tr->pretrigger);
    }
    tr->previous = x;
    tr->have_previous = true;
    tr->fault_previous = fault;

    /* Recording: only on the decimation grid, which runs uninterrupted from arming. */
    on_grid = (tr->decim_count == 0u);
    tr->decim_count = (uint16_t)((tr->decim_count + 1u) % tr->decimation);
    if (!on_grid) {
        return;
    }
    if (tr->state == HDC_TRACE_WAITING) {
        record_sample(tr, signals, n);
        return;
    }
    /* RECORDING */
    record_sample(tr, signals, n);
    if (tr->post_left == (uint16_t)(tr->length - tr->pretrigger)) {
        tr->trigger_sample = (uint16_t)(tr->recorded - 1u);   /* this one is the trigger */
    }
    tr->post_left--;
    if (tr->post_left == 0u) {
        tr->state = HDC_TRACE_DONE;
    }
}

hdc_trace_result hdc_trace_read(const hdc_trace *tr, uint16_t index, float *value)
{
    uint16_t sample;
    uint16_t slot;
    uint8_t channel;

    if ((tr == NULL) || (value == NULL)) {
        return HDC_TRACE_E_ARG;
    }
    if (is_capturing(tr)) {
        return HDC_TRACE_E_BUSY;   /* the ring moves under a reader while capturing */
    }
    if ((uint32_t)index >= ((uint32_t)tr->recorded * tr->channels)) {
        return HDC_TRACE_E_NO_DATA;
    }
    sample = (uint16_t)(index / tr->channels);
    channel = (uint8_t)(index % tr->channels);
    /* oldest slot is head - recorded (mod length) */
    slot = (uint16_t)(((uint32_t)tr->head + tr->length - tr->recorded + sample) % tr->length);
    *value = tr->buf[((uint32_t)slot * tr->channels) + channel];
    return HDC_TRACE_OK;
}

uint16_t hdc_trace_readable(const hdc_trace *tr)
{
    if ((tr == NULL) || is_capturing(tr)) {
        return 0;
    }
    return (uint16_t)(tr->recorded * tr->channels);
}
