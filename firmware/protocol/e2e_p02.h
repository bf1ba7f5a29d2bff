/* AUTOSAR E2E profile 2 for classic CAN frames: CRC-8 (poly 0x2F) in byte 0, 4-bit alive
 * counter in the low nibble of byte 1, data ID taken from a 16-entry list indexed by the
 * counter (so a frame is bound both to its message and to its place in the sequence).
 * Two extensions hold more freshness than 4 bits: request streams (a request number, its
 * epoch XORed into the data ID) and cycle-bound streams (the frame's joint cycle n: the
 * counter is n mod 16, the data ID is XORed with n's epoch; hdc_e2e_p02_check_cycle).
 *
 * Pure functions over caller-owned state: no globals, no allocation, no recursion. Every
 * pointer and length is checked; a bad argument gives a status, never a crash.
 *
 * This header is also cffi's declaration of the API (see firmware/ports/cffi/hdc_api.h), so
 * it holds declarations only and its constants are enums, not macros. */
#ifndef HDC_E2E_P02_H
#define HDC_E2E_P02_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

enum {
    /* Number of counter values, and so entries of a data ID list. */
    HDC_E2E_P02_COUNTER_RANGE = 16,
    /* Smallest protected frame: CRC byte plus counter byte. */
    HDC_E2E_P02_MIN_LENGTH = 2,
    /* Largest protected frame: a classic CAN payload. */
    HDC_E2E_P02_MAX_LENGTH = 8,
    /* Largest counter step that can still be told from a repetition. */
    HDC_E2E_P02_MAX_DELTA_LIMIT = 15,
    /* Widest payload sequence of a request stream: the wire's part of the request number
     * (sequence * 16 + counter) must be shorter than the full number. */
    HDC_E2E_P02_MAX_SEQUENCE_BITS = 16,
    /* The full request number both ends keep, counted modulo 2^24 (exact in a float, so the
     * parameter service can report it); its bits above the wire's are the epoch. */
    HDC_E2E_P02_REQUEST_NUMBER_BITS = 24,
    /* Longest status window of the state machine. */
    HDC_E2E_SM_MAX_WINDOW = 16,
    /* Cycle-bound streams: the joint cycle counts modulo the SYNC count's 60000; its epoch
     * n / 16 (0 .. 3749) goes into the data ID modulo 250, a divisor of 3750, so the fold
     * repeats every 4000 cycles, across the count's wrap too (cycles 0..15: plain profile 2). */
    HDC_E2E_P02_CYCLE_MODULUS = 60000,
    HDC_E2E_P02_CYCLE_EPOCHS = 250,
    /* Widest window behind the receiver's cycle of a stream that carries its cycle in the
     * frame; without it, behind + ahead <= 15 (the counter names 16 cycles). */
    HDC_E2E_P02_MAX_CYCLE_LATE = 1000,
    HDC_E2E_P02_MAX_CYCLE_AHEAD = 15
};

/* Result of a check (and of protect, which only uses OK, BAD_LENGTH and BAD_ARGUMENT).
 * The values are part of the host interface: host/protocol.py mirrors them. */
typedef enum hdc_e2e_status {
    HDC_E2E_OK = 0,             /* CRC good, counter advanced by exactly 1 */
    HDC_E2E_OK_SOME_LOST = 1,   /* CRC good, counter advanced by 2..max_delta_counter */
    HDC_E2E_INITIAL = 2,        /* CRC good, first frame since init: counter adopted */
    HDC_E2E_NO_NEW_DATA = 3,    /* no frame this cycle (also the state before the first check) */
    HDC_E2E_WRONG_CRC = 4,      /* CRC mismatch: corrupted, wrong data ID or wrong message */
    HDC_E2E_REPEATED = 5,       /* CRC good, same counter as the last accepted frame */
    HDC_E2E_WRONG_SEQUENCE = 6, /* CRC good, counter jumped by more than max_delta_counter */
    HDC_E2E_BAD_LENGTH = 7,     /* frame length differs from the configured length */
    HDC_E2E_BAD_ARGUMENT = 8,   /* NULL pointer or invalid configuration */
    HDC_E2E_STATUS_COUNT = 9
} hdc_e2e_status_t;

