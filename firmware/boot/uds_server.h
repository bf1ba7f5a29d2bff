/* A UDS (ISO 14229-1) server on ISO-TP (isotp.h) for one tester, with two profiles:
 * the bootloader (sessions 01/02/03, security access, erase/check routines, download) and the
 * application (sessions 01/03, DSC 02 = "enter the bootloader", ECUReset, DIDs, TesterPresent).
 *
 * Portable: the server never calls the OS. The caller feeds frames in
 * (hdc_uds_server_receive), calls hdc_uds_server_poll once per pass and takes the frames to
 * send (hdc_uds_server_pop_frame), passing a wrapping millisecond counter each time. What the
 * server cannot decide itself it asks through an ops table (Zephyr style: a struct of function
 * pointers and a ctx), filled by boot_uds.c (bootloader) or app_uds.c (application); a NULL
 * op means the service is not supported (NRC 0x11).
 *
 * Bounded per pass: one poll takes at most one request, or one step of a long operation, and
 * no op it calls loops over more than one request's data.
 *
 * Long operations (erase, check, RequestTransferExit, and the first TransferData of a
 * download, which verifies the header's signature) are answered 0x78 responsePending first:
 * the poll that takes the request queues the 0x78 and returns; the op runs in the next poll
 * once the 0x78 has left. An op may return 0x78 itself ("not finished, call me again"): the
 * server calls it again in the next poll and repeats the 0x78 every P2* / 2 (on the now_ms of
 * its polls, checked before each step: the gap between two answers is at most P2* / 2 plus
 * one step). The bootloader's erase, check and RequestTransferExit run this way, one flash
 * page or one hash chunk per poll (boot_update.h). While a request is pending S3 stands
 * still, and a new request waits: ISO-TP drops a physical one, holds a functional one (it is
 * served after the final answer).
 *
 * Rules kept by the server itself (so both profiles and every port get them the same):
 * - Sessions: 01 default, 02 programming, 03 extended; DSC answers P2 (ms) and P2* (10 ms);
 *   every DSC relocks security and aborts a download. S3 (5 s without a request in a
 *   non-default session) returns to the default session, relocks, aborts a download and
 *   reports HDC_UDS_EVENT_SESSION_TIMEOUT.
 * - 0x27, 0x31, 0x34, 0x36, 0x37 only in the programming session (else 0x7F); erase and
 *   RequestDownload only when unlocked (else 0x33).
 * - SecurityAccess level 1 (01 requestSeed, 02 sendKey): a seed when already unlocked is all
 *   zeros; sendKey without a seed 0x24; a wrong key 0x35, the 3rd in a row 0x36 and then 0x37
 *   for every requestSeed during 10 s; 0x37 too during the first 1 s after init (power-on),
 *   since the counters live in RAM and a reset clears them.
 * - TransferData: the block counter starts at 1 and wraps 0xFF -> 0x00; the counter of the
 *   last accepted block is answered positively without calling download_block again (the
 *   tester's retry after a lost response); any other counter 0x73 and the download stays
 *   open; any NRC from download_block ends the download (download_abort is called).
 * - Functional requests (0x7DF): only 0x10, 0x22, 0x3E are served; no NRC 0x11, 0x12, 0x31,
 *   0x7E, 0x7F is sent for one (ISO 14229-1 7.5). The suppressPosRspMsgIndicationBit of
 *   0x10, 0x11, 0x3E suppresses the positive answer (not after a 0x78).
 * - ReadDataByIdentifier: up to HDC_UDS_RDBI_MAX_DIDS per request; a DID the ops do not know
 *   is left out, 0x31 only if none is known; F186 (active session) is the server's own; a
 *   response longer than the TX buffer 0x14.
 * - Check order (ISO 14229-1 figures 5-7): 0x11 -> 0x7F -> 0x13 (too short for a
 *   sub-function) -> 0x12 -> 0x13 -> 0x33 -> 0x24/0x22 -> 0x31 -> the op's own NRC. */
#ifndef HDC_UDS_SERVER_H
#define HDC_UDS_SERVER_H

#include <stdbool.h>
#include <stdint.h>

#include "isotp.h"

