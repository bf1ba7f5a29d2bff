/* Image header parse and check, slot classification from flash, marks (see boot_image.h). */
#include "boot_image.h"

#include <stddef.h>
#include <string.h>

enum {
    HASH_CHUNK = 256,              /* stack buffer of the streaming hash */
    KICK_EVERY_CHUNKS = 16         /* kick every 4 KiB hashed */
};

/* The values the mark writers program (boot_slots.c uses the same bytes). */
static const uint8_t CONFIRMED_VALUE[HDC_BOOT_MARK_BYTES] = { 'C', 'O', 'N', 'F', 'I', 'R', 'M', 'D' };
static const uint8_t TRIED_VALUE[HDC_BOOT_MARK_BYTES] = { 'T', 'R', 'I', 'E', 'D', 'I', 'M', 'G' };

static uint32_t image_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint16_t image_u16le(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}

static uint32_t bits_differing(uint32_t v)
{
    uint32_t n = 0U;
    uint32_t x = v;
    while (x != 0U) {
        x &= x - 1U;
        n++;
    }
    return n;
}

static bool all_erased(const uint8_t *p, uint32_t len)
{
    uint32_t i;
    bool erased = true;
    for (i = 0U; i < len; ++i) {
        if (p[i] != 0xFFU) {
            erased = false;
        }
    }
    return erased;
}

static bool all_zero(const uint8_t *p, uint32_t len)
{
    uint32_t i;
    bool zero = true;
    for (i = 0U; i < len; ++i) {
        if (p[i] != 0U) {
            zero = false;
        }
    }
    return zero;
}

uint16_t hdc_boot_crc16(const uint8_t *data, uint32_t len)
{
    uint16_t crc = 0xFFFFU;
    uint32_t i;
    uint32_t b;
    if (data == NULL) {
        return crc;
    }
    for (i = 0U; i < len; ++i) {
        crc = (uint16_t)(crc ^ (uint16_t)((uint16_t)data[i] << 8));
        for (b = 0U; b < 8U; ++b) {
            if ((crc & 0x8000U) != 0U) {
                crc = (uint16_t)((uint16_t)(crc << 1) ^ 0x1021U);
            } else {
                crc = (uint16_t)(crc << 1);
            }
        }
    }
    return crc;
}

bool hdc_boot_seq_newer(uint32_t a, uint32_t b)
{
    uint32_t d = a - b;
    return (d != 0U) && (d < 0x80000000UL);
}

void hdc_boot_mark_installed_bytes(uint32_t sequence, uint8_t out[HDC_BOOT_MARK_BYTES])
{
    uint16_t crc;
    if (out == NULL) {
        return;
    }
    out[0] = (uint8_t)'I';
    out[1] = (uint8_t)'N';
    out[2] = (uint8_t)(sequence & 0xFFU);
    out[3] = (uint8_t)((sequence >> 8) & 0xFFU);
    out[4] = (uint8_t)((sequence >> 16) & 0xFFU);
    out[5] = (uint8_t)((sequence >> 24) & 0xFFU);
    crc = hdc_boot_crc16(out, 6U);
    out[6] = (uint8_t)(crc & 0xFFU);
    out[7] = (uint8_t)(crc >> 8);
}

void hdc_boot_mark_value(hdc_boot_mark_kind kind, uint8_t out[HDC_BOOT_MARK_BYTES])
{
    if (out != NULL) {
        if (kind == HDC_BOOT_MARK_KIND_CONFIRMED) {
            (void)memcpy(out, CONFIRMED_VALUE, sizeof(CONFIRMED_VALUE));
        } else {
            (void)memcpy(out, TRIED_VALUE, sizeof(TRIED_VALUE));
        }
    }
}

uint32_t hdc_boot_key_id(const uint8_t key[HDC_BOOT_ED25519_KEY_BYTES])
{
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    if (key == NULL) {
        return 0U;
    }
    hdc_boot_sha256(key, (uint32_t)HDC_BOOT_ED25519_KEY_BYTES, digest);
    return image_u32le(digest);
}

