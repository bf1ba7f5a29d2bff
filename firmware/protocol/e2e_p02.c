/* AUTOSAR E2E profile 2 (see e2e_p02.h). */
#include "e2e_p02.h"

enum {
    CRC8H2F_POLY = 0x2F, /* x^8 + x^5 + x^3 + x^2 + x + 1 */
    CRC8H2F_INIT = 0xFF,
    CRC8H2F_XOR = 0xFF,
    COUNTER_MASK = 0x0F
};

static uint32_t saturating_add(uint32_t a, uint32_t b)
{
    return (a > (UINT32_MAX - b)) ? UINT32_MAX : (a + b);
}

/* A cycle-bound stream's window: a carried cycle fits the frame after the header and may be
 * up to HDC_E2E_P02_MAX_CYCLE_LATE behind; a counter names at most 16 cycles. Not cycle-bound:
 * no window. */
static bool cycle_config_valid(const hdc_e2e_p02_config_t *config)
{
    if (config->cycle_bound == 0u) {
        return (config->cycle_ahead == 0u) && (config->cycle_late == 0u) &&
               (config->cycle_stamp_byte == 0u);
    }
    if ((config->cycle_bound != 1u) || (config->sequence_bits != 0u) ||
        (config->cycle_ahead > (uint8_t)HDC_E2E_P02_MAX_CYCLE_AHEAD)) {
        return false;
    }
    if (config->cycle_stamp_byte == 0u) {
        return ((uint32_t)config->cycle_late + (uint32_t)config->cycle_ahead) <
               (uint32_t)HDC_E2E_P02_COUNTER_RANGE;
    }
    return (config->cycle_stamp_byte >= 2u) &&
           (((uint32_t)config->cycle_stamp_byte + 2u) <= (uint32_t)config->length) &&
           (config->cycle_late <= (uint16_t)HDC_E2E_P02_MAX_CYCLE_LATE);
}

static bool config_valid(const hdc_e2e_p02_config_t *config)
{
    /* a request window must stay below half the wire's number space (2^(bits + 4)): else an
     * older frame and a newer one could carry the same wire number */
    return (config != NULL) && (config->length >= (uint8_t)HDC_E2E_P02_MIN_LENGTH) &&
           (config->length <= (uint8_t)HDC_E2E_P02_MAX_LENGTH) &&
           (config->max_delta_counter >= 1u) &&
           (config->max_delta_counter <= (uint8_t)HDC_E2E_P02_MAX_DELTA_LIMIT) &&
           (config->sequence_bits <= (uint8_t)HDC_E2E_P02_MAX_SEQUENCE_BITS) &&
           ((config->sequence_bits == 0u) ||
            ((config->max_delta_sequence >= 1u) &&
             ((uint32_t)config->max_delta_sequence < (1UL << (config->sequence_bits + 3u))))) &&
           cycle_config_valid(config);
}

/* The profile-2 CRC with a data ID XOR: 0 is the standard CRC; a request stream's epoch
 * (the low byte) otherwise. length and config are checked by the callers. */
static uint8_t crc_with(const hdc_e2e_p02_config_t *config, const uint8_t *frame, size_t length,
                        uint8_t id_xor)
{
    const uint8_t data_id = (uint8_t)(config->data_id_list[frame[1] & COUNTER_MASK] ^ id_xor);
    const uint8_t c = hdc_e2e_crc8h2f(&frame[1], length - 1u, 0u, true);
    return hdc_e2e_crc8h2f(&data_id, 1u, c, false);
}