enum {
    HDC_UDS_PHYSICAL_ID = 0x7E0,      /* tester -> drive */
    HDC_UDS_RESPONSE_ID = 0x7E8,      /* drive -> tester */
    HDC_UDS_FUNCTIONAL_ID = 0x7DF,    /* tester -> all */
    HDC_UDS_PADDING = 0xAA,
    HDC_UDS_N_BS_MS = 1000,
    HDC_UDS_N_CR_MS = 1000,
    HDC_UDS_P2_MS = 50,
    HDC_UDS_P2_STAR_MS = 5000,
    HDC_UDS_S3_MS = 5000,
    HDC_UDS_MAX_BLOCK_LENGTH = 0x0802, /* RequestDownload's answer: SID + counter + 2,048 B */
    HDC_UDS_SECURITY_ATTEMPTS = 3,     /* the 3rd wrong key in a row locks */
    HDC_UDS_SECURITY_DELAY_MS = 10000, /* ... for this long */
    HDC_UDS_POWER_ON_DELAY_MS = 1000,  /* no seed this soon after init */
    HDC_UDS_SEED_MAX = 32,             /* bytes of a seed */
    HDC_UDS_RDBI_MAX_DIDS = 8,         /* DIDs per ReadDataByIdentifier request */
    HDC_UDS_MIN_TX = 64                /* smallest TX buffer init accepts */
};

/* Service ids, DIDs and routine ids this project uses. */
enum {
    HDC_UDS_SID_DSC = 0x10,
    HDC_UDS_SID_ECU_RESET = 0x11,
    HDC_UDS_SID_RDBI = 0x22,
    HDC_UDS_SID_SECURITY = 0x27,
    HDC_UDS_SID_ROUTINE = 0x31,
    HDC_UDS_SID_REQUEST_DOWNLOAD = 0x34,
    HDC_UDS_SID_TRANSFER_DATA = 0x36,
    HDC_UDS_SID_TRANSFER_EXIT = 0x37,
    HDC_UDS_SID_TESTER_PRESENT = 0x3E,
    HDC_UDS_SID_NEGATIVE = 0x7F,
    HDC_UDS_ROUTINE_ERASE = 0xFF00,
    HDC_UDS_ROUTINE_CHECK = 0xFF01,
    HDC_UDS_DID_BOOT_VERSION = 0xF180,    /* bootloader version string, 32 B */
    HDC_UDS_DID_ACTIVE_SESSION = 0xF186,  /* 1 B, answered by the server */
    HDC_UDS_DID_SW_VERSION = 0xF189,      /* running image's version string, 32 B */
    HDC_UDS_DID_SERIAL = 0xF18C,          /* device UID, 12 B */
    HDC_UDS_DID_HW_ID = 0xF191,           /* hardware id, u32 big-endian */
    HDC_UDS_DID_BOOT_STATE = 0xFD00,      /* boot state record, 32 B (boot_state_did.h) */
    HDC_UDS_DID_KEYS = 0xFD01,            /* key fingerprints, 2 x 8 B */
    HDC_UDS_VERSION_BYTES = 32,
    HDC_UDS_SERIAL_BYTES = 12,
    HDC_UDS_KEYS_BYTES = 16
};

typedef enum {
    HDC_UDS_SESSION_DEFAULT = 1,
    HDC_UDS_SESSION_PROGRAMMING = 2,
    HDC_UDS_SESSION_EXTENDED = 3
} hdc_uds_session;

/* Negative response codes (ISO 14229-1 annex A). 0 is "positive" in every op's return. */
typedef enum {
    HDC_UDS_OK = 0x00,
    HDC_UDS_NRC_GENERAL_REJECT = 0x10,
    HDC_UDS_NRC_SERVICE_NOT_SUPPORTED = 0x11,
    HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED = 0x12,
    HDC_UDS_NRC_INCORRECT_LENGTH = 0x13,
    HDC_UDS_NRC_RESPONSE_TOO_LONG = 0x14,
    HDC_UDS_NRC_BUSY_REPEAT = 0x21,
    HDC_UDS_NRC_CONDITIONS_NOT_CORRECT = 0x22,
    HDC_UDS_NRC_REQUEST_SEQUENCE = 0x24,
    HDC_UDS_NRC_OUT_OF_RANGE = 0x31,
    HDC_UDS_NRC_SECURITY_DENIED = 0x33,
    HDC_UDS_NRC_INVALID_KEY = 0x35,
    HDC_UDS_NRC_EXCEEDED_ATTEMPTS = 0x36,
    HDC_UDS_NRC_DELAY_NOT_EXPIRED = 0x37,
    HDC_UDS_NRC_DOWNLOAD_NOT_ACCEPTED = 0x70,
    HDC_UDS_NRC_TRANSFER_SUSPENDED = 0x71,
    HDC_UDS_NRC_PROGRAMMING_FAILURE = 0x72,
    HDC_UDS_NRC_WRONG_BLOCK_COUNTER = 0x73,
    HDC_UDS_NRC_RESPONSE_PENDING = 0x78,
    HDC_UDS_NRC_SUBFUNCTION_NOT_IN_SESSION = 0x7E,
    HDC_UDS_NRC_SERVICE_NOT_IN_SESSION = 0x7F
} hdc_uds_nrc;

