/* The download state machine (see boot_update.h for the NRC of every refusal). */
#include "boot_update.h"

#include <stddef.h>
#include <string.h>

static bool is_downloading(const hdc_boot_update *u)
{
    return u->state == HDC_BOOT_UPDATE_DOWNLOADING;
}

/* Ends a download; programmed bytes mean the range is no longer erased. */
static void close_download(hdc_boot_update *u)
{
    if (is_downloading(u)) {
        u->state = HDC_BOOT_UPDATE_IDLE;
        if (u->received > (uint32_t)HDC_BOOT_HEADER_AREA_BYTES) {
            u->erased = false;
            u->erased_len = 0U;
        }
    }
    u->unit_fill = 0U;
}

static uint8_t refuse(hdc_boot_update *u, hdc_boot_reason why, uint8_t nrc)
{
    u->last_refusal = why;
    u->op = HDC_BOOT_UPDATE_OP_NONE;
    close_download(u);
    return nrc;
}

/* The phases of a long operation (u->op_phase). */
enum {
    ERASE_HEADER_PAGE = 0,   /* the header page first: from then on T is no candidate */
    ERASE_RANGE = 1,
    END_HASH = 0,            /* the payload read back, a chunk per step */
    END_COMMIT = 1,          /* V compared, the signature again, then H and I */
    CHECK_HEADER = 0,        /* the header from flash and its signature */
    CHECK_HASH = 1,
    CHECK_MARK = 2,          /* the digest compared, then the installed mark */
    READ_CHUNK = 256         /* stack buffer of a hash step */
};

/* Another call comes first: an operation in progress ends here. A half-done erase counts as
 * nothing erased (its header page went first, so the target holds no image either way). */
static void cancel_op(hdc_boot_update *u)
{
    if (u->op == HDC_BOOT_UPDATE_OP_ERASE) {
        u->erased = false;
        u->erased_len = 0U;
    }
    u->op = HDC_BOOT_UPDATE_OP_NONE;
}

static hdc_boot_reason update_reason_of_read(int result)
{
    return (result == (int)HDC_FLASH_E_ECC) ? HDC_BOOT_R_ECC : HDC_BOOT_R_IO;
}

/* Up to HDC_BOOT_UPDATE_HASH_STEP more bytes of [op_next, op_hash_len) of the target's payload
 * into op_hash; HDC_FLASH_OK or the read's error. */
static int hash_step(hdc_boot_update *u)
{
    uint8_t chunk[READ_CHUNK];
    const uint32_t stop = ((u->op_hash_len - u->op_next) > (uint32_t)HDC_BOOT_UPDATE_HASH_STEP)
                              ? (u->op_next + (uint32_t)HDC_BOOT_UPDATE_HASH_STEP)
                              : u->op_hash_len;
    uint32_t n;
    int result = (int)HDC_FLASH_OK;
    while ((u->op_next < stop) && (result == (int)HDC_FLASH_OK)) {
        n = stop - u->op_next;
        n = (n < (uint32_t)READ_CHUNK) ? n : (uint32_t)READ_CHUNK;
        result = hdc_boot_slot_read(&u->writer, (uint32_t)HDC_BOOT_HEADER_AREA_BYTES + u->op_next,
                                    chunk, n);
        if (result == (int)HDC_FLASH_OK) {
            hdc_boot_sha256_update(&u->op_hash, chunk, n);
            u->op_next += n;
        }
    }
    if ((u->cfg != NULL) && (u->cfg->kick != NULL)) {
        u->cfg->kick(u->cfg->kick_ctx);   /* the STM32 port feeds its IWDG */
    }
    return result;
}

/* Start, then steps until done: the blocking form of every long operation. Each step moves
 * op_next or op_phase on, so the loop ends (at most a slot's pages or hash chunks + 2). */
static uint8_t run_to_end(hdc_boot_update *u, uint8_t started)
{
    uint8_t nrc = started;
    while (nrc == (uint8_t)HDC_BOOT_NRC_PENDING) {
        nrc = hdc_boot_update_step(u);
    }
    return nrc;
}