uint8_t hdc_e2e_crc8h2f(const uint8_t *data, size_t length, uint8_t start_value,
                        bool is_first_call)
{
    /* Bitwise rather than a 256-byte table: at most 9 bytes per frame and a few frames
     * per millisecond, so the few microseconds saved are not worth a table to verify. */
    uint8_t crc = is_first_call ? CRC8H2F_INIT : (uint8_t)(start_value ^ CRC8H2F_XOR);
    const size_t n = (data == NULL) ? 0u : length;
    size_t i;
    for (i = 0u; i < n; ++i) {
        unsigned bit;
        crc ^= data[i];
        for (bit = 0u; bit < 8u; ++bit) {
            crc = ((crc & 0x80u) != 0u) ? (uint8_t)((uint8_t)(crc << 1) ^ CRC8H2F_POLY)
                                        : (uint8_t)(crc << 1);
        }
    }
    return (uint8_t)(crc ^ CRC8H2F_XOR);
}

hdc_e2e_status_t hdc_e2e_p02_compute_crc(const hdc_e2e_p02_config_t *config,
                                         const uint8_t *frame, size_t length, uint8_t *crc)
{
    if (!config_valid(config) || (frame == NULL) || (crc == NULL)) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    if (length != config->length) {
        return HDC_E2E_BAD_LENGTH;
    }
    /* Profile 2 order: the data bytes after the CRC first, the data ID last (the index is
     * masked to 0..15, so it is always inside data_id_list). */
    *crc = crc_with(config, frame, length, 0u);
    return HDC_E2E_OK;
}

hdc_e2e_status_t hdc_e2e_p02_tx_init(hdc_e2e_p02_tx_state_t *state)
{
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    state->counter = 0u;
    return HDC_E2E_OK;
}

hdc_e2e_status_t hdc_e2e_p02_protect(const hdc_e2e_p02_config_t *config,
                                     hdc_e2e_p02_tx_state_t *state, uint8_t *frame,
                                     size_t length)
{
    uint8_t crc = 0u;
    uint8_t old_byte1;
    hdc_e2e_status_t status;
    if ((state == NULL) || (frame == NULL) || !config_valid(config) ||
        (config->cycle_bound != 0u)) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    if (length != config->length) {
        return HDC_E2E_BAD_LENGTH;
    }
    old_byte1 = frame[1];
    frame[1] = (uint8_t)((frame[1] & (uint8_t)~(uint8_t)COUNTER_MASK) |
                         (state->counter & COUNTER_MASK));
    status = hdc_e2e_p02_compute_crc(config, frame, length, &crc);
    if (status != HDC_E2E_OK) {
        /* Cannot happen after the checks above; kept so a future check cannot leave a
         * half-protected frame behind. */
        frame[1] = old_byte1;
        return status;
    }
    frame[0] = crc;
    state->counter = (uint8_t)((state->counter + 1u) & COUNTER_MASK);
    return HDC_E2E_OK;
}

hdc_e2e_status_t hdc_e2e_p02_rx_init(hdc_e2e_p02_rx_state_t *state)
{
    size_t i;
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    state->last_counter = 0u;
    state->last_request = 0u;
    state->synced = false;
    state->last_status = HDC_E2E_NO_NEW_DATA;
    state->error_count = 0u;
    state->lost_count = 0u;
    for (i = 0u; i < (size_t)HDC_E2E_STATUS_COUNT; ++i) {
        state->status_count[i] = 0u;
    }
    return HDC_E2E_OK;
}

static bool status_is_error(hdc_e2e_status_t status)
{
    return (status == HDC_E2E_WRONG_CRC) || (status == HDC_E2E_REPEATED) ||
           (status == HDC_E2E_WRONG_SEQUENCE) || (status == HDC_E2E_BAD_LENGTH) ||
           (status == HDC_E2E_BAD_ARGUMENT);
}

static hdc_e2e_status_t record(hdc_e2e_p02_rx_state_t *state, hdc_e2e_status_t status)
{
    /* The enum is a closed set, but the index is still checked: the state may come
     * from memory that was corrupted or never initialised. */
    if ((unsigned)status < (unsigned)HDC_E2E_STATUS_COUNT) {
        state->status_count[status] = saturating_add(state->status_count[status], 1u);
    }
    if (status_is_error(status)) {
        state->error_count = saturating_add(state->error_count, 1u);
    }
    state->last_status = status;
    return status;
}

