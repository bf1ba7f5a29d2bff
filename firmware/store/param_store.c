/* The two-copy parameter store (see param_store.h).
 *
 * Layout of a slot (slot A = first half of the pages, slot B = second half):
 *   offset 0          header: magic, sequence, length, crc (u32 each, little-endian, so an
 *                     image reads the same on every host), padded with 0xFF to whole write
 *                     units ("header span")
 *   offset span       payload, padded with 0xFF to whole write units
 * The CRC-32 (IEEE 802.3) covers the first three header fields and the payload, so a header
 * that belongs to another payload, a torn header and a torn payload all fail the check.
 *
 * Why a save is power-cut safe: it never touches the slot holding the newest valid copy; it
 * erases the other slot starting with the page that holds the magic (so that slot's stale
 * copy is invalid from the first erase on), programs the payload, checks it, and only then
 * programs the header. Until the header is completely in flash the new copy fails the magic
 * or the CRC check and a load takes the old one; once it is, the new one wins by sequence.
 *
 * Memory: no allocation, no globals; one 64-byte chunk buffer on the stack, all reads and
 * compares stream through it, so a load validates copies without the caller's buffer. */
#include "param_store.h"

#include <stdbool.h>
#include <stddef.h>
#include <string.h>

#include "crc32.h"

#define STORE_MAGIC 0x50434448UL /* "HDCP" in a little-endian byte dump */
/* A slot whose magic differs from STORE_MAGIC in more bits than this holds no copy of ours:
 * erased flash (23 bits off), or what a new board's unprogrammed pages or an older image
 * left there. A copy of ours that went bad keeps its magic within a few bits: damaged. */
#define MAGIC_TOLERANCE_BITS 4U

enum {
    HEADER_FIELDS_BYTES = 12, /* magic, sequence, length: what the CRC covers before payload */
    HEADER_BYTES = 16,        /* + the CRC */
    CHUNK_MAX = 64            /* the stack buffer; also the largest write unit we accept */
};

typedef struct {
    uint32_t base[2];    /* byte offset of slot A and slot B */
    uint32_t first_page[2];
    uint32_t slot_pages;
    uint32_t slot_size;  /* bytes per slot */
    uint32_t span;       /* header span: header rounded up to whole write units */
    uint32_t chunk;      /* program/read chunk: the most whole write units in CHUNK_MAX */
    uint32_t max_len;    /* largest payload that fits a slot and HDC_STORE_MAX_PAYLOAD */
} layout;

typedef enum { SLOT_NO_COPY, SLOT_VALID, SLOT_DAMAGED } slot_state;

typedef struct {
    slot_state state;
    bool valid;          /* state == SLOT_VALID */
    uint32_t sequence;
    uint32_t length;
    uint32_t crc;
} copy_info;

static uint32_t round_up(uint32_t n, uint32_t unit)
{
    return ((n + unit - 1U) / unit) * unit; /* callers keep n small: no overflow */
}

/* Checks the medium's geometry and derives the layout. False: the medium is unusable. */
static bool layout_of(const hdc_flash *flash, layout *l)
{
    uint32_t room;
    if ((flash == NULL) || (flash->ops == NULL) || (flash->ops->read == NULL)
        || (flash->ops->erase_page == NULL) || (flash->ops->program == NULL)) {
        return false;
    }
    if ((flash->page_count < 2U) || ((flash->page_count % 2U) != 0U) || (flash->page_size == 0U)
        || (flash->write_unit == 0U) || (flash->write_unit > (uint32_t)CHUNK_MAX)
        || ((flash->page_size % flash->write_unit) != 0U)
        || (flash->page_size > (UINT32_MAX / flash->page_count))) {
        return false;
    }
    l->slot_pages = flash->page_count / 2U;
    l->slot_size = l->slot_pages * flash->page_size;
    l->first_page[0] = 0U;
    l->first_page[1] = l->slot_pages;
    l->base[0] = 0U;
    l->base[1] = l->slot_size;
    l->span = round_up((uint32_t)HEADER_BYTES, flash->write_unit);
    l->chunk = ((uint32_t)CHUNK_MAX / flash->write_unit) * flash->write_unit;
    if (l->slot_size < l->span) {
        return false; /* not even the header fits */
    }
    /* Room for the padded payload: slot size and span are whole write units already. */
    room = l->slot_size - l->span;
    l->max_len = (room < (uint32_t)HDC_STORE_MAX_PAYLOAD) ? room : (uint32_t)HDC_STORE_MAX_PAYLOAD;
    return true;
}

