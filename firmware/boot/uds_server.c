/* UDS server (uds_server.h). */
#include "uds_server.h"

#include <stddef.h>
#include <string.h>

enum {
    POSITIVE_OFFSET = 0x40,      /* response SID = request SID + 0x40 */
    SPRMIB = 0x80,               /* suppressPosRspMsgIndicationBit */
    SUBFUNCTION_MASK = 0x7F,
    SEED_REQUEST = 0x01,
    KEY_SEND = 0x02,
    SECURITY_LEVEL = 0x01,
    ROUTINE_START = 0x01,
    RESET_HARD = 0x01,
    RESET_SOFT = 0x03,
    ALFID_4_4 = 0x44,
    DFI_PLAIN = 0x00,
    ERASE_REQUEST_BYTES = 13,    /* 31 01 FF00 ALFID address(4) size(4) */
    CHECK_REQUEST_BYTES = 4,
    DOWNLOAD_REQUEST_BYTES = 11, /* 34 DFI ALFID address(4) size(4) */
    LFID_2 = 0x20,               /* RequestDownload answer: 2-byte maxNumberOfBlockLength */
    P2_STAR_UNIT_MS = 10
};

/* What a handler wants sent. */
typedef enum {
    REPLY_POSITIVE = 0,    /* tx_buf[0..len) */
    REPLY_NEGATIVE = 1,    /* nrc */
    REPLY_NONE = 2,        /* suppressed, or nothing to say */
    REPLY_PENDING = 3      /* a long operation was started: 0x78 first, the request stays held */
} reply_kind;

typedef struct {
    reply_kind kind;
    uint16_t len;
    uint8_t nrc;
} reply;

static uint32_t uds_count_up(uint32_t v)
{
    return (v == 0xFFFFFFFFU) ? v : (v + 1U);
}

/* Response SID = request SID + 0x40. */
static uint8_t positive_sid(uint8_t sid)
{
    return (uint8_t)(sid + (uint8_t)POSITIVE_OFFSET);
}

static uint32_t uds_get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) |
           (uint32_t)p[3];
}

static reply positive(uint16_t len)
{
    reply r;
    r.kind = REPLY_POSITIVE;
    r.len = len;
    r.nrc = 0U;
    return r;
}

static reply negative(uint8_t nrc)
{
    reply r;
    r.kind = REPLY_NEGATIVE;
    r.len = 0U;
    r.nrc = nrc;
    return r;
}

static reply none(void)
{
    reply r;
    r.kind = REPLY_NONE;
    r.len = 0U;
    r.nrc = 0U;
    return r;
}

static reply pending(void)
{
    reply r;
    r.kind = REPLY_PENDING;
    r.len = 0U;
    r.nrc = 0U;
    return r;
}

/* A positive answer, or none if the request had the suppress bit. */
static reply positive_or_suppressed(hdc_uds_server *srv, uint8_t subfunction, uint16_t len)
{
    if ((subfunction & (uint8_t)SPRMIB) != 0U) {
        srv->counters.suppressed = uds_count_up(srv->counters.suppressed);
        return none();
    }
    return positive(len);
}

void hdc_uds_server_defaults(hdc_uds_config *cfg, hdc_uds_profile profile, uint8_t *rx_buf,
                             uint16_t rx_cap, uint8_t *tx_buf, uint16_t tx_cap,
                             const hdc_uds_ops *ops, void *ctx)
{
    if (cfg == NULL) {
        return;
    }
    (void)memset(cfg, 0, sizeof *cfg);
    cfg->profile = profile;
    cfg->isotp.rx_id = (uint32_t)HDC_UDS_PHYSICAL_ID;
    cfg->isotp.tx_id = (uint32_t)HDC_UDS_RESPONSE_ID;
    cfg->isotp.func_id = (uint32_t)HDC_UDS_FUNCTIONAL_ID;
    cfg->isotp.rx_buf = rx_buf;
    cfg->isotp.rx_cap = rx_cap;
    cfg->isotp.block_size = 0U;
    cfg->isotp.st_min = 0U;
    cfg->isotp.padding = (uint8_t)HDC_UDS_PADDING;
    cfg->isotp.n_bs_ms = (uint16_t)HDC_UDS_N_BS_MS;
    cfg->isotp.n_cr_ms = (uint16_t)HDC_UDS_N_CR_MS;
    cfg->tx_buf = tx_buf;
    cfg->tx_cap = tx_cap;
    cfg->p2_ms = (uint16_t)HDC_UDS_P2_MS;
    cfg->p2_star_ms = (uint16_t)HDC_UDS_P2_STAR_MS;
    cfg->s3_ms = (uint16_t)HDC_UDS_S3_MS;
    cfg->max_block_length = (uint16_t)HDC_UDS_MAX_BLOCK_LENGTH;
    cfg->start_session = (uint8_t)HDC_UDS_SESSION_DEFAULT;
    cfg->ops = ops;
    cfg->ctx = ctx;
}