/* AUTOSAR E2E state machine (E2E_SMCheck) of a cyclic stream: over the last window_size
 * check results, OkCount counts OK/OK_SOME_LOST/INITIAL and ErrorCount WRONG_CRC/BAD_LENGTH/
 * BAD_ARGUMENT (REPEATED, WRONG_SEQUENCE and NO_NEW_DATA count as neither, as in AUTOSAR).
 * NODATA -> INIT on the first frame; INIT -> VALID with OkCount >= min_ok_init and
 * ErrorCount <= max_error_init, -> INVALID with ErrorCount > max_error_init; VALID stays
 * while OkCount >= min_ok_valid and ErrorCount <= max_error_valid, else INVALID; INVALID ->
 * VALID with OkCount >= min_ok_invalid and ErrorCount <= max_error_invalid. window_size 0:
 * no state machine (event messages). */
typedef struct hdc_e2e_sm_config {
    uint8_t window_size;       /* 0 (none) or 1..HDC_E2E_SM_MAX_WINDOW */
    uint8_t min_ok_init;
    uint8_t max_error_init;
    uint8_t min_ok_valid;
    uint8_t max_error_valid;
    uint8_t min_ok_invalid;
    uint8_t max_error_invalid;
} hdc_e2e_sm_config_t;

/* Static per-message configuration (generated from protocol/hdc.dbc, see hdc_can_e2e.h). */
typedef struct hdc_e2e_p02_config {
    uint8_t data_id_list[HDC_E2E_P02_COUNTER_RANGE]; /* data ID used with counter value i */
    uint8_t length;            /* protected frame length in bytes (= DLC), 2..8 */
    uint8_t max_delta_counter; /* largest accepted counter step, 1..15 (1: no loss tolerated) */
    uint8_t sequence_bits;     /* request streams: width of the payload's `sequence` signal,
                                  1..16; 0: a plain stream */
    uint8_t max_delta_sequence; /* request streams: largest accepted step of the request
                                   number, 1..255 and below half the wire's number space */
    hdc_e2e_sm_config_t sm;    /* cyclic streams: the state machine */
    uint8_t cycle_bound;       /* 1: a cycle-bound stream (hdc_e2e_p02_check_cycle); 0: not */
    uint8_t cycle_ahead;       /* cycle-bound: cycles ahead of the receiver's accepted */
    uint16_t cycle_late;       /* cycle-bound: cycles behind the receiver's accepted */
    uint8_t cycle_stamp_byte;  /* cycle-bound: first byte of the frame's 16-bit little-endian
                                  `cycle` (2..length-2); 0: not sent, the counter names it */
} hdc_e2e_p02_config_t;

/* Sender state: the counter value the next protected frame will carry. */
typedef struct hdc_e2e_p02_tx_state {
    uint8_t counter;
} hdc_e2e_p02_tx_state_t;

/* Receiver state of one message stream. Counters saturate instead of wrapping so that a
 * long-running drive never reports a small error count after many errors. */
typedef struct hdc_e2e_p02_rx_state {
    uint8_t last_counter;          /* counter of the last frame that set the reference */
    uint32_t last_request;         /* request streams: full number (epoch and wire bits,
                                      modulo 2^24) of the last accepted frame; cycle-bound
                                      streams: its joint cycle */
    bool synced;                   /* false until the first frame with a good CRC */
    hdc_e2e_status_t last_status;  /* result of the most recent check */
    uint32_t error_count;          /* frames rejected: WRONG_CRC, REPEATED, WRONG_SEQUENCE,
                                      BAD_LENGTH, BAD_ARGUMENT */
    uint32_t lost_count;           /* frames inferred lost from OK_SOME_LOST counter steps */
    uint32_t status_count[HDC_E2E_STATUS_COUNT]; /* how often each status was returned */
} hdc_e2e_p02_rx_state_t;