static hdc_e2e_status_t sequence_status(const hdc_e2e_p02_config_t *config,
                                        hdc_e2e_p02_rx_state_t *state, uint8_t counter)
{
    /* Counter step modulo 16: 0 = the same frame again, 1 = the next one. */
    uint8_t delta = (uint8_t)((uint8_t)(counter - state->last_counter) & COUNTER_MASK);
    if (!state->synced) {
        state->synced = true;
        state->last_counter = counter;
        return HDC_E2E_INITIAL;
    }
    if (delta == 0u) {
        return HDC_E2E_REPEATED;
    }
    /* Every other outcome moves the reference: a frame in range is accepted, and a
     * frame too far ahead re-anchors the stream so one burst of losses costs one
     * rejected frame, not all the following ones. */
    state->last_counter = counter;
    if (delta == 1u) {
        return HDC_E2E_OK;
    }
    if (delta <= config->max_delta_counter) {
        state->lost_count = saturating_add(state->lost_count, (uint32_t)delta - 1u);
        return HDC_E2E_OK_SOME_LOST;
    }
    return HDC_E2E_WRONG_SEQUENCE;
}

hdc_e2e_status_t hdc_e2e_p02_check(const hdc_e2e_p02_config_t *config,
                                   hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                   size_t length)
{
    uint8_t crc = 0u;
    hdc_e2e_status_t status;
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    if ((frame == NULL) || !config_valid(config) || (config->cycle_bound != 0u)) {
        return record(state, HDC_E2E_BAD_ARGUMENT);
    }
    status = hdc_e2e_p02_compute_crc(config, frame, length, &crc);
    if (status != HDC_E2E_OK) {
        return record(state, status);
    }
    if (crc != frame[0]) {
        return record(state, HDC_E2E_WRONG_CRC);
    }
    return record(state, sequence_status(config, state, (uint8_t)(frame[1] & COUNTER_MASK)));
}

enum { NUMBER_MASK = (1UL << (uint32_t)HDC_E2E_P02_REQUEST_NUMBER_BITS) - 1UL };

/* The data ID XOR of a full request number: the low byte of its epoch. */
static uint8_t epoch_xor(const hdc_e2e_p02_config_t *config, uint32_t number)
{
    return (uint8_t)(((number & (uint32_t)NUMBER_MASK) >> (config->sequence_bits + 4u)) & 0xFFu);
}

static void take_request(hdc_e2e_p02_rx_state_t *state, uint32_t number)
{
    state->last_request = number & (uint32_t)NUMBER_MASK;
    state->last_counter = (uint8_t)(number & COUNTER_MASK);
}

static hdc_e2e_status_t request_status(const hdc_e2e_p02_config_t *config,
                                       hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                       size_t length, uint32_t wire)
{
    /* sequence_bits <= 16 (config_valid): the wire's part has at most 20 bits */
    const uint32_t span = 1UL << (config->sequence_bits + 4u);
    const uint32_t delta = (wire - state->last_request) & (span - 1u);
    const uint32_t ahead = (state->last_request + delta) & (uint32_t)NUMBER_MASK;
    const uint32_t behind = (ahead - span) & (uint32_t)NUMBER_MASK;
    if (!state->synced) {
        if (crc_with(config, frame, length, 0u) != frame[0]) {
            return HDC_E2E_WRONG_CRC;
        }
        state->synced = true;
        take_request(state, wire);
        return HDC_E2E_INITIAL;
    }
    if (crc_with(config, frame, length, epoch_xor(config, ahead)) != frame[0]) {
        /* not of the epoch it would be new in: a frame from an earlier wrap, or from a host
         * at epoch 0 that has not learnt the drive's number, is good but stale */
        return ((crc_with(config, frame, length, epoch_xor(config, behind)) == frame[0]) ||
                (crc_with(config, frame, length, 0u) == frame[0]))
                   ? HDC_E2E_WRONG_SEQUENCE
                   : HDC_E2E_WRONG_CRC;
    }
    if (delta == 0u) {
        return HDC_E2E_REPEATED;
    }
    if (delta > config->max_delta_sequence) {
        return HDC_E2E_WRONG_SEQUENCE; /* older, or too far ahead: the reference stays */
    }
    take_request(state, ahead);
    if (delta == 1u) {
        return HDC_E2E_OK;
    }
    state->lost_count = saturating_add(state->lost_count, delta - 1u);
    return HDC_E2E_OK_SOME_LOST;
}