typedef enum {
    HDC_UDS_PROFILE_BOOTLOADER = 0,  /* DSC 02 enters the programming session */
    HDC_UDS_PROFILE_APPLICATION = 1  /* DSC 02 is answered, then EVENT_ENTER_PROGRAMMING */
} hdc_uds_profile;

/* What the server tells its owner, in the first poll after the positive response's last
 * frame was popped (hdc_uds_server_pop_frame) or, if it was suppressed, in the poll after
 * the one that took the request. A port whose TX is a FIFO makes sure that frame is on the
 * bus before it resets. */
typedef enum {
    HDC_UDS_EVENT_RESET = 1,             /* ECUReset answered: reset now */
    HDC_UDS_EVENT_ENTER_PROGRAMMING = 2, /* application: DSC 02 answered: reset into the
                                            bootloader's programming session */
    HDC_UDS_EVENT_SESSION_TIMEOUT = 3    /* S3 expired: back in the default session */
} hdc_uds_event;

/* The ops. Each returns HDC_UDS_OK or the NRC to answer; the long ones (erase, check,
 * download_block, download_end) may return HDC_UDS_NRC_RESPONSE_PENDING to be called again
 * in the next poll with the same arguments. */
typedef struct {
    /* DSC: may the server change to `session` now? NULL: always. (Application: 0x22 while
     * the drive is ARMED or RUNNING for session 02.) */
    uint8_t (*session_check)(void *ctx, uint8_t session);
    /* ECUReset: may it reset now (reset_type 01 hard / 03 soft)? NULL: always. */
    uint8_t (*reset_check)(void *ctx, uint8_t reset_type);
    /* RDBI: the value of did into dst (cap bytes), its length in *len; HDC_UDS_NRC_OUT_OF_RANGE
     * for a DID it does not have, HDC_UDS_NRC_RESPONSE_TOO_LONG if cap is too small. NULL:
     * only F186. */
    uint8_t (*read_did)(void *ctx, uint16_t did, uint8_t *dst, uint16_t cap, uint16_t *len);
    /* SecurityAccess level `level` (1). seed: up to cap (HDC_UDS_SEED_MAX) bytes into dst
     * (0x22 if the RNG failed). key: 0 valid, 0x35 wrong, 0x13 wrong length. NULL: 0x11. */
    uint8_t (*security_seed)(void *ctx, uint8_t level, uint8_t *dst, uint16_t cap, uint16_t *len);
    uint8_t (*security_key)(void *ctx, uint8_t level, const uint8_t *key, uint16_t len);
    /* RoutineControl start FF00 (ALFID 0x44, address, size) and FF01 (status: 0 = the target
     * holds an installed candidate, else a boot_image.h reason). NULL: 0x11 (no routines)
     * or 0x31 (that routine). */
    uint8_t (*erase)(void *ctx, uint32_t address, uint32_t size);
    uint8_t (*check)(void *ctx, uint8_t *status);
    /* RequestDownload (DFI 0, ALFID 0x44), TransferData (the block's data, counter already
     * checked), RequestTransferExit, and "forget the download" (session change, S3, an NRC
     * of download_block/end). download_begin NULL: 0x11 for 0x34/0x36/0x37. */
    uint8_t (*download_begin)(void *ctx, uint32_t address, uint32_t size);
    uint8_t (*download_block)(void *ctx, const uint8_t *data, uint16_t len);
    uint8_t (*download_end)(void *ctx);
    void (*download_abort)(void *ctx);
    /* The events above. NULL: ignored. */
    void (*event)(void *ctx, hdc_uds_event event);
} hdc_uds_ops;