static void put_u32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16)
           | ((uint32_t)p[3] << 24);
}

/* a is newer than b, modulo 2^32: (int32_t)(a - b) > 0, written without the
 * implementation-defined conversion of a large uint32_t to int32_t. */
static bool seq_newer(uint32_t a, uint32_t b)
{
    uint32_t d = a - b;
    return (d != 0U) && (d < 0x80000000UL);
}

static uint32_t bits_set(uint32_t v)
{
    uint32_t n = 0U;
    uint32_t rest;
    for (rest = v; rest != 0U; rest &= rest - 1U) {
        n++;
    }
    return n;
}

/* Reads and checks the copy in one slot, streaming the payload through the chunk buffer.
 * Returns HDC_FLASH_OK (ci->state says what the slot holds) or the medium's error. A slot
 * without our magic (within MAGIC_TOLERANCE_BITS) holds no copy: SLOT_NO_COPY, as a save cut
 * before its header leaves it too (that payload is not a copy yet). A header with our magic
 * that is not a valid copy is damaged. */
static int check_copy(const hdc_flash *flash, const layout *l, uint32_t slot, copy_info *ci)
{
    uint8_t buf[CHUNK_MAX];
    uint32_t crc;
    uint32_t off;
    uint32_t n;
    int rc;
    ci->valid = false;
    ci->state = SLOT_DAMAGED;
    rc = flash->ops->read(flash->ctx, l->base[slot], buf, (uint32_t)HEADER_BYTES);
    if (rc != (int)HDC_FLASH_OK) {
        return rc;
    }
    if (bits_set(get_u32le(&buf[0]) ^ STORE_MAGIC) > MAGIC_TOLERANCE_BITS) {
        ci->state = SLOT_NO_COPY;
        return HDC_FLASH_OK;
    }
    ci->sequence = get_u32le(&buf[4]);
    ci->length = get_u32le(&buf[8]);
    ci->crc = get_u32le(&buf[12]);
    if ((get_u32le(&buf[0]) != STORE_MAGIC) || (ci->length > l->max_len)) {
        return HDC_FLASH_OK; /* a damaged header (and never read past the slot) */
    }
    crc = hdc_crc32_update(0xFFFFFFFFUL, buf, (uint32_t)HEADER_FIELDS_BYTES);
    for (off = 0U; off < ci->length; off += n) {
        const uint32_t rest = ci->length - off;
        n = (rest < (uint32_t)CHUNK_MAX) ? rest : (uint32_t)CHUNK_MAX;
        rc = flash->ops->read(flash->ctx, l->base[slot] + l->span + off, buf, n);
        if (rc != (int)HDC_FLASH_OK) {
            return rc;
        }
        crc = hdc_crc32_update(crc, buf, n);
    }
    ci->valid = (~crc == ci->crc);
    ci->state = ci->valid ? SLOT_VALID : SLOT_DAMAGED;
    return HDC_FLASH_OK;
}

/* The verdict on both slots, given which copy a load takes (-1: none). */
static hdc_store_health health_of(const copy_info ci[2], int newest)
{
    const bool damaged = (ci[0].state == SLOT_DAMAGED) || (ci[1].state == SLOT_DAMAGED);
    if (newest < 0) {
        return damaged ? HDC_STORE_HEALTH_CORRUPT : HDC_STORE_HEALTH_EMPTY;
    }
    return damaged ? HDC_STORE_HEALTH_RECOVERED : HDC_STORE_HEALTH_GOOD;
}

/* Both slots checked; index of the newest valid copy, or -1 if there is none. Equal or
 * exactly 2^31 apart (never written by a save) resolves to slot A, deterministically. */
static int check_both(const hdc_flash *flash, const layout *l, copy_info ci[2], int *newest)
{
    uint32_t s;
    int rc;
    for (s = 0U; s < 2U; ++s) {
        rc = check_copy(flash, l, s, &ci[s]);
        if (rc != (int)HDC_FLASH_OK) {
            return rc;
        }
    }
    if (ci[0].valid && ci[1].valid) {
        *newest = seq_newer(ci[1].sequence, ci[0].sequence) ? 1 : 0;
    } else if (ci[0].valid) {
        *newest = 0;
    } else if (ci[1].valid) {
        *newest = 1;
    } else {
        *newest = -1;
    }
    return HDC_FLASH_OK;
}

