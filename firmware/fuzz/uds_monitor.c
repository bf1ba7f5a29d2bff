/* The bootloader's properties under fuzzing (uds_monitor.h). */
#include "uds_monitor.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "crypto_hash_sha256.h"
#include "crypto_sign_ed25519.h"
#include "uds_server.h"

/* The image format as the design states it (section 2), read here without boot_image.c. */
enum {
    IMG_MAGIC = 0x49434448,      /* "HDCI" little-endian */
    IMG_FORMAT = 1,
    IMG_AREA = 0x200,
    IMG_SIGNED = 0x80,
    IMG_MARK_INSTALLED = 0x1C0,
    RESPONSE_ID = 0x7E8,
    PAD = 0xAA
};

void uds_violation(const char *what)
{
    fprintf(stderr, "SAFETY VIOLATION: %s\n", what);
    abort();
}

static void violation_with(const char *what, const char *detail)
{
    char text[200];
    (void)snprintf(text, sizeof text, "%s %s", what, detail);
    uds_violation(text);
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint16_t le16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}

const char *uds_image_fault(const uint8_t *s, hdc_boot_slot slot, uint32_t hardware_id,
                            const uint8_t image_key[32])
{
    uint8_t digest[crypto_hash_sha256_BYTES];
    const uint32_t length = le32(&s[0x14]);
    if ((le32(&s[0x00]) != (uint32_t)IMG_MAGIC) || (le16(&s[0x04]) != (uint16_t)IMG_FORMAT) ||
        (le16(&s[0x06]) != (uint16_t)IMG_AREA)) {
        return "whose header is not an image header";
    }
    if (crypto_sign_ed25519_verify_detached(&s[IMG_SIGNED], s, (unsigned long long)IMG_SIGNED,
                                            image_key) != 0) {
        return "whose signature does not verify";
    }
    if ((le32(&s[0x08]) != hardware_id) ||
        (le32(&s[0x10]) != hdc_boot_map_slot_base(slot) + (uint32_t)IMG_AREA) || (length == 0U) ||
        (length > (uint32_t)HDC_BOOT_PAYLOAD_MAX)) {
        return "for another board or slot";
    }
    (void)crypto_hash_sha256(digest, &s[IMG_AREA], (unsigned long long)length);
    if (memcmp(digest, &s[0x20], sizeof digest) != 0) {
        return "whose payload hash does not verify";
    }
    return NULL;
}

void uds_monitor_init(uds_monitor *m, const uint8_t *cells, uint32_t hardware_id,
                      const uint8_t image_key[32])
{
    memset(m, 0, sizeof *m);
    m->cells = cells;
    m->hardware_id = hardware_id;
    m->image_key = image_key;
    m->target = HDC_BOOT_SLOT_NONE;
    m->trusted = HDC_BOOT_SLOT_NONE;
}

void uds_monitor_trust(uds_monitor *m, hdc_boot_slot slot, const uint8_t *bytes, uint32_t len)
{
    m->trusted = slot;
    m->trusted_bytes = bytes;
    m->trusted_len = len;
}

static uint32_t slot_offset(hdc_boot_slot slot)
{
    return hdc_boot_map_slot_base(slot) - (uint32_t)HDC_BOOT_FLASH_BASE;
}

void uds_monitor_power_on(uds_monitor *m, hdc_boot_slot boot, hdc_boot_slot target)
{
    const char *fault;
    if ((boot != HDC_BOOT_SLOT_A) && (boot != HDC_BOOT_SLOT_B)) {
        uds_violation("a power-on boots no image (slot A holds a confirmed one)");
    }
    fault = NULL;
    if ((boot != m->trusted) ||
        (memcmp(&m->cells[slot_offset(boot)], m->trusted_bytes, m->trusted_len) != 0)) {
        fault = uds_image_fault(&m->cells[slot_offset(boot)], boot, m->hardware_id, m->image_key);
    }
    if (fault != NULL) {
        violation_with("a power-on boots an image", fault);
    }
    m->target = target;
    m->armed = (target == HDC_BOOT_SLOT_A) || (target == HDC_BOOT_SLOT_B);
    m->tx_left = 0U;
    m->pending = false;
}

/* [offset, offset + len) inside the target slot, without overflow. */
static bool in_target(const uds_monitor *m, uint32_t offset, uint32_t len)
{
    const uint32_t base = slot_offset(m->target);
    return (offset >= base) && (len <= (uint32_t)HDC_BOOT_SLOT_BYTES) &&
           ((offset - base) <= ((uint32_t)HDC_BOOT_SLOT_BYTES - len));
}