typedef struct {
    hdc_uds_profile profile;
    hdc_isotp_config isotp;      /* ids, rx buffer, our FC parameters, timeouts */
    uint8_t *tx_buf;             /* responses are built here (>= HDC_UDS_MIN_TX bytes) */
    uint16_t tx_cap;
    uint16_t p2_ms;              /* announced in the DSC response */
    uint16_t p2_star_ms;
    uint16_t s3_ms;
    uint16_t max_block_length;   /* RequestDownload's maxNumberOfBlockLength */
    uint8_t start_session;       /* DEFAULT, or PROGRAMMING (bootloader entered on request) */
    const hdc_uds_ops *ops;      /* kept by the profile object (not a const table: PIC builds
                                  * put one in relocated data, which the code rules refuse) */
    void *ctx;                   /* passed to every op */
} hdc_uds_config;

typedef struct {
    uint32_t requests;           /* requests taken */
    uint32_t negative;           /* negative responses sent (0x78 not counted) */
    uint32_t suppressed;         /* answers not sent (suppress bit, functional rules) */
    uint32_t s3_timeouts;
} hdc_uds_counters;

typedef struct {
    hdc_uds_config cfg;
    hdc_isotp tp;
    uint8_t session;
    bool unlocked;
    bool seed_issued;
    uint8_t failed_keys;          /* wrong keys in a row */
    bool delay_active;            /* 0x37 until delay_start_ms + delay_ms */
    uint32_t delay_start_ms;
    uint32_t delay_ms;
    uint32_t s3_start_ms;

    bool download_open;
    bool block_seen;              /* a block was accepted in this download */
    uint8_t last_counter;         /* block counter of the last accepted block */

    /* a long request in progress (0x78 sent or to be sent) */
    bool pending;
    bool pending_functional;
    bool pending_78_sent;         /* a 0x78 went out: the final answer is never suppressed */
    uint8_t pending_sid;
    uint16_t pending_rid;
    uint32_t pending_address;
    uint32_t pending_size;
    uint32_t pending_78_ms;       /* when the last 0x78 was queued */

    uint8_t event;                /* to report once the TX queue is empty; 0 = none */

    hdc_uds_counters counters;
} hdc_uds_server;

/* The project's standard parameters (ids 0x7E0/0x7E8/0x7DF, padding 0xAA, N_Bs/N_Cr 1 s,
 * P2 50 ms, P2* 5 s, S3 5 s, block length 0x0802, FC BS 0 / STmin 0, default session) over
 * the caller's buffers and ops. */
void hdc_uds_server_defaults(hdc_uds_config *cfg, hdc_uds_profile profile, uint8_t *rx_buf,
                             uint16_t rx_cap, uint8_t *tx_buf, uint16_t tx_cap,
                             const hdc_uds_ops *ops, void *ctx);

/* False if cfg is not usable (isotp config, tx buffer, ops NULL, start session). now_ms
 * starts the power-on delay of security access (and S3 if starting in programming). */
bool hdc_uds_server_init(hdc_uds_server *srv, const hdc_uds_config *cfg, uint32_t now_ms);

/* One received frame (any id: the server takes only its own). True if it was ours. */
bool hdc_uds_server_receive(hdc_uds_server *srv, const hdc_isotp_frame *frame, uint32_t now_ms);

/* One pass: timers (ISO-TP, S3, security delay), then at most one request or one step of a
 * long operation, then the pending event if the response has left. */
void hdc_uds_server_poll(hdc_uds_server *srv, uint32_t now_ms);

/* The next frame to send, if one is due (see hdc_isotp_pop_frame). */
bool hdc_uds_server_pop_frame(hdc_uds_server *srv, uint32_t now_ms, hdc_isotp_frame *out);

uint8_t hdc_uds_server_session(const hdc_uds_server *srv);
bool hdc_uds_server_unlocked(const hdc_uds_server *srv);

/* True when nothing is in progress: no request held or pending, nothing to send, no event. */
bool hdc_uds_server_idle(const hdc_uds_server *srv);

#endif