static void header_bytes(uint8_t *h, uint32_t sequence, const uint8_t *payload, uint32_t length)
{
    put_u32le(&h[0], STORE_MAGIC);
    put_u32le(&h[4], sequence);
    put_u32le(&h[8], length);
    put_u32le(&h[12], ~hdc_crc32_update(hdc_crc32_update(0xFFFFFFFFUL, h, (uint32_t)HEADER_FIELDS_BYTES),
                                    payload, length));
}

/* Programs src (len bytes) at offset in chunks, the last one padded with 0xFF to a whole
 * write unit; then reads it all back, padding included. */
static hdc_store_status program_checked(const hdc_flash *flash, const layout *l, uint32_t offset,
                                        const uint8_t *src, uint32_t len)
{
    uint8_t buf[CHUNK_MAX];
    uint32_t off;
    uint32_t n;
    uint32_t padded;
    uint32_t i;
    for (off = 0U; off < len; off += n) {
        const uint32_t rest = len - off;
        n = (rest < l->chunk) ? rest : l->chunk;
        padded = round_up(n, flash->write_unit); /* <= l->chunk: chunk is whole units */
        (void)memcpy(buf, &src[off], n);
        (void)memset(&buf[n], 0xFF, padded - n);
        if (flash->ops->program(flash->ctx, offset + off, buf, padded) != (int)HDC_FLASH_OK) {
            return HDC_STORE_E_IO;
        }
    }
    for (off = 0U; off < len; off += n) {
        const uint32_t rest = len - off;
        n = (rest < l->chunk) ? rest : l->chunk;
        padded = round_up(n, flash->write_unit);
        if (flash->ops->read(flash->ctx, offset + off, buf, padded) != (int)HDC_FLASH_OK) {
            return HDC_STORE_E_IO;
        }
        if (memcmp(buf, &src[off], n) != 0) {
            return HDC_STORE_E_VERIFY;
        }
        for (i = n; i < padded; ++i) {
            if (buf[i] != 0xFFU) {
                return HDC_STORE_E_VERIFY;
            }
        }
    }
    return HDC_STORE_OK;
}

hdc_store_status hdc_store_load(const hdc_flash *flash, uint8_t *payload, uint32_t capacity,
                                uint32_t *length, uint32_t *sequence)
{
    return hdc_store_load_checked(flash, payload, capacity, length, sequence, NULL);
}

hdc_store_status hdc_store_load_checked(const hdc_flash *flash, uint8_t *payload,
                                        uint32_t capacity, uint32_t *length,
                                        uint32_t *sequence, hdc_store_health *health)
{
    layout l;
    copy_info ci[2];
    uint8_t h[HEADER_BYTES];
    int newest;
    /* Outputs are zero on every path but OK, so a caller that ignores the status still
     * gets an empty set and not stale numbers. */
    if (length != NULL) {
        *length = 0U;
    }
    if (sequence != NULL) {
        *sequence = 0U;
    }
    if (health != NULL) {
        *health = HDC_STORE_HEALTH_CORRUPT; /* until the slots say otherwise */
    }
    if (!layout_of(flash, &l) || (payload == NULL) || (length == NULL)) {
        return HDC_STORE_E_ARG;
    }
    if (check_both(flash, &l, ci, &newest) != (int)HDC_FLASH_OK) {
        return HDC_STORE_E_IO;
    }
    if (newest < 0) {
        if (health != NULL) {
            *health = health_of(ci, newest);
        }
        return HDC_STORE_EMPTY;
    }
    /* The newest copy does not fit the caller's buffer: an error, not a fall-back to an older
     * copy that happens to fit (that would silently roll the parameters back). */
    if (ci[newest].length > capacity) {
        return HDC_STORE_E_ARG;
    }
    if (flash->ops->read(flash->ctx, l.base[newest] + l.span, payload, ci[newest].length)
        != (int)HDC_FLASH_OK) {
        return HDC_STORE_E_IO;
    }
    /* The payload was read a second time: check that these bytes are the ones validated. */
    header_bytes(h, ci[newest].sequence, payload, ci[newest].length);
    if (get_u32le(&h[12]) != ci[newest].crc) {
        return HDC_STORE_E_IO;
    }
    *length = ci[newest].length;
    if (sequence != NULL) {
        *sequence = ci[newest].sequence;
    }
    if (health != NULL) {
        *health = health_of(ci, newest);
    }
    return HDC_STORE_OK;
}