hdc_e2e_status_t hdc_e2e_p02_check_request(const hdc_e2e_p02_config_t *config,
                                           hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                           size_t length, uint32_t sequence)
{
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    if ((frame == NULL) || !config_valid(config) || (config->sequence_bits == 0u) ||
        (sequence >> config->sequence_bits) != 0u) {
        return record(state, HDC_E2E_BAD_ARGUMENT);
    }
    if (length != config->length) {
        return record(state, HDC_E2E_BAD_LENGTH);
    }
    return record(state, request_status(config, state, frame, length,
                                        (sequence << 4) | (uint32_t)(frame[1] & COUNTER_MASK)));
}

/* ---- cycle-bound streams ---------------------------------------------------------------- */

enum { CYCLE_MOD = HDC_E2E_P02_CYCLE_MODULUS, CYCLE_HALF = HDC_E2E_P02_CYCLE_MODULUS / 2 };

uint8_t hdc_e2e_p02_cycle_fold(uint32_t cycle)
{
    return (uint8_t)((cycle >> 4) % (uint32_t)HDC_E2E_P02_CYCLE_EPOCHS);
}

/* cycle + delta on the count (cycle < CYCLE_MOD, delta within +-CYCLE_MOD) */
static uint32_t cycle_add(uint32_t cycle, int32_t delta)
{
    const int32_t sum = ((int32_t)cycle + delta) + (int32_t)CYCLE_MOD;
    const int32_t wrapped = sum % (int32_t)CYCLE_MOD;
    return (uint32_t)wrapped;
}

/* cycle - reference on the count, in (-30000, 30000]; both < CYCLE_MOD */
static int32_t cycle_offset(uint32_t cycle, uint32_t reference)
{
    const uint32_t ahead = ((cycle + (uint32_t)CYCLE_MOD) - reference) % (uint32_t)CYCLE_MOD;
    const int32_t d = (int32_t)ahead;
    return (d > (int32_t)CYCLE_HALF) ? (d - (int32_t)CYCLE_MOD) : d;
}

static bool cycle_crc_holds(const hdc_e2e_p02_config_t *config, const uint8_t *frame,
                            size_t length, uint32_t cycle)
{
    return crc_with(config, frame, length, hdc_e2e_p02_cycle_fold(cycle)) == frame[0];
}

hdc_e2e_status_t hdc_e2e_p02_protect_cycle(const hdc_e2e_p02_config_t *config, uint8_t *frame,
                                           size_t length, uint32_t cycle)
{
    if ((frame == NULL) || !config_valid(config) || (config->cycle_bound == 0u) ||
        (cycle >= (uint32_t)CYCLE_MOD)) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    if (length != config->length) {
        return HDC_E2E_BAD_LENGTH;
    }
    frame[1] = (uint8_t)((uint32_t)frame[1] & ~(uint32_t)COUNTER_MASK) |
               (uint8_t)(cycle & (uint32_t)COUNTER_MASK);
    if (config->cycle_stamp_byte != 0u) {
        frame[config->cycle_stamp_byte] = (uint8_t)(cycle & 0xFFu);
        frame[config->cycle_stamp_byte + 1u] = (uint8_t)(cycle >> 8);
    }
    frame[0] = crc_with(config, frame, length, hdc_e2e_p02_cycle_fold(cycle));
    return HDC_E2E_OK;
}