bool hdc_boot_update_init(hdc_boot_update *u, const hdc_flash *flash, const hdc_boot_config *cfg,
                          const hdc_boot_decision *d, const hdc_boot_slot_info slots[2])
{
    uint32_t i;
    bool have = false;
    uint32_t newest_seq = 0U;
    if (u == NULL) {
        return false;
    }
    (void)memset(u, 0, sizeof(*u));
    u->target = HDC_BOOT_SLOT_NONE;
    u->protected_slot = HDC_BOOT_SLOT_NONE;
    if ((d == NULL) || (slots == NULL) || (cfg == NULL) || (d->target == HDC_BOOT_SLOT_NONE)
        || (d->target == d->protected_slot)
        || !hdc_boot_slot_writer_open(&u->writer, flash, d->target, cfg)) {
        return false;
    }
    u->flash = flash;
    u->cfg = cfg;
    u->target = d->target;
    u->protected_slot = d->protected_slot;
    for (i = 0U; i < 2U; ++i) {
        if (slots[i].candidate && (!have || hdc_boot_seq_newer(slots[i].sequence, newest_seq))) {
            newest_seq = slots[i].sequence;
            have = true;
        }
    }
    /* newer than every candidate: the new image is the newest once committed */
    u->next_sequence = 1U;
    if (have) {
        u->next_sequence = newest_seq + 1U;
    }
    u->state = HDC_BOOT_UPDATE_IDLE;
    u->last_refusal = HDC_BOOT_OK;
    return true;
}

static uint32_t page_round_up(uint32_t v, uint32_t unit)
{
    return ((v + unit) - 1U) / unit * unit;
}

uint8_t hdc_boot_update_erase_start(hdc_boot_update *u, uint32_t address, uint32_t size)
{
    uint32_t rel;
    uint32_t ps;
    uint32_t end;
    if ((u == NULL) || (u->target == HDC_BOOT_SLOT_NONE)) {
        return (uint8_t)HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT;
    }
    cancel_op(u);
    close_download(u);
    if (u->state == HDC_BOOT_UPDATE_INSTALLED) {
        u->state = HDC_BOOT_UPDATE_IDLE;
    }
    /* the protected slot, the bootloader, the store, the reserved pages: not the target */
    if (hdc_boot_map_slot_of(address, size) != u->target) {
        return (uint8_t)HDC_BOOT_NRC_REQUEST_OUT_OF_RANGE;
    }
    rel = address - hdc_boot_map_slot_base(u->target);
    ps = u->flash->page_size;
    /* What will be erased from the slot base on: the header page always, the range too when
     * it joins it (earlier erased pages stay erased: nothing was programmed since). */
    end = page_round_up(rel + size, ps);
    if ((rel / ps) > 1U) {
        end = ps;
    }
    if (u->erased && (u->erased_len > end)) {
        end = u->erased_len;
    }
    u->erased = false;     /* until the last page is done */
    u->erased_len = 0U;
    u->op = HDC_BOOT_UPDATE_OP_ERASE;
    u->op_phase = (uint8_t)ERASE_HEADER_PAGE;
    u->op_next = rel / ps;
    u->op_last = ((rel + size) - 1U) / ps;
    u->op_end = end;
    return (uint8_t)HDC_BOOT_NRC_PENDING;
}