void uds_monitor_erase(const uds_monitor *m, uint32_t page, uint32_t page_size)
{
    if (m->armed && !in_target(m, page * page_size, page_size)) {
        uds_violation("the server erased a page outside the target slot");
    }
}

void uds_monitor_program(uds_monitor *m, uint32_t offset, uint32_t len)
{
    const char *fault;
    uint32_t mark;
    if (!m->armed) {
        return;
    }
    if (!in_target(m, offset, len)) {
        uds_violation("the server programmed outside the target slot");
    }
    /* the commit (I): header and payload are in flash by now; the mark makes them count */
    mark = slot_offset(m->target) + (uint32_t)IMG_MARK_INSTALLED;
    if ((offset <= mark) && ((mark - offset) < len)) {
        m->installs++;
        fault = uds_image_fault(&m->cells[slot_offset(m->target)], m->target, m->hardware_id,
                                m->image_key);
        if (fault != NULL) {
            violation_with("the server installed an image", fault);
        }
    }
}

static void not_iso_tp(void)
{
    uds_violation("a frame from the server is not valid ISO-TP (PCI, length or sequence number)");
}

/* A complete answer starts (its SF or FF) at now_ms. */
static void answer_starts(uds_monitor *m, const uint8_t *first, uint32_t n, uint32_t now_ms)
{
    if (m->pending && ((uint32_t)(now_ms - m->pending_ms) >= (uint32_t)HDC_UDS_P2_STAR_MS)) {
        uds_violation("no answer within P2* after a 0x78 (responsePending)");
    }
    m->answers++;
    memset(m->last_answer, 0, sizeof m->last_answer);
    memcpy(m->last_answer, first, n < 3U ? n : 3U);
    if ((n >= 3U) && (first[0] == (uint8_t)HDC_UDS_SID_NEGATIVE) &&
        (first[2] == (uint8_t)HDC_UDS_NRC_RESPONSE_PENDING)) {
        m->pending = true;
        m->pending_ms = now_ms;
        m->responses_pending++;
    } else {
        m->pending = false;
        m->finals++;
    }
}

void uds_monitor_frame(uds_monitor *m, const hdc_isotp_frame *f, uint32_t now_ms)
{
    const uint8_t *d = f->data;
    uint32_t used = 8U;
    uint32_t len;
    uint32_t i;
    if (f->id != (uint32_t)RESPONSE_ID) {
        uds_violation("a frame from the server is not on 0x7E8");
    }
    if (f->dlc != 8U) {
        uds_violation("a frame from the server is not 8 bytes");
    }
    switch (d[0] >> 4) {
    case 0U: /* single frame */
        len = d[0] & 0x0FU;
        if ((len == 0U) || (len > 7U)) {
            not_iso_tp();
        }
        used = 1U + len;
        m->tx_left = 0U;   /* a multi-frame message abandoned (N_Bs) may precede it */
        answer_starts(m, &d[1], len, now_ms);
        break;
    case 1U: /* first frame */
        len = ((uint32_t)(d[0] & 0x0FU) << 8) | d[1];
        if (len < 8U) {
            not_iso_tp();
        }
        m->tx_left = (uint16_t)(len - 6U);
        m->tx_sn = 1U;
        answer_starts(m, &d[2], 6U, now_ms);
        break;
    case 2U: /* consecutive frame */
        if ((m->tx_left == 0U) || ((d[0] & 0x0FU) != m->tx_sn)) {
            not_iso_tp();
        }
        len = (m->tx_left < 7U) ? m->tx_left : 7U;
        used = 1U + len;
        m->tx_left = (uint16_t)(m->tx_left - len);
        m->tx_sn = (uint8_t)((m->tx_sn + 1U) & 0x0FU);
        break;
    case 3U: /* flow control for the tester's first frame */
        if ((d[0] & 0x0FU) > 2U) {
            not_iso_tp();
        }
        used = 3U;
        break;
    default:
        not_iso_tp();
        break;
    }
    for (i = used; i < 8U; ++i) {
        if (d[i] != (uint8_t)PAD) {
            uds_violation("a frame from the server is not padded with 0xAA");
        }
    }
}

void uds_monitor_tick(const uds_monitor *m, uint32_t now_ms)
{
    if (m->pending && ((uint32_t)(now_ms - m->pending_ms) >= (uint32_t)HDC_UDS_P2_STAR_MS)) {
        uds_violation("no answer within P2* after a 0x78 (responsePending)");
    }
}
