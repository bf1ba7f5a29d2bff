/* The bootloader's UDS profile (boot_uds.h). */
#include "boot_uds.h"

#include <stddef.h>
#include <string.h>

enum {
    FINGERPRINT_BYTES = 8,
    U32_BYTES = 4
};

static void boot_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)((v >> 16) & 0xFFU);
    p[2] = (uint8_t)((v >> 8) & 0xFFU);
    p[3] = (uint8_t)(v & 0xFFU);
}

static uint8_t boot_copy_value(uint8_t *dst, uint16_t cap, const uint8_t *src, uint16_t n,
                          uint16_t *len)
{
    if (cap < n) {
        return (uint8_t)HDC_UDS_NRC_RESPONSE_TOO_LONG;
    }
    (void)memcpy(dst, src, (size_t)n);
    *len = n;
    return (uint8_t)HDC_UDS_OK;
}

static uint8_t boot_read_did(void *ctx, uint16_t did, uint8_t *dst, uint16_t cap, uint16_t *len)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    uint8_t value[HDC_BOOT_STATE_DID_BYTES];
    uint8_t nrc;
    hdc_boot_slot boot = bu->cfg.decision.boot;
    (void)memset(value, 0, sizeof value);
    switch (did) {
    case HDC_UDS_DID_BOOT_VERSION:
        nrc = boot_copy_value(dst, cap, bu->cfg.boot_version, (uint16_t)HDC_UDS_VERSION_BYTES, len);
        break;
    case HDC_UDS_DID_SW_VERSION:
        /* the bootloader runs no image: the version of the one its decision boots, if any */
        if (((boot == HDC_BOOT_SLOT_A) || (boot == HDC_BOOT_SLOT_B)) &&
            bu->cfg.slots[boot].header_parsed) {
            (void)memcpy(value, bu->cfg.slots[boot].header.version, (size_t)HDC_UDS_VERSION_BYTES);
        }
        nrc = boot_copy_value(dst, cap, value, (uint16_t)HDC_UDS_VERSION_BYTES, len);
        break;
    case HDC_UDS_DID_HW_ID:
        boot_put_u32(value, bu->cfg.boot_cfg->hardware_id);
        nrc = boot_copy_value(dst, cap, value, (uint16_t)U32_BYTES, len);
        break;
    case HDC_UDS_DID_SERIAL:
        nrc = boot_copy_value(dst, cap, bu->cfg.serial, (uint16_t)HDC_UDS_SERIAL_BYTES, len);
        break;
    case HDC_UDS_DID_BOOT_STATE:
        bu->state.last_refusal = (uint8_t)bu->cfg.update->last_refusal;
        hdc_boot_state_encode(&bu->state, value);
        nrc = boot_copy_value(dst, cap, value, (uint16_t)HDC_BOOT_STATE_DID_BYTES, len);
        break;
    case HDC_UDS_DID_KEYS:
        nrc = boot_copy_value(dst, cap, bu->key_fingerprints, (uint16_t)HDC_UDS_KEYS_BYTES, len);
        break;
    default:
        nrc = (uint8_t)HDC_UDS_NRC_OUT_OF_RANGE;
        break;
    }
    return nrc;
}

static uint8_t op_security_seed(void *ctx, uint8_t level, uint8_t *dst, uint16_t cap,
                                uint16_t *len)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    uint8_t random[HDC_BOOT_SEED_RANDOM_BYTES];
    bool ok;
    if ((level != (uint8_t)HDC_BOOT_UNLOCK_LEVEL) || (cap < (uint16_t)HDC_BOOT_SEED_BYTES)) {
        return (uint8_t)HDC_UDS_NRC_CONDITIONS_NOT_CORRECT;
    }
    ok = bu->cfg.port.random(bu->cfg.port.ctx, random, (uint32_t)sizeof random);
    if (!ok) {
        return (uint8_t)HDC_UDS_NRC_CONDITIONS_NOT_CORRECT;   /* RNG failed its health check */
    }
    hdc_boot_security_seed(random, bu->cfg.serial, bu->cfg.boot_cfg->hardware_id, bu->seed);
    (void)memset(random, 0, sizeof random);
    (void)memcpy(dst, bu->seed, (size_t)HDC_BOOT_SEED_BYTES);
    *len = (uint16_t)HDC_BOOT_SEED_BYTES;
    return (uint8_t)HDC_UDS_OK;
}