/* AUTOSAR Crc_CalculateCRC8H2F: poly 0x2F, initial 0xFF, final XOR 0xFF, not reflected.
 * is_first_call starts a new CRC; otherwise start_value is the result of the previous call,
 * so a CRC over split data equals the CRC over the joined data. NULL data counts as no
 * bytes. Check value: "123456789" -> 0xDF. */
uint8_t hdc_e2e_crc8h2f(const uint8_t *data, size_t length, uint8_t start_value,
                        bool is_first_call);

/* Profile 2 CRC of a frame: over bytes 1..length-1, then the data ID
 * config->data_id_list[frame[1] & 0x0F]. Writes *crc and returns HDC_E2E_OK, or returns
 * BAD_ARGUMENT / BAD_LENGTH and leaves *crc alone. */
hdc_e2e_status_t hdc_e2e_p02_compute_crc(const hdc_e2e_p02_config_t *config,
                                         const uint8_t *frame, size_t length, uint8_t *crc);

/* Sets a sender state to counter 0. */
hdc_e2e_status_t hdc_e2e_p02_tx_init(hdc_e2e_p02_tx_state_t *state);

/* Protects a packed frame in place: writes state->counter into the low nibble of byte 1
 * (the high nibble is kept), the CRC into byte 0, then advances the counter (mod 16).
 * On any error the frame and the state are left unchanged. A cycle-bound stream gives
 * BAD_ARGUMENT: its counter is its cycle (hdc_e2e_p02_protect_cycle). */
hdc_e2e_status_t hdc_e2e_p02_protect(const hdc_e2e_p02_config_t *config,
                                     hdc_e2e_p02_tx_state_t *state, uint8_t *frame,
                                     size_t length);

/* Resets a receiver state: not synced, all counts 0, last_status NO_NEW_DATA. */
hdc_e2e_status_t hdc_e2e_p02_rx_init(hdc_e2e_p02_rx_state_t *state);

/* The data ID XOR of a cycle-bound frame of joint cycle `cycle`: (cycle / 16) mod 250. */
uint8_t hdc_e2e_p02_cycle_fold(uint32_t cycle);

/* Protects a packed frame of a cycle-bound stream for joint cycle `cycle` (< 60000): the
 * counter nibble = cycle mod 16, the frame's `cycle` = cycle where it has one, the CRC with
 * the data ID XOR the cycle's fold. No sender state: the cycle is the counter. BAD_ARGUMENT
 * (frame unchanged) for a stream that is not cycle-bound or a cycle out of range. */
hdc_e2e_status_t hdc_e2e_p02_protect_cycle(const hdc_e2e_p02_config_t *config, uint8_t *frame,
                                           size_t length, uint32_t cycle);

/* Checks one received frame and updates the state (see the status list above). Only OK,
 * OK_SOME_LOST and INITIAL move the reference counter forward; WRONG_SEQUENCE re-anchors
 * it on the received counter so the stream recovers with the next in-order frame; WRONG_CRC,
 * REPEATED and BAD_LENGTH leave it. A NULL state returns BAD_ARGUMENT and counts nothing; a
 * cycle-bound stream BAD_ARGUMENT too (hdc_e2e_p02_check_cycle judges it). */
hdc_e2e_status_t hdc_e2e_p02_check(const hdc_e2e_p02_config_t *config,
                                   hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                   size_t length);

/* Checks one frame of a request stream (config->sequence_bits > 0). On the wire is w =
 * sequence * 16 + counter (sequence: the frame's `sequence` signal, unpacked by the caller),
 * the low W = sequence_bits + 4 bits of the full request number n that both ends keep (modulo
 * 2^HDC_E2E_P02_REQUEST_NUMBER_BITS). The part of n above W, the epoch, is not sent: it is in
 * the CRC, the low byte of the epoch XORed into the data ID (epoch 0: the plain profile-2 CRC),
 * as AUTOSAR SecOC treats a truncated freshness value. The first frame since init is adopted
 * (INITIAL, epoch 0). Then w names the number n = last + d, d = (w - last) mod 2^W, checked with
 * n's epoch: d = 1 is OK, 2 .. max_delta_sequence OK_SOME_LOST, 0 REPEATED, anything else --
 * every earlier frame of the epoch, and frames too far ahead -- WRONG_SEQUENCE. A frame whose CRC
 * fails with n's epoch but holds with the epoch of n - 2^W (a frame from the previous wrap) or
 * with epoch 0 (a host that does not know the drive's epoch yet) is WRONG_SEQUENCE too: good,
 * not new, answered with the drive's number. Otherwise WRONG_CRC. Unlike the cyclic check,
 * nothing but a usable status moves the reference (last_request), so a replayed recording
 * cannot walk it back. */