/* The frame's cycle n and its offset from the receiver's r, or the status that refuses it. */
static hdc_e2e_status_t frame_cycle(const hdc_e2e_p02_config_t *config, const uint8_t *frame,
                                    size_t length, uint32_t r, uint32_t *n, int32_t *offset)
{
    const uint32_t counter = (uint32_t)(frame[1] & COUNTER_MASK);
    const int32_t ahead = (int32_t)config->cycle_ahead;
    const int32_t late = (int32_t)config->cycle_late;
    if (config->cycle_stamp_byte != 0u) {
        const uint32_t stamp = (uint32_t)frame[config->cycle_stamp_byte] |
                               ((uint32_t)frame[config->cycle_stamp_byte + 1u] << 8);
        if ((stamp >= (uint32_t)CYCLE_MOD) || ((stamp & COUNTER_MASK) != counter) ||
            !cycle_crc_holds(config, frame, length, stamp)) {
            return HDC_E2E_WRONG_CRC;
        }
        *n = stamp;
        *offset = cycle_offset(stamp, r);
        return ((*offset > ahead) || (*offset < -late)) ? HDC_E2E_WRONG_SEQUENCE : HDC_E2E_OK;
    }
    {
        /* the one cycle in base .. base + 15 with this counter value */
        const uint32_t base = cycle_add(r, -late);
        const uint32_t step = (counter - base) & COUNTER_MASK;
        const uint32_t cand = cycle_add(base, (int32_t)step);
        const bool in_window = step <= ((uint32_t)late + (uint32_t)ahead);
        if (!in_window || !cycle_crc_holds(config, frame, length, cand)) {
            return (cycle_crc_holds(config, frame, length, cycle_add(cand, -16)) ||
                    (!in_window && cycle_crc_holds(config, frame, length, cand)))
                       ? HDC_E2E_WRONG_SEQUENCE
                       : HDC_E2E_WRONG_CRC;
        }
        *n = cand;
        *offset = (int32_t)step - late;
        return HDC_E2E_OK;
    }
}

static hdc_e2e_status_t cycle_status(const hdc_e2e_p02_config_t *config,
                                     hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                     size_t length, uint32_t r)
{
    uint32_t n = 0u;
    int32_t offset = 0;
    hdc_e2e_status_t status = frame_cycle(config, frame, length, r, &n, &offset);
    if (status != HDC_E2E_OK) {
        return status;
    }
    if (state->synced) {
        /* a last cycle beyond the window ahead was accepted before the count moved on by half
         * its wrap (or went back): every frame in the window is newer */
        const int32_t last = cycle_offset(state->last_request, r);
        if ((last <= (int32_t)config->cycle_ahead) && (offset <= last)) {
            return (offset == last) ? HDC_E2E_REPEATED : HDC_E2E_WRONG_SEQUENCE;
        }
    } else {
        state->synced = true;
        status = HDC_E2E_INITIAL;
    }
    state->last_request = n;
    state->last_counter = (uint8_t)(n & COUNTER_MASK);
    return status;
}

hdc_e2e_status_t hdc_e2e_p02_check_cycle(const hdc_e2e_p02_config_t *config,
                                         hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                         size_t length, uint32_t cycle)
{
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    if ((frame == NULL) || !config_valid(config) || (config->cycle_bound == 0u) ||
        (cycle >= (uint32_t)CYCLE_MOD)) {
        return record(state, HDC_E2E_BAD_ARGUMENT);
    }
    if (length != config->length) {
        return record(state, HDC_E2E_BAD_LENGTH);
    }
    return record(state, cycle_status(config, state, frame, length, cycle));
}

hdc_e2e_status_t hdc_e2e_p02_check_no_new_data(hdc_e2e_p02_rx_state_t *state)
{
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    return record(state, HDC_E2E_NO_NEW_DATA);
}

