/* ISO-TP (ISO 15765-2) for one peer: normal 11-bit addressing, classic CAN (8-byte frames,
 * messages up to 4095 bytes), single/first/consecutive/flow-control frames.
 *
 * Portable: no OS, no hardware, no clock of its own. The caller hands in received frames,
 * takes the frames to send one at a time (hdc_isotp_pop_frame) and passes a millisecond
 * counter (any origin, wrapping) to every call that may start or check a timer.
 *
 * What it does, and why:
 * - Every frame it sends is 8 bytes, padded with cfg.padding (0xAA): a fixed DLC has no
 *   length-dependent stuff bits, and the kernel's can-isotp checks the padding (CHK_PAD_DATA).
 * - Received frames may be shorter than 8 bytes if they hold the bytes their PCI announces.
 * - Physical requests (rx_id) may be multi-frame; functional ones (func_id) are single frames
 *   only (ISO 15765-2 9.6.2) and have their own 7-byte buffer, so a functional TesterPresent
 *   never breaks a physical transfer in progress.
 * - A first frame announcing more than rx_cap bytes gets FC overflow; a wrong SN aborts the
 *   reception; so does silence longer than N_Cr. A sender waiting longer than N_Bs for our
 *   peer's flow control, or receiving FC overflow, abandons its message.
 * - One message is held at a time per address: a new request that arrives before the
 *   previous one was released is dropped (counted); the UDS tester waits for its answer. */
#ifndef HDC_ISOTP_H
#define HDC_ISOTP_H

#include <stdbool.h>
#include <stdint.h>

enum {
    HDC_ISOTP_FRAME_BYTES = 8,
    HDC_ISOTP_MAX_MESSAGE = 4095,     /* 12-bit FF_DL: the classic-CAN limit */
    HDC_ISOTP_FUNC_BYTES = 7,         /* a functional request is one single frame */
    HDC_ISOTP_ID_NONE = 0x7FFFFFFF,   /* func_id when functional requests are not heard */
    HDC_ISOTP_MAX_WAIT_FRAMES = 16    /* FC WAIT frames accepted per block before giving up */
};

/* The same layout as the drive's hdc_can_frame (drive.h): the bootloader does not depend on
 * the drive application. id is the 11-bit identifier; dlc 0..8. */
typedef struct {
    uint32_t id;
    uint8_t dlc;
    uint8_t data[HDC_ISOTP_FRAME_BYTES];
} hdc_isotp_frame;

typedef struct {
    uint32_t rx_id;        /* physical requests from the tester (0x7E0) */
    uint32_t tx_id;        /* our frames (0x7E8) */
    uint32_t func_id;      /* functional requests (0x7DF) or HDC_ISOTP_ID_NONE */
    uint8_t *rx_buf;       /* caller's storage for one physical message */
    uint16_t rx_cap;       /* its size, 1..4095 (bootloader 4095, application 64) */
    uint8_t block_size;    /* BS we announce in our flow control (0 = no further FC) */
    uint8_t st_min;        /* STmin we announce (raw ISO byte: 0..0x7F ms, 0xF1..0xF9 x100 us) */
    uint8_t padding;       /* fill byte of every frame we send (0xAA) */
    uint16_t n_bs_ms;      /* wait for the peer's FC after FF / a block (1000) */
    uint16_t n_cr_ms;      /* wait for the peer's next CF (1000) */
} hdc_isotp_config;

/* Counters for diagnostics (saturating). */
typedef struct {
    uint32_t rx_messages;      /* complete messages received (both addresses) */
    uint32_t rx_ignored;       /* frames with a bad PCI or too short for what they announce */
    uint32_t rx_dropped;       /* requests that arrived while the previous one was still held */
    uint32_t rx_overflows;     /* FF longer than rx_cap (answered with FC overflow) */
    uint32_t rx_wrong_sn;      /* receptions aborted by a wrong sequence number */
    uint32_t rx_timeouts;      /* receptions aborted by N_Cr */
    uint32_t tx_messages;      /* messages completely sent */
    uint32_t tx_aborted;       /* N_Bs expired, FC overflow, bad FC or too many FC WAIT */
} hdc_isotp_counters;