static uint8_t op_security_key(void *ctx, uint8_t level, const uint8_t *key, uint16_t len)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    bool valid;
    if (len != (uint16_t)HDC_BOOT_UNLOCK_KEY_BYTES) {
        return (uint8_t)HDC_UDS_NRC_INCORRECT_LENGTH;
    }
    valid = hdc_boot_security_key_valid(bu->cfg.boot_cfg->keys->service_key, level, bu->seed, key,
                                        (uint32_t)len);
    (void)memset(bu->seed, 0, sizeof bu->seed);   /* one key per seed */
    return valid ? (uint8_t)HDC_UDS_OK : (uint8_t)HDC_UDS_NRC_INVALID_KEY;
}

static hdc_boot_state_slot *target_record(hdc_boot_uds *bu)
{
    hdc_boot_slot t = bu->cfg.update->target;
    return ((t == HDC_BOOT_SLOT_A) || (t == HDC_BOOT_SLOT_B)) ? &bu->state.slot[t] : NULL;
}

/* The long operations run as steps of boot_update (boot_update.h): the server calls the op
 * again, with the same arguments, for as long as it answers 0x78, one call per poll. The first
 * call starts the operation and, if it was queued (not refused), runs its first step. */
static uint8_t first_step(hdc_boot_update *u, hdc_boot_update_op op, uint8_t started)
{
    uint8_t nrc = started;
    if ((started == (uint8_t)HDC_BOOT_NRC_PENDING) && (hdc_boot_update_busy(u) == op)) {
        nrc = hdc_boot_update_step(u);
    }
    return nrc;
}

static uint8_t op_erase(void *ctx, uint32_t address, uint32_t size)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    hdc_boot_update *u = bu->cfg.update;
    uint8_t nrc;
    hdc_boot_state_slot *rec;
    if (hdc_boot_update_busy(u) == HDC_BOOT_UPDATE_OP_ERASE) {
        nrc = hdc_boot_update_step(u);
    } else {
        nrc = first_step(u, HDC_BOOT_UPDATE_OP_ERASE, hdc_boot_update_erase_start(u, address, size));
    }
    rec = target_record(bu);
    if ((rec != NULL) && ((nrc == (uint8_t)HDC_UDS_OK) ||
                          (nrc == (uint8_t)HDC_UDS_NRC_PROGRAMMING_FAILURE))) {
        /* the header page went first: from then on the target holds no image */
        (void)memset(rec, 0, sizeof *rec);
        rec->cls = (nrc == (uint8_t)HDC_UDS_OK) ? (uint8_t)HDC_BOOT_EMPTY : (uint8_t)HDC_BOOT_DAMAGED;
        rec->reason = (nrc == (uint8_t)HDC_UDS_OK) ? (uint8_t)HDC_BOOT_R_EMPTY : (uint8_t)HDC_BOOT_R_IO;
    }
    return nrc;
}

static uint8_t op_check(void *ctx, uint8_t *status)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    hdc_boot_update *u = bu->cfg.update;
    uint8_t nrc;
    hdc_boot_state_slot *rec;
    if (hdc_boot_update_busy(u) == HDC_BOOT_UPDATE_OP_CHECK) {
        nrc = hdc_boot_update_step(u);
    } else {
        nrc = first_step(u, HDC_BOOT_UPDATE_OP_CHECK, hdc_boot_update_check_start(u));
    }
    rec = target_record(bu);
    if (nrc == (uint8_t)HDC_UDS_OK) {
        *status = u->op_status;
        if (rec != NULL) {
            rec->reason = *status;
        }
    }
    return nrc;
}

static uint8_t op_download_begin(void *ctx, uint32_t address, uint32_t size)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    return hdc_boot_update_begin(bu->cfg.update, address, size);
}

static uint8_t op_download_block(void *ctx, const uint8_t *data, uint16_t len)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    return hdc_boot_update_block(bu->cfg.update, data, (uint32_t)len);
}

static uint8_t op_download_end(void *ctx)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    hdc_boot_update *u = bu->cfg.update;
    uint32_t sequence = u->next_sequence;
    uint8_t nrc;
    hdc_boot_state_slot *rec;
    if (hdc_boot_update_busy(u) == HDC_BOOT_UPDATE_OP_END) {
        nrc = hdc_boot_update_step(u);
    } else {
        nrc = first_step(u, HDC_BOOT_UPDATE_OP_END, hdc_boot_update_end_start(u));
    }
    rec = target_record(bu);
    if ((rec != NULL) && (nrc == (uint8_t)HDC_UDS_OK)) {
        rec->cls = (uint8_t)HDC_BOOT_VALID;
        rec->reason = (uint8_t)HDC_BOOT_OK;
        rec->marks = (uint8_t)HDC_BOOT_STATE_MARK_INSTALLED;
        rec->version_code = bu->cfg.update->header.version_code;
        rec->sequence = sequence;
    }
    return nrc;
}