const uint8_t *hdc_boot_image_key(const hdc_boot_keys *keys, uint32_t key_id)
{
    const uint8_t *found = NULL;
    uint32_t i;
    if (keys != NULL) {
        for (i = 0U; (i < keys->image_key_count) && (i < (uint32_t)HDC_BOOT_IMAGE_KEY_SLOTS); ++i) {
            if ((found == NULL) && (hdc_boot_key_id(keys->image_key[i]) == key_id)) {
                found = keys->image_key[i];
            }
        }
    }
    return found;
}

hdc_boot_reason hdc_boot_header_parse(const uint8_t *bytes, uint32_t len, hdc_boot_header *out)
{
    hdc_boot_reason r = HDC_BOOT_OK;
    if (out == NULL) {
        return HDC_BOOT_R_LENGTH;
    }
    (void)memset(out, 0, sizeof(*out));
    if ((bytes == NULL) || (len < (uint32_t)HDC_BOOT_HEADER_BYTES)) {
        return HDC_BOOT_R_LENGTH;
    }
    out->magic = image_u32le(&bytes[0x000]);
    out->format = image_u16le(&bytes[0x004]);
    out->area_size = image_u16le(&bytes[0x006]);
    out->hardware_id = image_u32le(&bytes[0x008]);
    out->flags = image_u32le(&bytes[0x00C]);
    out->load_address = image_u32le(&bytes[0x010]);
    out->payload_length = image_u32le(&bytes[0x014]);
    out->version_code = image_u32le(&bytes[0x018]);
    out->key_id = image_u32le(&bytes[0x01C]);
    (void)memcpy(out->payload_sha256, &bytes[0x020], sizeof(out->payload_sha256));
    (void)memcpy(out->version, &bytes[0x040], sizeof(out->version));
    (void)memcpy(out->reserved, &bytes[0x060], sizeof(out->reserved));
    (void)memcpy(out->signature, &bytes[HDC_BOOT_SIGNATURE_OFFSET], sizeof(out->signature));
    if (out->magic != (uint32_t)HDC_BOOT_MAGIC) {
        r = (bits_differing(out->magic ^ (uint32_t)HDC_BOOT_MAGIC) > (uint32_t)HDC_BOOT_MAGIC_TOLERANCE_BITS)
            ? HDC_BOOT_R_EMPTY : HDC_BOOT_R_MAGIC;
    } else if ((out->format != (uint16_t)HDC_BOOT_HEADER_FORMAT)
               || (out->area_size != (uint16_t)HDC_BOOT_HEADER_AREA_BYTES)
               || ((out->flags & ~(uint32_t)HDC_BOOT_FLAG_SLOT_LINKED) != 0U)
               || !all_zero(out->reserved, (uint32_t)HDC_BOOT_HEADER_RESERVED_BYTES)) {
        /* unknown flags or a used reserved field mean a newer format we cannot honour */
        r = HDC_BOOT_R_FORMAT;
    } else {
        r = HDC_BOOT_OK;
    }
    return r;
}

/* The signature over the signed bytes, with the key the header names. */
static hdc_boot_reason check_signature(const uint8_t *bytes, const hdc_boot_header *h,
                                       const hdc_boot_config *cfg)
{
    hdc_boot_reason r = HDC_BOOT_OK;
    const uint8_t *key = hdc_boot_image_key(cfg->keys, h->key_id);
    if (key == NULL) {
        r = HDC_BOOT_R_KEY;
    } else if (!hdc_boot_ed25519_verify(h->signature, bytes, (uint32_t)HDC_BOOT_SIGNED_BYTES, key)) {
        r = HDC_BOOT_R_SIGNATURE;
    } else {
        r = HDC_BOOT_OK;
    }
    return r;
}