/* Erases every page of one slot, the header page first. */
static hdc_store_status erase_slot(const hdc_flash *flash, const layout *l, uint32_t slot)
{
    uint32_t p;
    for (p = 0U; p < l->slot_pages; ++p) {
        if (flash->ops->erase_page(flash->ctx, l->first_page[slot] + p) != (int)HDC_FLASH_OK) {
            return HDC_STORE_E_IO;
        }
    }
    return HDC_STORE_OK;
}

hdc_store_status hdc_store_save(const hdc_flash *flash, const uint8_t *payload, uint32_t length)
{
    layout l;
    copy_info ci[2];
    uint8_t h[HEADER_BYTES];
    uint32_t target;
    uint32_t sequence;
    hdc_store_status st;
    int newest;
    if (!layout_of(flash, &l) || (payload == NULL) || (length > l.max_len)) {
        return HDC_STORE_E_ARG; /* before any op: a refused save changes nothing */
    }
    if (check_both(flash, &l, ci, &newest) != (int)HDC_FLASH_OK) {
        return HDC_STORE_E_IO;
    }
    /* Never over the newest valid copy; with none, into a slot without a copy if there is
     * one, so a damaged copy (all that is left of the saved set) survives a save that fails. */
    if (newest >= 0) {
        target = (newest == 0) ? (uint32_t)1U : (uint32_t)0U;
    } else {
        target = ((ci[0].state == SLOT_DAMAGED) && (ci[1].state == SLOT_NO_COPY)) ? (uint32_t)1U
                                                                                  : (uint32_t)0U;
    }
    sequence = (newest < 0) ? 1U : (ci[newest].sequence + 1U); /* wraps, as seq_newer expects */

    /* Page by page from the first: the page with the magic goes first, so the stale copy in
     * the target slot is invalid from the first erase on. */
    st = erase_slot(flash, &l, target);
    if (st != HDC_STORE_OK) {
        return st;
    }
    /* Payload first and checked before the header, so a copy with a bad payload is never
     * made valid. */
    st = program_checked(flash, &l, l.base[target] + l.span, payload, length);
    if (st != HDC_STORE_OK) {
        return st;
    }
    /* The header is one chunk (span <= chunk for every write unit we accept), so it goes
     * in with a single program op: the copy turns valid in one step. */
    header_bytes(h, sequence, payload, length);
    st = program_checked(flash, &l, l.base[target], h, (uint32_t)HEADER_BYTES);
    if (st != HDC_STORE_OK) {
        return st;
    }
    /* The new copy is in and checked: a damaged copy in the other slot is superseded, and
     * left there it would make every later load report RECOVERED. */
    return (ci[1U - target].state == SLOT_DAMAGED) ? erase_slot(flash, &l, 1U - target)
                                                   : HDC_STORE_OK;
}

hdc_store_status hdc_store_erase(const hdc_flash *flash)
{
    layout l;
    copy_info ci[2];
    uint32_t order[2];
    uint32_t i;
    uint32_t p;
    int newest;
    if (!layout_of(flash, &l)) {
        return HDC_STORE_E_ARG;
    }
    /* Which copy is newest decides the order, so that a cut during the reset leaves either
     * the newest set or nothing, never a roll-back to the older set: first the header pages
     * of the older slot, then of the newest (now EMPTY), then the remaining pages. An
     * unreadable medium is still erased (a factory reset must not need a good medium). */
    if (check_both(flash, &l, ci, &newest) != (int)HDC_FLASH_OK) {
        newest = 1;
    }
    order[0] = (newest == 0) ? (uint32_t)1U : (uint32_t)0U;
    order[1] = 1U - order[0];
    for (i = 0U; i < 2U; ++i) {
        if (flash->ops->erase_page(flash->ctx, l.first_page[order[i]]) != (int)HDC_FLASH_OK) {
            return HDC_STORE_E_IO;
        }
    }
    for (i = 0U; i < 2U; ++i) {
        for (p = 1U; p < l.slot_pages; ++p) {
            if (flash->ops->erase_page(flash->ctx, l.first_page[order[i]] + p)
                != (int)HDC_FLASH_OK) {
                return HDC_STORE_E_IO;
            }
        }
    }
    return HDC_STORE_OK;
}