hdc_e2e_status_t hdc_e2e_p02_check_request(const hdc_e2e_p02_config_t *config,
                                           hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                           size_t length, uint32_t sequence);

/* Checks one frame of a cycle-bound stream (config->cycle_bound). `cycle` is the receiver's
 * joint cycle r, the one whose frames it is collecting; it must not go back between calls
 * (if it does, by more than the window ahead, the stream follows the new count). The frame's
 * cycle n is the one it carries (config->cycle_stamp_byte; its counter must be n mod 16), or
 * else the n its counter names in the window r - cycle_late .. r + cycle_ahead. The CRC must
 * hold with n's fold. Then: n in the window and newer than the last accepted frame's cycle:
 * OK (INITIAL for the first since init); n equal to it: REPEATED; older, or outside the
 * window: WRONG_SEQUENCE; the CRC failing with n's fold but holding with n - 16's (a frame
 * from 16 cycles before: late, or replayed) or, outside the window, with n's: WRONG_SEQUENCE
 * too. Anything else, a carried cycle >= 60000 or one its counter contradicts included:
 * WRONG_CRC. Only OK and INITIAL move the reference (last_request = n). */
hdc_e2e_status_t hdc_e2e_p02_check_cycle(const hdc_e2e_p02_config_t *config,
                                         hdc_e2e_p02_rx_state_t *state, const uint8_t *frame,
                                         size_t length, uint32_t cycle);

/* Records a cycle without a frame for this stream: returns and counts NO_NEW_DATA. */
hdc_e2e_status_t hdc_e2e_p02_check_no_new_data(hdc_e2e_p02_rx_state_t *state);

/* True when the frame that produced this status may be used: OK, OK_SOME_LOST, INITIAL. */
bool hdc_e2e_status_usable(hdc_e2e_status_t status);

typedef enum hdc_e2e_sm_state {
    HDC_E2E_SM_NODATA = 0,  /* no frame since init */
    HDC_E2E_SM_INIT = 1,    /* frames, not yet enough good ones */
    HDC_E2E_SM_VALID = 2,   /* the stream may be relied on */
    HDC_E2E_SM_INVALID = 3, /* too many errors in the window, or too few good frames */
    HDC_E2E_SM_DEINIT = 4   /* C only: not initialised or invalid configuration */
} hdc_e2e_sm_state_t;

/* State machine state of one stream: the last window_size results, classified. */
typedef struct hdc_e2e_sm_check_state {
    hdc_e2e_sm_state_t state;
    uint8_t window[HDC_E2E_SM_MAX_WINDOW]; /* 0 neither, 1 ok, 2 error */
    uint8_t top;                           /* next slot to write */
    uint8_t ok_count;
    uint8_t error_count;
} hdc_e2e_sm_check_state_t;

/* Resets a state machine to NODATA with an empty window. */
hdc_e2e_status_t hdc_e2e_sm_init(hdc_e2e_sm_check_state_t *state);

/* E2E_SMCheck: feeds one check result (the status of hdc_e2e_p02_check) and returns the new
 * state. A NULL pointer or a configuration without a window gives DEINIT and changes nothing. */
hdc_e2e_sm_state_t hdc_e2e_sm_check(const hdc_e2e_sm_config_t *config,
                                    hdc_e2e_sm_check_state_t *state, hdc_e2e_status_t status);

#endif