hdc_boot_reason hdc_boot_header_check(const uint8_t *bytes, uint32_t len, hdc_boot_slot slot,
                                      const hdc_boot_config *cfg, hdc_boot_header *out)
{
    hdc_boot_reason r = hdc_boot_header_parse(bytes, len, out);
    if (r != HDC_BOOT_OK) {
        return r;
    }
    if (cfg == NULL) {
        r = HDC_BOOT_R_KEY;
    } else if (out->hardware_id != cfg->hardware_id) {
        r = HDC_BOOT_R_HARDWARE;
    } else if ((slot == HDC_BOOT_SLOT_NONE) || (out->load_address != hdc_boot_map_load_address(slot))) {
        r = HDC_BOOT_R_LOAD_ADDRESS;
    } else if ((out->payload_length == 0U) || (out->payload_length > (uint32_t)HDC_BOOT_PAYLOAD_MAX)) {
        r = HDC_BOOT_R_LENGTH;
    } else {
        r = check_signature(bytes, out, cfg);
    }
    return r;
}

static hdc_boot_reason reason_of_read(int result)
{
    return (result == (int)HDC_FLASH_E_ECC) ? HDC_BOOT_R_ECC : HDC_BOOT_R_IO;
}

/* SHA-256 of len bytes of the medium from offset, in chunks (kick between them). Returns
 * HDC_FLASH_OK or the medium's error (HDC_FLASH_E_ECC for an ECC double error). File-local:
 * the download hashes its read-back in steps (boot_update.h). */