bool hdc_e2e_status_usable(hdc_e2e_status_t status)
{
    return (status == HDC_E2E_OK) || (status == HDC_E2E_OK_SOME_LOST) ||
           (status == HDC_E2E_INITIAL);
}

hdc_e2e_status_t hdc_e2e_sm_init(hdc_e2e_sm_check_state_t *state)
{
    size_t i;
    if (state == NULL) {
        return HDC_E2E_BAD_ARGUMENT;
    }
    state->state = HDC_E2E_SM_NODATA;
    for (i = 0u; i < (size_t)HDC_E2E_SM_MAX_WINDOW; ++i) {
        state->window[i] = 0u;
    }
    state->top = 0u;
    state->ok_count = 0u;
    state->error_count = 0u;
    return HDC_E2E_OK;
}

enum { SM_NEITHER = 0, SM_OK = 1, SM_ERROR = 2 };

static uint8_t sm_class(hdc_e2e_status_t status)
{
    if (hdc_e2e_status_usable(status)) {
        return (uint8_t)SM_OK; /* INITIAL included: the drive uses that frame */
    }
    if ((status == HDC_E2E_WRONG_CRC) || (status == HDC_E2E_BAD_LENGTH) ||
        (status == HDC_E2E_BAD_ARGUMENT)) {
        return (uint8_t)SM_ERROR;
    }
    return (uint8_t)SM_NEITHER;
}

static bool sm_config_valid(const hdc_e2e_sm_config_t *config)
{
    return (config != NULL) && (config->window_size >= 1u) &&
           (config->window_size <= (uint8_t)HDC_E2E_SM_MAX_WINDOW);
}

hdc_e2e_sm_state_t hdc_e2e_sm_check(const hdc_e2e_sm_config_t *config,
                                    hdc_e2e_sm_check_state_t *state, hdc_e2e_status_t status)
{
    uint8_t cls;
    if ((state == NULL) || !sm_config_valid(config) || (state->top >= config->window_size) ||
        ((unsigned)state->state > (unsigned)HDC_E2E_SM_INVALID)) {
        return HDC_E2E_SM_DEINIT;
    }
    if (state->state == HDC_E2E_SM_NODATA) {
        if (status == HDC_E2E_NO_NEW_DATA) {
            return state->state;
        }
        state->state = HDC_E2E_SM_INIT;
    }
    /* the window: the oldest result leaves, this one enters */
    cls = state->window[state->top];
    if ((cls == (uint8_t)SM_OK) && (state->ok_count > 0u)) {
        state->ok_count--;
    } else if ((cls == (uint8_t)SM_ERROR) && (state->error_count > 0u)) {
        state->error_count--;
    } else {
        /* an empty or neutral slot */
    }
    cls = sm_class(status);
    state->window[state->top] = cls;
    if (cls == (uint8_t)SM_OK) {
        state->ok_count++;
    } else if (cls == (uint8_t)SM_ERROR) {
        state->error_count++;
    } else {
        /* counted as neither */
    }
    state->top = (uint8_t)((state->top + 1u) % config->window_size);
    switch (state->state) {
    case HDC_E2E_SM_INIT:
        if ((state->error_count <= config->max_error_init) &&
            (state->ok_count >= config->min_ok_init)) {
            state->state = HDC_E2E_SM_VALID;
        } else if (state->error_count > config->max_error_init) {
            state->state = HDC_E2E_SM_INVALID;
        } else {
            /* still collecting */
        }
        break;
    case HDC_E2E_SM_VALID:
        if ((state->error_count > config->max_error_valid) ||
            (state->ok_count < config->min_ok_valid)) {
            state->state = HDC_E2E_SM_INVALID;
        }
        break;
    default: /* INVALID */
        if ((state->error_count <= config->max_error_invalid) &&
            (state->ok_count >= config->min_ok_invalid)) {
            state->state = HDC_E2E_SM_VALID;
        }
        break;
    }
    return state->state;
}