/* One page: the header page, then the range's pages in order (the header page once). */
static uint8_t erase_step(hdc_boot_update *u)
{
    const uint32_t ps = u->flash->page_size;
    int result;
    if (u->op_phase == (uint8_t)ERASE_HEADER_PAGE) {
        result = hdc_boot_slot_erase_page(&u->writer, 0U);
        u->op_phase = (uint8_t)ERASE_RANGE;
        if (u->op_next == 0U) {
            u->op_next = 1U;   /* the header page was the range's first */
        }
    } else {
        result = hdc_boot_slot_erase_page(&u->writer, u->op_next * ps);
        u->op_next++;
    }
    if (result != (int)HDC_FLASH_OK) {
        u->op = HDC_BOOT_UPDATE_OP_NONE;
        return (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE;
    }
    if (u->op_next <= u->op_last) {
        return (uint8_t)HDC_BOOT_NRC_PENDING;
    }
    u->op = HDC_BOOT_UPDATE_OP_NONE;
    u->erased_len = u->op_end;
    u->erased = true;
    return (uint8_t)HDC_BOOT_NRC_POSITIVE;
}

uint8_t hdc_boot_update_erase(hdc_boot_update *u, uint32_t address, uint32_t size)
{
    return run_to_end(u, hdc_boot_update_erase_start(u, address, size));
}

uint8_t hdc_boot_update_begin(hdc_boot_update *u, uint32_t address, uint32_t size)
{
    if ((u == NULL) || (u->target == HDC_BOOT_SLOT_NONE)) {
        return (uint8_t)HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT;
    }
    cancel_op(u);
    if (is_downloading(u)) {
        return (uint8_t)HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT;
    }
    if ((address != hdc_boot_map_slot_base(u->target)) || (size <= (uint32_t)HDC_BOOT_HEADER_AREA_BYTES)
        || (size > (uint32_t)HDC_BOOT_SLOT_BYTES)) {
        return (uint8_t)HDC_BOOT_NRC_REQUEST_OUT_OF_RANGE;
    }
    if (!u->erased || (u->erased_len < size)) {
        return (uint8_t)HDC_BOOT_NRC_UPLOAD_DOWNLOAD_NOT_ACCEPTED;
    }
    u->state = HDC_BOOT_UPDATE_DOWNLOADING;
    u->size = size;
    u->received = 0U;
    u->header_checked = false;
    u->unit_fill = 0U;
    (void)memset(u->header_area, 0xFF, sizeof(u->header_area));
    (void)memset(&u->header, 0, sizeof(u->header));
    return (uint8_t)HDC_BOOT_NRC_POSITIVE;
}

/* Header bytes go to RAM; once its first 192 bytes are in, the header is checked. */
static uint8_t take_header(hdc_boot_update *u, const uint8_t *data, uint32_t len, uint32_t *used)
{
    hdc_boot_reason r;
    uint32_t n = 0U;
    if (u->received < (uint32_t)HDC_BOOT_HEADER_AREA_BYTES) {
        n = (uint32_t)HDC_BOOT_HEADER_AREA_BYTES - u->received;
        n = (n < len) ? n : len;
        (void)memcpy(&u->header_area[u->received], data, n);
        u->received += n;
    }
    *used = n;
    if (!u->header_checked && (u->received >= (uint32_t)HDC_BOOT_HEADER_BYTES)) {
        r = hdc_boot_header_check(u->header_area, (uint32_t)HDC_BOOT_HEADER_BYTES, u->target, u->cfg, &u->header);
        if ((r == HDC_BOOT_OK)
            && (u->header.payload_length != (u->size - (uint32_t)HDC_BOOT_HEADER_AREA_BYTES))) {
            r = HDC_BOOT_R_LENGTH;
        }
        if (r != HDC_BOOT_OK) {
            return refuse(u, r, (uint8_t)HDC_BOOT_NRC_REQUEST_OUT_OF_RANGE);
        }
        u->header_checked = true;
    }
    return (uint8_t)HDC_BOOT_NRC_POSITIVE;
}

/* Payload bytes: whole write units straight from the block, a partial unit kept for later. */
static int take_payload(hdc_boot_update *u, const uint8_t *data, uint32_t len)
{
    const uint32_t wu = u->flash->write_unit;
    uint32_t i = 0U;
    uint32_t n;
    int result = (int)HDC_FLASH_OK;
    while ((i < len) && (result == (int)HDC_FLASH_OK)) {
        if ((u->unit_fill == 0U) && ((len - i) >= wu)) {
            n = (len - i) / wu * wu;
            result = hdc_boot_slot_program(&u->writer, u->received, &data[i], n);
        } else {
            n = wu - u->unit_fill;
            n = (n < (len - i)) ? n : (len - i);
            (void)memcpy(&u->unit[u->unit_fill], &data[i], n);
            u->unit_fill += n;
            if (u->unit_fill == wu) {
                result = hdc_boot_slot_program(&u->writer, (u->received + n) - wu, u->unit, wu);
                u->unit_fill = 0U;
            }
        }
        if (result == (int)HDC_FLASH_OK) {
            u->received += n;
            i += n;
        }
    }
    return result;
}

uint8_t hdc_boot_update_block(hdc_boot_update *u, const uint8_t *data, uint32_t len)
{
    uint32_t used = 0U;
    uint8_t nrc;
    if (u == NULL) {
        return (uint8_t)HDC_BOOT_NRC_REQUEST_SEQUENCE_ERROR;
    }
    cancel_op(u);
    if (!is_downloading(u)) {
        return (uint8_t)HDC_BOOT_NRC_REQUEST_SEQUENCE_ERROR;
    }
    if ((data == NULL) || (len == 0U)) {
        return (uint8_t)HDC_BOOT_NRC_INCORRECT_LENGTH;
    }
    if (len > (u->size - u->received)) {
        return refuse(u, HDC_BOOT_R_LENGTH, (uint8_t)HDC_BOOT_NRC_TRANSFER_DATA_SUSPENDED);
    }
    nrc = take_header(u, data, len, &used);
    if ((nrc == (uint8_t)HDC_BOOT_NRC_POSITIVE) && (used < len)) {
        if (take_payload(u, &data[used], len - used) != (int)HDC_FLASH_OK) {
            nrc = refuse(u, HDC_BOOT_R_IO, (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
        }
    }
    return nrc;
}

uint8_t hdc_boot_update_end_start(hdc_boot_update *u)
{
    uint32_t wu;
    uint32_t at;
    if (u == NULL) {
        return (uint8_t)HDC_BOOT_NRC_REQUEST_SEQUENCE_ERROR;
    }
    cancel_op(u);
    if (!is_downloading(u) || (u->received < u->size) || !u->header_checked) {
        return (uint8_t)HDC_BOOT_NRC_REQUEST_SEQUENCE_ERROR;   /* stays open for the rest */
    }
    wu = u->flash->write_unit;
    if (u->unit_fill > 0U) {
        /* the last partial unit, padded: the pad is erased-value and not hashed */
        at = u->received - u->unit_fill;
        (void)memset(&u->unit[u->unit_fill], 0xFF, wu - u->unit_fill);
        u->unit_fill = 0U;
        if (hdc_boot_slot_program(&u->writer, at, u->unit, wu) != (int)HDC_FLASH_OK) {
            return refuse(u, HDC_BOOT_R_IO, (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
        }
    }
    /* V: the payload as flash holds it, against the header still in RAM */
    hdc_boot_sha256_init(&u->op_hash);
    u->op = HDC_BOOT_UPDATE_OP_END;
    u->op_phase = (uint8_t)END_HASH;
    u->op_next = 0U;
    u->op_hash_len = u->header.payload_length;
    return (uint8_t)HDC_BOOT_NRC_PENDING;
}

static uint8_t end_commit(hdc_boot_update *u)
{
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    hdc_boot_header again;
    hdc_boot_sha256_final(&u->op_hash, digest);
    u->op = HDC_BOOT_UPDATE_OP_NONE;
    if (!hdc_boot_digest_equal(digest, u->header.payload_sha256, (uint32_t)HDC_BOOT_SHA256_BYTES)) {
        return refuse(u, HDC_BOOT_R_HASH, (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
    }
    /* the header again: the RAM copy is what H programs */
    if (hdc_boot_header_check(u->header_area, (uint32_t)HDC_BOOT_HEADER_BYTES, u->target, u->cfg, &again)
        != HDC_BOOT_OK) {
        return refuse(u, HDC_BOOT_R_SIGNATURE, (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
    }
    /* H, then I: the commit. A cut before I completes leaves the target no candidate. */
    if (hdc_boot_slot_program_header(&u->writer, u->header_area) != (int)HDC_FLASH_OK) {
        return refuse(u, HDC_BOOT_R_IO, (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
    }
    if (hdc_boot_mark_installed(u->flash, u->target, u->next_sequence) != (int)HDC_FLASH_OK) {
        return refuse(u, HDC_BOOT_R_IO, (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
    }
    u->next_sequence++;
    u->state = HDC_BOOT_UPDATE_INSTALLED;
    u->erased = false;
    u->erased_len = 0U;
    u->last_refusal = HDC_BOOT_OK;
    return (uint8_t)HDC_BOOT_NRC_POSITIVE;
}

static uint8_t end_step(hdc_boot_update *u)
{
    int result;
    if (u->op_phase == (uint8_t)END_COMMIT) {
        return end_commit(u);
    }
    result = hash_step(u);
    if (result != (int)HDC_FLASH_OK) {
        return refuse(u, update_reason_of_read(result), (uint8_t)HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE);
    }
    if (u->op_next >= u->op_hash_len) {
        u->op_phase = (uint8_t)END_COMMIT;
    }
    return (uint8_t)HDC_BOOT_NRC_PENDING;
}

uint8_t hdc_boot_update_end(hdc_boot_update *u)
{
    return run_to_end(u, hdc_boot_update_end_start(u));
}

uint8_t hdc_boot_update_check_start(hdc_boot_update *u)
{
    if ((u == NULL) || (u->target == HDC_BOOT_SLOT_NONE)) {
        return (uint8_t)HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT;
    }
    cancel_op(u);
    u->op = HDC_BOOT_UPDATE_OP_CHECK;
    u->op_phase = (uint8_t)CHECK_HEADER;
    u->op_status = (uint8_t)HDC_BOOT_OK;
    return (uint8_t)HDC_BOOT_NRC_PENDING;
}

/* The check is done with status `why`: FF01's status byte (hdc_boot_classify's reason). */
static uint8_t check_done(hdc_boot_update *u, hdc_boot_reason why)
{
    u->op = HDC_BOOT_UPDATE_OP_NONE;
    u->op_status = (uint8_t)why;
    return (uint8_t)HDC_BOOT_NRC_POSITIVE;
}

/* The installed mark as hdc_boot_classify reads it: "IN", sequence, CRC-16 of those 6 bytes. */
static hdc_boot_reason check_mark(const hdc_boot_update *u)
{
    uint8_t v[HDC_BOOT_MARK_BYTES];
    hdc_boot_reason why = HDC_BOOT_R_NOT_INSTALLED;
    if ((hdc_boot_slot_read(&u->writer, (uint32_t)HDC_BOOT_MARK_INSTALLED, v, (uint32_t)sizeof v)
         == (int)HDC_FLASH_OK)
        && (v[0] == (uint8_t)'I') && (v[1] == (uint8_t)'N')
        && (hdc_boot_crc16(v, 6U) == (uint16_t)((uint16_t)v[6] | (uint16_t)((uint16_t)v[7] << 8)))) {
        why = HDC_BOOT_OK;
    }
    return why;
}

/* FF01 in steps: what hdc_boot_classify says of the target (candidate: OK, else its reason),
 * read in the same order: header and signature, payload hash, installed mark. */
static uint8_t check_step(hdc_boot_update *u)
{
    uint8_t bytes[HDC_BOOT_HEADER_BYTES];
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    hdc_boot_reason r;
    int result;
    if (u->op_phase == (uint8_t)CHECK_HEADER) {
        result = hdc_boot_slot_read(&u->writer, 0U, bytes, (uint32_t)sizeof bytes);
        if (result != (int)HDC_FLASH_OK) {
            return check_done(u, update_reason_of_read(result));
        }
        r = hdc_boot_header_check(bytes, (uint32_t)sizeof bytes, u->target, u->cfg, &u->op_header);
        if (r != HDC_BOOT_OK) {
            return check_done(u, r);
        }
        hdc_boot_sha256_init(&u->op_hash);
        u->op_next = 0U;
        u->op_hash_len = u->op_header.payload_length;
        u->op_phase = (uint8_t)CHECK_HASH;
        return (uint8_t)HDC_BOOT_NRC_PENDING;
    }
    if (u->op_phase == (uint8_t)CHECK_HASH) {
        result = hash_step(u);
        if (result != (int)HDC_FLASH_OK) {
            return check_done(u, update_reason_of_read(result));
        }
        if (u->op_next >= u->op_hash_len) {
            u->op_phase = (uint8_t)CHECK_MARK;
        }
        return (uint8_t)HDC_BOOT_NRC_PENDING;
    }
    hdc_boot_sha256_final(&u->op_hash, digest);
    if (!hdc_boot_digest_equal(digest, u->op_header.payload_sha256, (uint32_t)HDC_BOOT_SHA256_BYTES)) {
        return check_done(u, HDC_BOOT_R_HASH);
    }
    return check_done(u, check_mark(u));
}

uint8_t hdc_boot_update_check(hdc_boot_update *u, uint8_t *status)
{
    uint8_t nrc;
    if (status == NULL) {
        return (uint8_t)HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT;
    }
    nrc = run_to_end(u, hdc_boot_update_check_start(u));
    if (nrc == (uint8_t)HDC_BOOT_NRC_POSITIVE) {
        *status = u->op_status;
    }
    return nrc;
}

uint8_t hdc_boot_update_step(hdc_boot_update *u)
{
    uint8_t nrc;
    if (u == NULL) {
        return (uint8_t)HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT;
    }
    switch (u->op) {
    case HDC_BOOT_UPDATE_OP_ERASE:
        nrc = erase_step(u);
        break;
    case HDC_BOOT_UPDATE_OP_END:
        nrc = end_step(u);
        break;
    case HDC_BOOT_UPDATE_OP_CHECK:
        nrc = check_step(u);
        break;
    default:
        nrc = (uint8_t)HDC_BOOT_NRC_REQUEST_SEQUENCE_ERROR;   /* nothing in progress */
        break;
    }
    return nrc;
}

hdc_boot_update_op hdc_boot_update_busy(const hdc_boot_update *u)
{
    return (u == NULL) ? HDC_BOOT_UPDATE_OP_NONE : u->op;
}

void hdc_boot_update_abort(hdc_boot_update *u)
{
    if (u != NULL) {
        cancel_op(u);
        close_download(u);
    }
}