static int hdc_boot_hash_flash(const hdc_flash *flash, const hdc_boot_config *cfg, uint32_t offset,
                               uint32_t len, uint8_t digest[HDC_BOOT_SHA256_BYTES])
{
    uint8_t chunk[HASH_CHUNK];
    hdc_boot_sha256_ctx h;
    uint32_t done = 0U;
    uint32_t chunks = 0U;
    uint32_t n;
    int result = (int)HDC_FLASH_OK;
    if ((flash == NULL) || (flash->ops == NULL) || (digest == NULL)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    hdc_boot_sha256_init(&h);
    while ((done < len) && (result == (int)HDC_FLASH_OK)) {
        n = (len - done);
        n = (n < (uint32_t)HASH_CHUNK) ? n : (uint32_t)HASH_CHUNK;
        result = flash->ops->read(flash->ctx, offset + done, chunk, n);
        if (result == (int)HDC_FLASH_OK) {
            hdc_boot_sha256_update(&h, chunk, n);
            done += n;
            chunks++;
            if (((chunks % (uint32_t)KICK_EVERY_CHUNKS) == 0U) && (cfg != NULL) && (cfg->kick != NULL)) {
                cfg->kick(cfg->kick_ctx);
            }
        }
    }
    hdc_boot_sha256_final(&h, digest);
    return result;
}

static hdc_boot_mark_state read_mark(const hdc_flash *flash, uint32_t offset, uint8_t value[HDC_BOOT_MARK_BYTES])
{
    hdc_boot_mark_state state = HDC_BOOT_MARK_UNREADABLE;
    if (flash->ops->read(flash->ctx, offset, value, (uint32_t)HDC_BOOT_MARK_BYTES) == (int)HDC_FLASH_OK) {
        state = all_erased(value, (uint32_t)HDC_BOOT_MARK_BYTES) ? HDC_BOOT_MARK_ERASED : HDC_BOOT_MARK_BAD;
    }
    return state;
}

static void classify_marks(const hdc_flash *flash, uint32_t base, hdc_boot_slot_info *out)
{
    uint8_t v[HDC_BOOT_MARK_BYTES];
    out->installed_mark = read_mark(flash, base + (uint32_t)HDC_BOOT_MARK_INSTALLED, v);
    if ((out->installed_mark == HDC_BOOT_MARK_BAD) && (v[0] == (uint8_t)'I') && (v[1] == (uint8_t)'N')
        && (hdc_boot_crc16(v, 6U) == image_u16le(&v[6]))) {
        out->installed_mark = HDC_BOOT_MARK_SET;
        out->sequence = image_u32le(&v[2]);
    }
    out->tried_mark = read_mark(flash, base + (uint32_t)HDC_BOOT_MARK_TRIED, v);
    if ((out->tried_mark == HDC_BOOT_MARK_BAD) && (memcmp(v, TRIED_VALUE, sizeof(TRIED_VALUE)) == 0)) {
        out->tried_mark = HDC_BOOT_MARK_SET;
    }
    out->confirmed_mark = read_mark(flash, base + (uint32_t)HDC_BOOT_MARK_CONFIRMED, v);
    if ((out->confirmed_mark == HDC_BOOT_MARK_BAD) && (memcmp(v, CONFIRMED_VALUE, sizeof(CONFIRMED_VALUE)) == 0)) {
        out->confirmed_mark = HDC_BOOT_MARK_SET;
    }
    /* a torn or unreadable tried mark was a trial all the same; only the exact constant confirms */
    out->tried = out->tried_mark != HDC_BOOT_MARK_ERASED;
    out->confirmed = out->confirmed_mark == HDC_BOOT_MARK_SET;
}

/* Class of a slot whose header check said r (not OK): FOREIGN needs a good signature. */
static hdc_boot_class class_of_refusal(hdc_boot_reason r, const uint8_t *bytes, const hdc_boot_header *h,
                                       const hdc_boot_config *cfg)
{
    hdc_boot_class cls = HDC_BOOT_DAMAGED;
    if (r == HDC_BOOT_R_EMPTY) {
        cls = HDC_BOOT_EMPTY;
    } else if (((r == HDC_BOOT_R_HARDWARE) || (r == HDC_BOOT_R_LOAD_ADDRESS)) && (cfg != NULL)
               && (check_signature(bytes, h, cfg) == HDC_BOOT_OK)) {
        cls = HDC_BOOT_FOREIGN;
    } else {
        cls = HDC_BOOT_DAMAGED;
    }
    return cls;
}

void hdc_boot_classify(const hdc_flash *flash, const hdc_boot_config *cfg, hdc_boot_slot slot,
                       hdc_boot_slot_info *out)
{
    uint8_t bytes[HDC_BOOT_HEADER_BYTES];
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    uint32_t base = 0U;
    int result;
    hdc_boot_reason r;
    if (out == NULL) {
        return;
    }
    (void)memset(out, 0, sizeof(*out));
    out->cls = HDC_BOOT_DAMAGED;
    out->reason = HDC_BOOT_R_IO;
    out->installed_mark = HDC_BOOT_MARK_UNREADABLE;
    out->tried_mark = HDC_BOOT_MARK_UNREADABLE;
    out->confirmed_mark = HDC_BOOT_MARK_UNREADABLE;
    if (!hdc_boot_map_fits(flash) || !hdc_boot_map_offset(hdc_boot_map_slot_base(slot), &base)
        || (slot == HDC_BOOT_SLOT_NONE)) {
        return;
    }
    classify_marks(flash, base, out);
    result = flash->ops->read(flash->ctx, base, bytes, (uint32_t)HDC_BOOT_HEADER_BYTES);
    if (result != (int)HDC_FLASH_OK) {
        out->reason = reason_of_read(result);
        return;
    }
    r = hdc_boot_header_check(bytes, (uint32_t)HDC_BOOT_HEADER_BYTES, slot, cfg, &out->header);
    out->header_parsed = (r != HDC_BOOT_R_EMPTY) && (r != HDC_BOOT_R_MAGIC) && (r != HDC_BOOT_R_LENGTH);
    if (r != HDC_BOOT_OK) {
        out->reason = r;
        out->cls = class_of_refusal(r, bytes, &out->header, cfg);
        return;
    }
    result = hdc_boot_hash_flash(flash, cfg, base + (uint32_t)HDC_BOOT_HEADER_AREA_BYTES,
                                 out->header.payload_length, digest);
    if (result != (int)HDC_FLASH_OK) {
        out->reason = reason_of_read(result);
    } else if (!hdc_boot_digest_equal(digest, out->header.payload_sha256, (uint32_t)HDC_BOOT_SHA256_BYTES)) {
        out->reason = HDC_BOOT_R_HASH;
    } else {
        out->cls = HDC_BOOT_VALID;
        out->candidate = out->installed_mark == HDC_BOOT_MARK_SET;
        out->reason = out->candidate ? HDC_BOOT_OK : HDC_BOOT_R_NOT_INSTALLED;
    }
}