bool hdc_uds_server_init(hdc_uds_server *srv, const hdc_uds_config *cfg, uint32_t now_ms)
{
    if ((srv == NULL) || (cfg == NULL)) {
        return false;
    }
    (void)memset(srv, 0, sizeof *srv);
    if ((cfg->ops == NULL) || (cfg->tx_buf == NULL) || (cfg->tx_cap < (uint16_t)HDC_UDS_MIN_TX) ||
        (cfg->tx_cap > (uint16_t)HDC_ISOTP_MAX_MESSAGE) || (cfg->p2_star_ms < P2_STAR_UNIT_MS) ||
        (cfg->max_block_length < 3U)) {
        return false;
    }
    if ((cfg->start_session != (uint8_t)HDC_UDS_SESSION_DEFAULT) &&
        ((cfg->start_session != (uint8_t)HDC_UDS_SESSION_PROGRAMMING) ||
         (cfg->profile != HDC_UDS_PROFILE_BOOTLOADER))) {
        return false;
    }
    if ((cfg->max_block_length > cfg->isotp.rx_cap) && (cfg->ops->download_begin != NULL)) {
        return false;   /* a full TransferData would not fit the reception buffer */
    }
    if (!hdc_isotp_init(&srv->tp, &cfg->isotp)) {
        return false;
    }
    srv->cfg = *cfg;
    srv->session = cfg->start_session;
    srv->s3_start_ms = now_ms;
    /* No seed during the first second: a reset clears the attempt counter, so without this
     * delay resets would buy unlimited attempts (design section 5). */
    srv->delay_active = true;
    srv->delay_start_ms = now_ms;
    srv->delay_ms = (uint32_t)HDC_UDS_POWER_ON_DELAY_MS;
    return true;
}

bool hdc_uds_server_receive(hdc_uds_server *srv, const hdc_isotp_frame *frame, uint32_t now_ms)
{
    if (srv == NULL) {
        return false;
    }
    return hdc_isotp_receive(&srv->tp, frame, now_ms);
}

bool hdc_uds_server_pop_frame(hdc_uds_server *srv, uint32_t now_ms, hdc_isotp_frame *out)
{
    if (srv == NULL) {
        return false;
    }
    return hdc_isotp_pop_frame(&srv->tp, now_ms, out);
}

uint8_t hdc_uds_server_session(const hdc_uds_server *srv)
{
    return (srv == NULL) ? (uint8_t)HDC_UDS_SESSION_DEFAULT : srv->session;
}

bool hdc_uds_server_unlocked(const hdc_uds_server *srv)
{
    return (srv != NULL) && srv->unlocked;
}

bool hdc_uds_server_idle(const hdc_uds_server *srv)
{
    if (srv == NULL) {
        return true;
    }
    return (!srv->pending) && (srv->event == 0U) && (!hdc_isotp_tx_busy(&srv->tp)) &&
           hdc_isotp_rx_idle(&srv->tp);
}

/* Session left, S3, ECU reset: the download is forgotten on both sides. */
static void end_download(hdc_uds_server *srv)
{
    if (srv->download_open) {
        srv->download_open = false;
        if (srv->cfg.ops->download_abort != NULL) {
            srv->cfg.ops->download_abort(srv->cfg.ctx);
        }
    }
}

static void relock(hdc_uds_server *srv)
{
    srv->unlocked = false;
    srv->seed_issued = false;
    end_download(srv);
}

static bool download_supported(const hdc_uds_server *srv)
{
    const hdc_uds_ops *ops = srv->cfg.ops;
    return (ops->download_begin != NULL) && (ops->download_block != NULL) &&
           (ops->download_end != NULL);
}