static void op_download_abort(void *ctx)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    hdc_boot_update_abort(bu->cfg.update);
}

static void boot_event(void *ctx, hdc_uds_event event)
{
    hdc_boot_uds *bu = (hdc_boot_uds *)ctx;
    if (event == HDC_UDS_EVENT_RESET) {
        bu->cfg.port.reset(bu->cfg.port.ctx);
    } else if ((event == HDC_UDS_EVENT_SESSION_TIMEOUT) && (bu->cfg.port.session_timeout != NULL)) {
        bu->cfg.port.session_timeout(bu->cfg.port.ctx);
    } else {
        /* ENTER_PROGRAMMING is the application's; nothing else to do */
    }
}

bool hdc_boot_uds_init(hdc_boot_uds *bu, const hdc_boot_uds_config *cfg, uint32_t now_ms)
{
    hdc_uds_config scfg;
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    if ((bu == NULL) || (cfg == NULL)) {
        return false;
    }
    (void)memset(bu, 0, sizeof *bu);
    if ((cfg->port.random == NULL) || (cfg->port.reset == NULL) || (cfg->update == NULL) ||
        (cfg->boot_cfg == NULL) || (cfg->boot_cfg->keys == NULL)) {
        return false;
    }
    bu->cfg = *cfg;
    bu->ops.read_did = boot_read_did;
    bu->ops.security_seed = op_security_seed;
    bu->ops.security_key = op_security_key;
    bu->ops.erase = op_erase;
    bu->ops.check = op_check;
    bu->ops.download_begin = op_download_begin;
    bu->ops.download_block = op_download_block;
    bu->ops.download_end = op_download_end;
    bu->ops.download_abort = op_download_abort;
    bu->ops.event = boot_event;
    hdc_boot_state_from_decision(&cfg->decision, cfg->slots, HDC_BOOT_SLOT_NONE, cfg->programming,
                                 &bu->state);
    hdc_boot_sha256(cfg->boot_cfg->keys->image_key[0], (uint32_t)HDC_BOOT_ED25519_KEY_BYTES, digest);
    (void)memcpy(bu->key_fingerprints, digest, (size_t)FINGERPRINT_BYTES);
    hdc_boot_sha256(cfg->boot_cfg->keys->service_key, (uint32_t)HDC_BOOT_ED25519_KEY_BYTES, digest);
    (void)memcpy(&bu->key_fingerprints[FINGERPRINT_BYTES], digest, (size_t)FINGERPRINT_BYTES);
    hdc_uds_server_defaults(&scfg, HDC_UDS_PROFILE_BOOTLOADER, bu->rx_buf,
                            (uint16_t)sizeof bu->rx_buf, bu->tx_buf, (uint16_t)sizeof bu->tx_buf,
                            &bu->ops, bu);
    scfg.start_session = cfg->programming ? (uint8_t)HDC_UDS_SESSION_PROGRAMMING
                                          : (uint8_t)HDC_UDS_SESSION_DEFAULT;
    return hdc_uds_server_init(&bu->server, &scfg, now_ms);
}

bool hdc_boot_uds_receive(hdc_boot_uds *bu, const hdc_isotp_frame *frame, uint32_t now_ms)
{
    return (bu != NULL) && hdc_uds_server_receive(&bu->server, frame, now_ms);
}

void hdc_boot_uds_poll(hdc_boot_uds *bu, uint32_t now_ms)
{
    if (bu != NULL) {
        hdc_uds_server_poll(&bu->server, now_ms);
    }
}

bool hdc_boot_uds_pop_frame(hdc_boot_uds *bu, uint32_t now_ms, hdc_isotp_frame *out)
{
    return (bu != NULL) && hdc_uds_server_pop_frame(&bu->server, now_ms, out);
}

uint8_t hdc_boot_uds_session(const hdc_boot_uds *bu)
{
    return (bu == NULL) ? (uint8_t)HDC_UDS_SESSION_DEFAULT : hdc_uds_server_session(&bu->server);
}