typedef struct {
    hdc_isotp_config cfg;

    /* physical reception */
    uint8_t rx_state;          /* idle, receiving, ready (a message is held) */
    uint16_t rx_len;           /* announced length */
    uint16_t rx_got;           /* bytes received so far */
    uint8_t rx_next_sn;        /* expected SN of the next CF (0..15) */
    uint8_t rx_block_left;     /* CFs left in this block before we send FC again; 0 = no limit */
    uint32_t rx_last_ms;       /* time of the last FF/CF, for N_Cr */
    bool fc_pending;           /* a flow control frame waits to be popped */
    uint8_t fc_status;         /* its flow status: 0 CTS, 2 overflow */

    /* functional reception: one single frame */
    bool func_ready;
    uint8_t func_len;
    uint8_t func_buf[HDC_ISOTP_FUNC_BYTES];

    /* transmission */
    uint8_t tx_state;          /* idle, send FF/SF, wait FC, send CF */
    const uint8_t *tx_data;    /* the caller's message, unchanged until tx is idle again */
    uint16_t tx_len;
    uint16_t tx_sent;          /* bytes sent so far */
    uint8_t tx_sn;             /* SN of the next CF */
    uint8_t tx_block_left;     /* CFs left before the peer's next FC; 0 = no limit */
    uint8_t tx_block_size;     /* BS of the peer's last FC */
    uint8_t tx_st_ms;          /* the peer's STmin, rounded up to whole ms */
    uint8_t tx_waits;          /* FC WAIT frames in this block */
    bool tx_cf_due;            /* the first CF after a FC: no STmin wait before it */
    uint32_t tx_timer_ms;      /* start of the N_Bs wait, or time of the last CF sent */

    hdc_isotp_counters counters;
} hdc_isotp;

/* False (and tp unusable) if the configuration is not usable: no buffer, rx_cap 0 or above
 * 4095, rx_id == tx_id, or an 11-bit id out of range. */
bool hdc_isotp_init(hdc_isotp *tp, const hdc_isotp_config *cfg);

/* Hand in one received frame. Frames for other ids are ignored; so is every frame that is
 * not a valid PCI for the state we are in. Returns true if the frame was addressed to us. */
bool hdc_isotp_receive(hdc_isotp *tp, const hdc_isotp_frame *frame, uint32_t now_ms);

/* Expire the N_Cr and N_Bs timers. Call it at least every few ms (or before every pop). */
void hdc_isotp_tick(hdc_isotp *tp, uint32_t now_ms);

/* The held request, physical first: true (and data, len, functional set) if one is complete.
 * The bytes stay valid and unchanged until hdc_isotp_release. */
bool hdc_isotp_message(const hdc_isotp *tp, const uint8_t **data, uint16_t *len,
                       bool *functional);

/* Done with the message hdc_isotp_message returned: the address may receive again. */
void hdc_isotp_release(hdc_isotp *tp, bool functional);

/* Start sending a message of 1..4095 bytes. The bytes are read from data until the message
 * is sent or abandoned (hdc_isotp_tx_busy() false): keep them unchanged until then. False if
 * a message is still being sent, or len is 0 or too long. */
bool hdc_isotp_send(hdc_isotp *tp, const uint8_t *data, uint16_t len, uint32_t now_ms);

/* True when nothing is being received or held on either address and no FC waits. */
bool hdc_isotp_rx_idle(const hdc_isotp *tp);

/* True while a message is being sent (frames to pop, or waiting for the peer's FC). */
bool hdc_isotp_tx_busy(const hdc_isotp *tp);

/* The next frame to put on the bus, if one is due now: our flow control first, then the
 * message's frames, the consecutive frames no faster than the peer's STmin and only as many
 * as its block size allows. One frame per call: the caller decides how many fit its TX queue
 * (the application sends at most one per joint cycle). */
bool hdc_isotp_pop_frame(hdc_isotp *tp, uint32_t now_ms, hdc_isotp_frame *out);

#endif