/* ---- 0x10 DiagnosticSessionControl ---- */
static reply session_control(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint8_t sub;
    uint8_t *tx = srv->cfg.tx_buf;
    uint16_t p2_star = (uint16_t)(srv->cfg.p2_star_ms / (uint16_t)P2_STAR_UNIT_MS);
    if (len < 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    sub = (uint8_t)(req[1] & (uint8_t)SUBFUNCTION_MASK);
    if ((sub != (uint8_t)HDC_UDS_SESSION_DEFAULT) && (sub != (uint8_t)HDC_UDS_SESSION_PROGRAMMING) &&
        (sub != (uint8_t)HDC_UDS_SESSION_EXTENDED)) {
        return negative((uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED);
    }
    if (len != 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    if (srv->cfg.ops->session_check != NULL) {
        uint8_t nrc = srv->cfg.ops->session_check(srv->cfg.ctx, sub);
        if (nrc != (uint8_t)HDC_UDS_OK) {
            return negative(nrc);
        }
    }
    /* Every session change relocks and ends a download (ISO 14229-1 9.2.1). */
    relock(srv);
    if ((srv->cfg.profile == HDC_UDS_PROFILE_APPLICATION) &&
        (sub == (uint8_t)HDC_UDS_SESSION_PROGRAMMING)) {
        srv->event = (uint8_t)HDC_UDS_EVENT_ENTER_PROGRAMMING;   /* the bootloader programs */
    } else {
        srv->session = sub;
    }
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_DSC);
    tx[1] = sub;
    tx[2] = (uint8_t)(srv->cfg.p2_ms >> 8);
    tx[3] = (uint8_t)(srv->cfg.p2_ms & 0xFFU);
    tx[4] = (uint8_t)(p2_star >> 8);
    tx[5] = (uint8_t)(p2_star & 0xFFU);
    return positive_or_suppressed(srv, req[1], 6U);
}

/* ---- 0x11 ECUReset ---- */
static reply ecu_reset(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint8_t sub;
    uint8_t *tx = srv->cfg.tx_buf;
    if (len < 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    sub = (uint8_t)(req[1] & (uint8_t)SUBFUNCTION_MASK);
    if ((sub != (uint8_t)RESET_HARD) && (sub != (uint8_t)RESET_SOFT)) {
        return negative((uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED);
    }
    if (len != 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    if (srv->cfg.ops->reset_check != NULL) {
        uint8_t nrc = srv->cfg.ops->reset_check(srv->cfg.ctx, sub);
        if (nrc != (uint8_t)HDC_UDS_OK) {
            return negative(nrc);
        }
    }
    end_download(srv);
    srv->event = (uint8_t)HDC_UDS_EVENT_RESET;
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_ECU_RESET);
    tx[1] = sub;
    return positive_or_suppressed(srv, req[1], 2U);
}

/* ---- 0x3E TesterPresent ---- */
static reply tester_present(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint8_t *tx = srv->cfg.tx_buf;
    if (len < 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    if ((req[1] & (uint8_t)SUBFUNCTION_MASK) != 0U) {
        return negative((uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED);
    }
    if (len != 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_TESTER_PRESENT);
    tx[1] = 0U;
    return positive_or_suppressed(srv, req[1], 2U);
}

/* ---- 0x22 ReadDataByIdentifier ---- */
static reply read_data(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint8_t *tx = srv->cfg.tx_buf;
    uint16_t cap = srv->cfg.tx_cap;
    uint16_t out = 1U;
    uint16_t count;
    uint16_t i;
    bool any = false;
    if ((len < 3U) || (((uint16_t)(len - 1U) % 2U) != 0U)) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    count = (uint16_t)((uint16_t)(len - 1U) / 2U);
    if (count > (uint16_t)HDC_UDS_RDBI_MAX_DIDS) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_RDBI);
    for (i = 0U; i < count; i++) {
        uint16_t at = (uint16_t)(1U + (uint16_t)(2U * i));
        uint16_t did = (uint16_t)(((uint16_t)req[at] << 8) | (uint16_t)req[at + 1U]);
        uint16_t value_len = 0U;
        uint8_t nrc;
        if ((uint16_t)(cap - out) < 3U) {
            return negative((uint8_t)HDC_UDS_NRC_RESPONSE_TOO_LONG);
        }
        if (did == (uint16_t)HDC_UDS_DID_ACTIVE_SESSION) {
            tx[out + 2U] = srv->session;
            value_len = 1U;
            nrc = (uint8_t)HDC_UDS_OK;
        } else if (srv->cfg.ops->read_did != NULL) {
            nrc = srv->cfg.ops->read_did(srv->cfg.ctx, did, &tx[out + 2U],
                                         (uint16_t)(cap - out - 2U), &value_len);
        } else {
            nrc = (uint8_t)HDC_UDS_NRC_OUT_OF_RANGE;
        }
        if (nrc == (uint8_t)HDC_UDS_OK) {
            if (value_len > (uint16_t)(cap - out - 2U)) {
                return negative((uint8_t)HDC_UDS_NRC_RESPONSE_TOO_LONG);
            }
            tx[out] = (uint8_t)(did >> 8);
            tx[out + 1U] = (uint8_t)(did & 0xFFU);
            out = (uint16_t)(out + 2U + value_len);
            any = true;
        } else if (nrc != (uint8_t)HDC_UDS_NRC_OUT_OF_RANGE) {
            return negative(nrc);
        } else {
            /* a DID this server does not have: left out (0x31 only if none is known) */
        }
    }
    if (!any) {
        return negative((uint8_t)HDC_UDS_NRC_OUT_OF_RANGE);
    }
    return positive(out);
}

/* ---- 0x27 SecurityAccess ---- */
static reply security_access(hdc_uds_server *srv, const uint8_t *req, uint16_t len, uint32_t now_ms)
{
    uint8_t sub;
    uint8_t nrc;
    uint8_t *tx = srv->cfg.tx_buf;
    if (len < 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    sub = (uint8_t)(req[1] & (uint8_t)SUBFUNCTION_MASK);
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_SECURITY);
    tx[1] = sub;
    if (sub == (uint8_t)SEED_REQUEST) {
        uint16_t seed_len = 0U;
        if (len != 2U) {
            return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
        }
        if (srv->delay_active) {
            return negative((uint8_t)HDC_UDS_NRC_DELAY_NOT_EXPIRED);
        }
        if (srv->unlocked) {
            /* already unlocked: a zero seed says so (ISO 14229-1 9.4.1) */
            (void)memset(&tx[2], 0, (size_t)HDC_UDS_SEED_MAX);
            return positive((uint16_t)(2U + (uint16_t)HDC_UDS_SEED_MAX));
        }
        nrc = srv->cfg.ops->security_seed(srv->cfg.ctx, (uint8_t)SECURITY_LEVEL, &tx[2],
                                          (uint16_t)HDC_UDS_SEED_MAX, &seed_len);
        if (nrc != (uint8_t)HDC_UDS_OK) {
            return negative(nrc);
        }
        if ((seed_len == 0U) || (seed_len > (uint16_t)HDC_UDS_SEED_MAX)) {
            return negative((uint8_t)HDC_UDS_NRC_CONDITIONS_NOT_CORRECT);
        }
        srv->seed_issued = true;
        return positive((uint16_t)(2U + seed_len));
    }
    if (sub == (uint8_t)KEY_SEND) {
        if (len < 3U) {
            return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
        }
        if (!srv->seed_issued) {
            return negative((uint8_t)HDC_UDS_NRC_REQUEST_SEQUENCE);
        }
        srv->seed_issued = false;   /* one key per seed */
        nrc = srv->cfg.ops->security_key(srv->cfg.ctx, (uint8_t)SECURITY_LEVEL, &req[2],
                                         (uint16_t)(len - 2U));
        if (nrc == (uint8_t)HDC_UDS_OK) {
            srv->unlocked = true;
            srv->failed_keys = 0U;
            return positive(2U);
        }
        if (nrc == (uint8_t)HDC_UDS_NRC_INVALID_KEY) {
            srv->failed_keys = (uint8_t)(srv->failed_keys + 1U);
            if (srv->failed_keys >= (uint8_t)HDC_UDS_SECURITY_ATTEMPTS) {
                srv->delay_active = true;
                srv->delay_start_ms = now_ms;
                srv->delay_ms = (uint32_t)HDC_UDS_SECURITY_DELAY_MS;
                return negative((uint8_t)HDC_UDS_NRC_EXCEEDED_ATTEMPTS);
            }
        }
        return negative(nrc);
    }
    return negative((uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED);
}

/* ---- 0x31 RoutineControl ---- */
static reply routine_control(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint16_t rid;
    if (len < 2U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    if ((req[1] & (uint8_t)SUBFUNCTION_MASK) != (uint8_t)ROUTINE_START) {
        return negative((uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED);
    }
    if (len < 4U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    rid = (uint16_t)(((uint16_t)req[2] << 8) | (uint16_t)req[3]);
    srv->pending_rid = rid;
    if ((rid == (uint16_t)HDC_UDS_ROUTINE_ERASE) && (srv->cfg.ops->erase != NULL)) {
        if (!srv->unlocked) {
            return negative((uint8_t)HDC_UDS_NRC_SECURITY_DENIED);
        }
        if (len != (uint16_t)ERASE_REQUEST_BYTES) {
            return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
        }
        if (req[4] != (uint8_t)ALFID_4_4) {
            return negative((uint8_t)HDC_UDS_NRC_OUT_OF_RANGE);
        }
        srv->pending_address = uds_get_u32(&req[5]);
        srv->pending_size = uds_get_u32(&req[9]);
        return pending();
    }
    if ((rid == (uint16_t)HDC_UDS_ROUTINE_CHECK) && (srv->cfg.ops->check != NULL)) {
        if (len != (uint16_t)CHECK_REQUEST_BYTES) {
            return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
        }
        return pending();
    }
    return negative((uint8_t)HDC_UDS_NRC_OUT_OF_RANGE);
}

/* ---- 0x34 RequestDownload ---- */
static reply request_download(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint8_t nrc;
    uint8_t *tx = srv->cfg.tx_buf;
    uint32_t size_bytes;
    uint32_t addr_bytes;
    if (len < 3U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    addr_bytes = (uint32_t)req[2] & 0x0FU;
    size_bytes = (uint32_t)req[2] >> 4;
    if ((addr_bytes == 0U) || (size_bytes == 0U) ||
        ((uint32_t)len != (3U + addr_bytes + size_bytes))) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    if (!srv->unlocked) {
        return negative((uint8_t)HDC_UDS_NRC_SECURITY_DENIED);
    }
    if ((req[1] != (uint8_t)DFI_PLAIN) || (req[2] != (uint8_t)ALFID_4_4)) {
        return negative((uint8_t)HDC_UDS_NRC_OUT_OF_RANGE);
    }
    nrc = srv->cfg.ops->download_begin(srv->cfg.ctx, uds_get_u32(&req[3]), uds_get_u32(&req[7]));
    if (nrc != (uint8_t)HDC_UDS_OK) {
        return negative(nrc);
    }
    srv->download_open = true;
    srv->block_seen = false;
    srv->last_counter = 0U;
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_REQUEST_DOWNLOAD);
    tx[1] = (uint8_t)LFID_2;
    tx[2] = (uint8_t)(srv->cfg.max_block_length >> 8);
    tx[3] = (uint8_t)(srv->cfg.max_block_length & 0xFFU);
    return positive(4U);
}

/* ---- 0x36 TransferData ---- */
static reply transfer_data(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    uint8_t counter;
    uint8_t expected;
    uint8_t *tx = srv->cfg.tx_buf;
    if ((len < 2U) || (len > srv->cfg.max_block_length)) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    if (!srv->download_open) {
        return negative((uint8_t)HDC_UDS_NRC_REQUEST_SEQUENCE);
    }
    counter = req[1];
    tx[0] = positive_sid((uint8_t)HDC_UDS_SID_TRANSFER_DATA);
    tx[1] = counter;
    if (srv->block_seen && (counter == srv->last_counter)) {
        return positive(2U);   /* the tester repeats a block whose answer it lost: no rewrite */
    }
    expected = srv->block_seen ? (uint8_t)(srv->last_counter + 1U) : 1U;   /* 0xFF -> 0x00 */
    if (counter != expected) {
        return negative((uint8_t)HDC_UDS_NRC_WRONG_BLOCK_COUNTER);
    }
    if (len < 3U) {
        return negative((uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH);
    }
    return pending();   /* run as a step: the first one verifies the header (0x78 first) */
}

/* ---- 0x37 RequestTransferExit ---- */
static reply transfer_exit(const hdc_uds_server *srv)
{
    if (!srv->download_open) {
        return negative((uint8_t)HDC_UDS_NRC_REQUEST_SEQUENCE);
    }
    return pending();
}

static bool programming_service(uint8_t sid)
{
    return (sid == (uint8_t)HDC_UDS_SID_SECURITY) || (sid == (uint8_t)HDC_UDS_SID_ROUTINE) ||
           (sid == (uint8_t)HDC_UDS_SID_REQUEST_DOWNLOAD) ||
           (sid == (uint8_t)HDC_UDS_SID_TRANSFER_DATA) || (sid == (uint8_t)HDC_UDS_SID_TRANSFER_EXIT);
}

static bool service_supported(const hdc_uds_server *srv, uint8_t sid)
{
    const hdc_uds_ops *ops = srv->cfg.ops;
    bool yes;
    switch (sid) {
    case HDC_UDS_SID_DSC:
    case HDC_UDS_SID_ECU_RESET:
    case HDC_UDS_SID_RDBI:
    case HDC_UDS_SID_TESTER_PRESENT:
        yes = true;
        break;
    case HDC_UDS_SID_SECURITY:
        yes = (ops->security_seed != NULL) && (ops->security_key != NULL);
        break;
    case HDC_UDS_SID_ROUTINE:
        yes = (ops->erase != NULL) || (ops->check != NULL);
        break;
    case HDC_UDS_SID_REQUEST_DOWNLOAD:
    case HDC_UDS_SID_TRANSFER_DATA:
    case HDC_UDS_SID_TRANSFER_EXIT:
        yes = download_supported(srv);
        break;
    default:
        yes = false;
        break;
    }
    return yes;
}

static reply dispatch(hdc_uds_server *srv, const uint8_t *req, uint16_t len, bool functional,
                      uint32_t now_ms)
{
    uint8_t sid = req[0];
    reply r;
    if (functional && (sid != (uint8_t)HDC_UDS_SID_DSC) && (sid != (uint8_t)HDC_UDS_SID_RDBI) &&
        (sid != (uint8_t)HDC_UDS_SID_TESTER_PRESENT)) {
        return none();   /* not a functional service here: silence, as for 0x11 */
    }
    if (!service_supported(srv, sid)) {
        return negative((uint8_t)HDC_UDS_NRC_SERVICE_NOT_SUPPORTED);
    }
    if (programming_service(sid) && (srv->session != (uint8_t)HDC_UDS_SESSION_PROGRAMMING)) {
        return negative((uint8_t)HDC_UDS_NRC_SERVICE_NOT_IN_SESSION);
    }
    switch (sid) {
    case HDC_UDS_SID_DSC:
        r = session_control(srv, req, len);
        break;
    case HDC_UDS_SID_ECU_RESET:
        r = ecu_reset(srv, req, len);
        break;
    case HDC_UDS_SID_RDBI:
        r = read_data(srv, req, len);
        break;
    case HDC_UDS_SID_TESTER_PRESENT:
        r = tester_present(srv, req, len);
        break;
    case HDC_UDS_SID_SECURITY:
        r = security_access(srv, req, len, now_ms);
        break;
    case HDC_UDS_SID_ROUTINE:
        r = routine_control(srv, req, len);
        break;
    case HDC_UDS_SID_REQUEST_DOWNLOAD:
        r = request_download(srv, req, len);
        break;
    case HDC_UDS_SID_TRANSFER_DATA:
        r = transfer_data(srv, req, len);
        break;
    default:   /* HDC_UDS_SID_TRANSFER_EXIT: service_supported admitted nothing else */
        r = transfer_exit(srv);
        break;
    }
    return r;
}

/* No NRC 0x11, 0x12, 0x31, 0x7E, 0x7F to a functional request (ISO 14229-1 7.5). */
static bool suppressed_for_functional(uint8_t nrc)
{
    return (nrc == (uint8_t)HDC_UDS_NRC_SERVICE_NOT_SUPPORTED) ||
           (nrc == (uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED) ||
           (nrc == (uint8_t)HDC_UDS_NRC_OUT_OF_RANGE) ||
           (nrc == (uint8_t)HDC_UDS_NRC_SUBFUNCTION_NOT_IN_SESSION) ||
           (nrc == (uint8_t)HDC_UDS_NRC_SERVICE_NOT_IN_SESSION);
}

static void send_negative(hdc_uds_server *srv, uint8_t sid, uint8_t nrc, uint32_t now_ms)
{
    uint8_t *tx = srv->cfg.tx_buf;
    tx[0] = (uint8_t)HDC_UDS_SID_NEGATIVE;
    tx[1] = sid;
    tx[2] = nrc;
    if (nrc != (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING) {
        srv->counters.negative = uds_count_up(srv->counters.negative);
    }
    (void)hdc_isotp_send(&srv->tp, tx, 3U, now_ms);
}

/* Answer a finished request and let the address receive again. */
static void uds_finish(hdc_uds_server *srv, uint8_t sid, bool functional, reply r, uint32_t now_ms)
{
    if (r.kind == REPLY_POSITIVE) {
        (void)hdc_isotp_send(&srv->tp, srv->cfg.tx_buf, r.len, now_ms);
    } else if (r.kind == REPLY_NEGATIVE) {
        if (functional && suppressed_for_functional(r.nrc)) {
            srv->counters.suppressed = uds_count_up(srv->counters.suppressed);
        } else {
            send_negative(srv, sid, r.nrc, now_ms);
        }
    } else {
        /* REPLY_NONE: nothing to send */
    }
    hdc_isotp_release(&srv->tp, functional);
    srv->s3_start_ms = now_ms;
}

/* One step of the long request held in the reception buffer. */
static reply run_pending(hdc_uds_server *srv, const uint8_t *req, uint16_t len)
{
    const hdc_uds_ops *ops = srv->cfg.ops;
    uint8_t *tx = srv->cfg.tx_buf;
    uint8_t nrc;
    reply r;
    if (srv->pending_sid == (uint8_t)HDC_UDS_SID_ROUTINE) {
        tx[0] = positive_sid((uint8_t)HDC_UDS_SID_ROUTINE);
        tx[1] = (uint8_t)ROUTINE_START;
        tx[2] = (uint8_t)(srv->pending_rid >> 8);
        tx[3] = (uint8_t)(srv->pending_rid & 0xFFU);
        if (srv->pending_rid == (uint16_t)HDC_UDS_ROUTINE_ERASE) {
            /* an erase ends any download: the target's bytes are gone */
            srv->download_open = false;
            nrc = ops->erase(srv->cfg.ctx, srv->pending_address, srv->pending_size);
            r = (nrc == (uint8_t)HDC_UDS_OK) ? positive(4U) : negative(nrc);
        } else {
            uint8_t status = 0U;
            nrc = ops->check(srv->cfg.ctx, &status);
            tx[4] = status;
            r = (nrc == (uint8_t)HDC_UDS_OK) ? positive(5U) : negative(nrc);
        }
    } else if (srv->pending_sid == (uint8_t)HDC_UDS_SID_TRANSFER_DATA) {
        nrc = ops->download_block(srv->cfg.ctx, &req[2], (uint16_t)(len - 2U));
        if (nrc == (uint8_t)HDC_UDS_OK) {
            srv->block_seen = true;
            srv->last_counter = req[1];
            tx[0] = positive_sid((uint8_t)HDC_UDS_SID_TRANSFER_DATA);
            tx[1] = req[1];
            r = positive(2U);
        } else {
            r = negative(nrc);
            if (nrc != (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING) {
                end_download(srv);   /* refused data ends the download (boot_update.h) */
            }
        }
    } else {
        nrc = ops->download_end(srv->cfg.ctx);
        if (nrc == (uint8_t)HDC_UDS_OK) {
            srv->download_open = false;
            tx[0] = positive_sid((uint8_t)HDC_UDS_SID_TRANSFER_EXIT);
            r = positive(1U);
        } else {
            r = negative(nrc);
            if ((nrc != (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING) &&
                (nrc != (uint8_t)HDC_UDS_NRC_REQUEST_SEQUENCE)) {
                end_download(srv);   /* 0x24 (not all bytes yet) leaves it open */
            }
        }
    }
    return r;
}

/* One pass of a long request. run_first: run the op before any 0x78 (a later TransferData
 * block, one page's programming); a 0x78 goes out only if the op says it is not finished. */
static void step_pending(hdc_uds_server *srv, bool run_first, uint32_t now_ms)
{
    const uint8_t *req = NULL;
    uint16_t len = 0U;
    bool functional = false;
    reply r;
    if (!hdc_isotp_message(&srv->tp, &req, &len, &functional)) {
        srv->pending = false;   /* cannot happen: the request is held until it is answered */
        return;
    }
    if (((!srv->pending_78_sent) && (!run_first)) ||
        (srv->pending_78_sent &&
         ((uint32_t)(now_ms - srv->pending_78_ms) >= ((uint32_t)srv->cfg.p2_star_ms / 2U)))) {
        /* responsePending first, or again before the tester's P2* runs out */
        send_negative(srv, srv->pending_sid, (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING, now_ms);
        srv->pending_78_sent = true;
        srv->pending_78_ms = now_ms;
        return;
    }
    r = run_pending(srv, req, len);
    if ((r.kind == REPLY_NEGATIVE) && (r.nrc == (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING)) {
        if (!srv->pending_78_sent) {
            send_negative(srv, srv->pending_sid, (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING, now_ms);
            srv->pending_78_sent = true;
            srv->pending_78_ms = now_ms;
        }
        return;   /* not finished: called again in the next pass */
    }
    srv->pending = false;
    uds_finish(srv, srv->pending_sid, srv->pending_functional, r, now_ms);
}

static void fire(hdc_uds_server *srv, uint8_t event)
{
    if (srv->cfg.ops->event != NULL) {
        srv->cfg.ops->event(srv->cfg.ctx, (hdc_uds_event)event);
    }
}

void hdc_uds_server_poll(hdc_uds_server *srv, uint32_t now_ms)
{
    const uint8_t *req = NULL;
    uint16_t len = 0U;
    bool functional = false;
    reply r;
    if (srv == NULL) {
        return;
    }
    hdc_isotp_tick(&srv->tp, now_ms);
    if (srv->delay_active && ((uint32_t)(now_ms - srv->delay_start_ms) >= srv->delay_ms)) {
        srv->delay_active = false;
        if (srv->failed_keys >= (uint8_t)HDC_UDS_SECURITY_ATTEMPTS) {
            srv->failed_keys = 0U;
        }
    }
    if (hdc_isotp_tx_busy(&srv->tp)) {
        srv->s3_start_ms = now_ms;   /* an answer still going out keeps the session */
        return;
    }
    if (srv->event != 0U) {
        uint8_t event = srv->event;
        srv->event = 0U;
        fire(srv, event);
        return;
    }
    if (srv->pending) {
        step_pending(srv, false, now_ms);
        return;
    }
    if ((srv->session != (uint8_t)HDC_UDS_SESSION_DEFAULT) &&
        ((uint32_t)(now_ms - srv->s3_start_ms) >= (uint32_t)srv->cfg.s3_ms) &&
        hdc_isotp_rx_idle(&srv->tp)) {
        srv->session = (uint8_t)HDC_UDS_SESSION_DEFAULT;
        relock(srv);
        srv->counters.s3_timeouts = uds_count_up(srv->counters.s3_timeouts);
        fire(srv, (uint8_t)HDC_UDS_EVENT_SESSION_TIMEOUT);
        return;
    }
    if (!hdc_isotp_message(&srv->tp, &req, &len, &functional)) {
        return;
    }
    srv->counters.requests = uds_count_up(srv->counters.requests);
    srv->s3_start_ms = now_ms;
    r = dispatch(srv, req, len, functional, now_ms);
    if (r.kind == REPLY_PENDING) {
        srv->pending = true;
        srv->pending_functional = functional;
        srv->pending_sid = req[0];
        srv->pending_78_sent = false;
        srv->pending_78_ms = now_ms;
        /* The 0x78 goes out at once (well within P2); the op's steps follow, one per poll.
         * Only the first block of a download (header check: Ed25519) is long; later blocks
         * are one page's programming and run at once, without a 0x78. */
        step_pending(srv, (req[0] == (uint8_t)HDC_UDS_SID_TRANSFER_DATA) && srv->block_seen, now_ms);
        return;
    }
    uds_finish(srv, req[0], functional, r, now_ms);
}
