/* libFuzzer harness: the parameter store (param_store.h) on a RAM medium that starts with
 * arbitrary contents, through saves, erases, power cuts (torn or clean, after n flash
 * operations: ram_flash.h) and bad cells.
 *
 * Input: a geometry (one of GEOMETRIES), a fill byte for the medium, the first bytes of slot A
 * and of slot B (a length and the bytes: headers and payloads of the fuzzer's making), then
 * operations (low nibble what, high nibble an argument):
 *   0 save a payload (fuzz bytes or a pattern; some too large)   5 flip one bit (a bad cell)
 *   1 save with a power cut after n operations (torn or not)     6 boot a drive on the medium
 *   2 load into a buffer of some capacity                        7 save a drive parameter set
 *   3 erase (factory reset)                                      8 everything on a dead medium
 *   4 erase with a power cut                                     9 a load under any geometry
 * After every operation the power is restored and the medium loaded, and checked against an
 * independent reading of the on-flash format (the slot layout and CRC-32 of param_store.c's
 * header, written again here): what load_checked reports (status, payload, length,
 * sequence, health) is what the medium holds. And against the history:
 *   - a loaded payload is one that was saved, or a valid copy that was on the medium before
 *     the store touched it (the initial contents, or what a bad cell left);
 *   - an accepted save loads back exactly, health GOOD, sequence one past the old newest;
 *   - a refused save (too large) changes no byte of the medium;
 *   - a cut save leaves the old newest set or the new one, never nothing when there was a
 *     set; a cut erase leaves the newest set or nothing, never the older one;
 *   - a drive booting on the medium reports the store state the medium's contents call for;
 *   - on a dead medium every operation fails with E_IO and changes nothing; a geometry the
 *     store cannot lay out is refused. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "drive.h"
#include "fuzz_input.h"
#include "param_service.h"
#include "param_store.h"
#include "ram_flash.h"
#include "safety_monitor.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define STORE_MAGIC 0x50434448UL
enum { HEADER_BYTES = 16, MAX_KNOWN = 48, MAX_FLIPS = 3 };

typedef struct {
    uint32_t page_size, page_count, write_unit;
} geometry;

/* the STM32G4's 2 KiB page, and small pages, wide and byte-wide write units */
static const geometry GEOMETRIES[6] = {
    {256U, 8U, 8U}, {2048U, 2U, 8U}, {64U, 16U, 32U}, {128U, 4U, 1U}, {16U, 4U, 8U}, {512U, 2U, 16U}};

typedef enum { SLOT_NONE, SLOT_VALID, SLOT_DAMAGED } slot_state;

/* What a load must report, read from the medium's bytes. */
typedef struct {
    hdc_store_status status;
    hdc_store_health health;
    uint32_t length;
    uint32_t sequence;
    int newest;                 /* slot, or -1 */
    uint8_t payload[HDC_STORE_MAX_PAYLOAD];
} load_result;

typedef struct {
    uint32_t crc, length;
} fingerprint;

typedef struct {
    hdc_ram_flash rf;
    hdc_flash flash;
    uint32_t slot_size, span, max_len;
    fingerprint known[MAX_KNOWN]; /* payloads saved, or found valid on the medium */
    unsigned known_count;
    unsigned flips;
    load_result prev;            /* the load after the previous operation */
    uint8_t image[HDC_RAM_FLASH_MAX_BYTES];
} store_run;

static void violation(const char *what)
{
    fuzz_violation(NULL, what);
}

/* CRC-32 (IEEE 802.3, zlib's) a nibble at a time: not the firmware's crc32.c */
static const uint32_t CRC32_NIBBLE[16] = {
    0x00000000UL, 0x1DB71064UL, 0x3B6E20C8UL, 0x26D930ACUL,
    0x76DC4190UL, 0x6B6B51F4UL, 0x4DB26158UL, 0x5005713CUL,
    0xEDB88320UL, 0xF00F9344UL, 0xD6D6A3E8UL, 0xCB61B38CUL,
    0x9B64C2B0UL, 0x86D3D2D4UL, 0xA00AE278UL, 0xBDBDF21CUL};

static uint32_t crc32_ieee(uint32_t crc, const uint8_t *p, uint32_t n)
{
    uint32_t i;
    crc = ~crc;
    for (i = 0U; i < n; ++i) {
        crc ^= p[i];
        crc = (crc >> 4) ^ CRC32_NIBBLE[crc & 0x0FU];
        crc = (crc >> 4) ^ CRC32_NIBBLE[crc & 0x0FU];
    }
    return ~crc;
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static unsigned bits_set(uint32_t v)
{
    unsigned n = 0U;
    for (; v != 0U; v &= v - 1U) {
        n++;
    }
    return n;
}

static slot_state slot_of(const store_run *s, uint32_t slot, uint32_t *sequence, uint32_t *length)
{
    const uint8_t *h = &s->rf.mem[slot * s->slot_size];
    const uint32_t magic = le32(h);
    if (bits_set(magic ^ STORE_MAGIC) > 4U) {
        return SLOT_NONE; /* not ours: erased, or what was there before */
    }
    *sequence = le32(&h[4]);
    *length = le32(&h[8]);
    if (magic != STORE_MAGIC || *length > s->max_len) {
        return SLOT_DAMAGED;
    }
    return crc32_ieee(crc32_ieee(0U, h, 12U), &h[s->span], *length) == le32(&h[12]) ? SLOT_VALID
                                                                                    : SLOT_DAMAGED;
}

static void expected_load(const store_run *s, uint32_t capacity, load_result *r)
{
    uint32_t seq[2] = {0U, 0U}, len[2] = {0U, 0U};
    slot_state st[2];
    bool damaged;
    st[0] = slot_of(s, 0U, &seq[0], &len[0]);
    st[1] = slot_of(s, 1U, &seq[1], &len[1]);
    damaged = st[0] == SLOT_DAMAGED || st[1] == SLOT_DAMAGED;
    memset(r, 0, sizeof *r);
    if (st[0] == SLOT_VALID && st[1] == SLOT_VALID) {
        const uint32_t d = seq[1] - seq[0]; /* B newer modulo 2^32; a tie goes to A */
        r->newest = d != 0U && d < 0x80000000UL ? 1 : 0;
    } else {
        r->newest = st[0] == SLOT_VALID ? 0 : st[1] == SLOT_VALID ? 1 : -1;
    }
    if (r->newest < 0) {
        r->status = HDC_STORE_EMPTY;
        r->health = damaged ? HDC_STORE_HEALTH_CORRUPT : HDC_STORE_HEALTH_EMPTY;
        return;
    }
    if (len[r->newest] > capacity) {
        r->status = HDC_STORE_E_ARG;
        r->health = HDC_STORE_HEALTH_CORRUPT; /* "not known" */
        return;
    }
    r->status = HDC_STORE_OK;
    r->health = damaged ? HDC_STORE_HEALTH_RECOVERED : HDC_STORE_HEALTH_GOOD;
    r->length = len[r->newest];
    r->sequence = seq[r->newest];
    memcpy(r->payload, &s->rf.mem[(uint32_t)r->newest * s->slot_size + s->span], r->length);
}

static bool known(const store_run *s, const uint8_t *payload, uint32_t length)
{
    const uint32_t crc = crc32_ieee(0U, payload, length);
    unsigned i;
    for (i = 0U; i < s->known_count; ++i) {
        if (s->known[i].crc == crc && s->known[i].length == length) {
            return true;
        }
    }
    return false;
}

/* False when the table is full: the caller then leaves the payload unsaved. */
static bool remember(store_run *s, const uint8_t *payload, uint32_t length)
{
    if (known(s, payload, length)) {
        return true;
    }
    if (s->known_count >= (unsigned)MAX_KNOWN) {
        return false;
    }
    s->known[s->known_count].crc = crc32_ieee(0U, payload, length);
    s->known[s->known_count].length = length;
    s->known_count++;
    return true;
}

/* Valid copies on the medium that the store did not write (initial contents, bad cells). */
static void remember_valid_copies(store_run *s)
{
    uint32_t slot;
    for (slot = 0U; slot < 2U; ++slot) {
        uint32_t seq, len;
        if (slot_of(s, slot, &seq, &len) == SLOT_VALID) {
            (void)remember(s, &s->rf.mem[slot * s->slot_size + s->span], len);
        }
    }
}

/* Power back on, a load, and its agreement with the medium's bytes and the history. */
static void load_and_check(store_run *s, uint32_t capacity, load_result *got)
{
    load_result want;
    uint8_t buf[HDC_STORE_MAX_PAYLOAD + 8U];
    hdc_store_health health = HDC_STORE_HEALTH_EMPTY;
    uint32_t length = 0xDEADU, sequence = 0xDEADU;
    hdc_ram_flash_cut_after(&s->rf, -1, false);
    expected_load(s, capacity, &want);
    memset(got, 0, sizeof *got);
    got->status = hdc_store_load_checked(&s->flash, buf, capacity, &length, &sequence, &health);
    if (got->status != want.status || health != want.health) {
        violation("the store's load disagrees with what the medium holds");
    }
    if (got->status != HDC_STORE_OK) {
        if (length != 0U || sequence != 0U) {
            violation("a load that found nothing left a length or sequence");
        }
        got->newest = -1;
        got->health = health;
        return;
    }
    if (length != want.length || sequence != want.sequence
        || memcmp(buf, want.payload, length) != 0) {
        violation("the store loaded other bytes than the newest valid copy");
    }
    if (!known(s, buf, length)) {
        violation("the store loaded a payload that was never saved");
    }
    *got = want;
}

static void full_load(store_run *s, load_result *r)
{
    load_and_check(s, (uint32_t)HDC_STORE_MAX_PAYLOAD, r);
}

static uint32_t take_payload(store_run *s, fuzz_input *in, uint8_t arg, uint8_t *p)
{
    const uint32_t n = (uint32_t)fuzz_u16(in) % (s->max_len + 8U);
    uint32_t i;
    if ((arg & 1U) != 0U) {
        fuzz_bytes(in, p, n);
    } else {
        const uint8_t seed = fuzz_u8(in);
        for (i = 0U; i < n; ++i) {
            p[i] = (uint8_t)(seed + i * 31U);
        }
    }
    return n;
}

static void save(store_run *s, const uint8_t *p, uint32_t n, int32_t cut_after, bool tear)
{
    load_result after;
    hdc_store_status st;
    /* room is kept for the copies found on the medium: two at the start and after each flip */
    if (n <= s->max_len && (s->known_count + 2U * ((unsigned)MAX_FLIPS + 1U) >= (unsigned)MAX_KNOWN
                            || !remember(s, p, n))) {
        return; /* a run this long saves no more */
    }
    memcpy(s->image, s->rf.mem, s->rf.size);
    hdc_ram_flash_cut_after(&s->rf, cut_after, tear);
    st = hdc_store_save(&s->flash, p, n);
    full_load(s, &after);
    if (st == HDC_STORE_OK) {
        const uint32_t next = s->prev.newest < 0 ? 1U : s->prev.sequence + 1U;
        if (after.status != HDC_STORE_OK || after.length != n || memcmp(after.payload, p, n) != 0
            || after.health != HDC_STORE_HEALTH_GOOD || after.sequence != next) {
            violation("an accepted save does not load back as the newest, healthy copy");
        }
    } else if (st == HDC_STORE_E_ARG) {
        if (n <= s->max_len || memcmp(s->image, s->rf.mem, s->rf.size) != 0) {
            violation("a save refused as too large was not, or changed the medium");
        }
    } else {
        const bool old = s->prev.status == HDC_STORE_OK && after.status == HDC_STORE_OK
                         && after.length == s->prev.length && after.sequence == s->prev.sequence
                         && memcmp(after.payload, s->prev.payload, after.length) == 0;
        const bool new_set = after.status == HDC_STORE_OK && after.length == n
                             && memcmp(after.payload, p, n) == 0;
        if (cut_after < 0) {
            violation("a save failed with the power on");
        }
        if (!old && !new_set && !(s->prev.status != HDC_STORE_OK && after.status == HDC_STORE_EMPTY)) {
            violation("a save cut by a power loss left neither the old set nor the new one");
        }
    }
    s->prev = after;
}

static void erase(store_run *s, int32_t cut_after, bool tear)
{
    load_result after;
    hdc_store_status st;
    hdc_ram_flash_cut_after(&s->rf, cut_after, tear);
    st = hdc_store_erase(&s->flash);
    full_load(s, &after);
    if (st == HDC_STORE_OK) {
        if (after.status != HDC_STORE_EMPTY || after.health != HDC_STORE_HEALTH_EMPTY) {
            violation("an erased store is not empty");
        }
    } else if (after.status == HDC_STORE_OK
               && !(s->prev.status == HDC_STORE_OK && after.sequence == s->prev.sequence
                    && after.length == s->prev.length
                    && memcmp(after.payload, s->prev.payload, after.length) == 0)) {
        violation("an erase cut by a power loss rolled the store back to an older set");
    }
    s->prev = after;
}

/* The medium lost its power (or its controller failed) and stays so: every operation fails
 * with E_IO, a load reports health CORRUPT (not known), and no byte changes. */
static void dead_medium(store_run *s, fuzz_input *in)
{
    uint8_t p[64];
    uint32_t length = 1U, sequence = 1U;
    hdc_store_health health = HDC_STORE_HEALTH_GOOD;
    load_result after;
    /* within what the slots take: a larger one is refused before any operation (E_ARG) */
    const uint32_t n = fuzz_u8(in) % ((s->max_len < (uint32_t)sizeof p ? s->max_len : (uint32_t)sizeof p) + 1U);
    memset(p, 0x5A, sizeof p);
    memcpy(s->image, s->rf.mem, s->rf.size);
    hdc_ram_flash_cut_after(&s->rf, 0, false);
    (void)s->flash.ops->program(s->flash.ctx, 0U, p, 0U); /* the op the power goes at */
    if (hdc_store_load_checked(&s->flash, p, (uint32_t)sizeof p, &length, &sequence, &health)
            != HDC_STORE_E_IO
        || health != HDC_STORE_HEALTH_CORRUPT || length != 0U || sequence != 0U
        || hdc_store_save(&s->flash, p, n) != HDC_STORE_E_IO
        || hdc_store_erase(&s->flash) != HDC_STORE_E_IO) {
        violation("a store on a dead medium did not fail every operation with E_IO");
    }
    if (memcmp(s->image, s->rf.mem, s->rf.size) != 0) {
        violation("a store on a dead medium changed it");
    }
    full_load(s, &after);
    if (after.status != s->prev.status || after.sequence != s->prev.sequence) {
        violation("the store reads otherwise once the power is back");
    }
}

/* Any geometry over the same bytes (a port's misconfiguration): a load never crashes, never
 * reads outside the medium (ram_flash refuses it) and refuses what the store cannot lay out. */
static void other_geometry(store_run *s, fuzz_input *in)
{
    hdc_flash f = s->flash;
    uint8_t p[HDC_STORE_MAX_PAYLOAD];
    uint32_t length = 0U, sequence = 0U;
    hdc_store_health health = HDC_STORE_HEALTH_GOOD;
    hdc_store_status st;
    f.page_size = fuzz_u16(in);
    f.page_count = fuzz_u8(in);
    f.write_unit = fuzz_u8(in);
    hdc_ram_flash_cut_after(&s->rf, -1, false);
    st = hdc_store_load_checked(&f, p, (uint32_t)sizeof p, &length, &sequence, &health);
    if ((f.page_count < 2U || f.page_count % 2U != 0U || f.page_size == 0U || f.write_unit == 0U
         || f.write_unit > 64U || f.page_size % f.write_unit != 0U)
        && st != HDC_STORE_E_ARG) {
        violation("the store took a geometry it cannot lay out");
    }
    if (st == HDC_STORE_OK && length > (uint32_t)HDC_STORE_MAX_PAYLOAD) {
        violation("a load returned more than the largest payload");
    }
}

/* A drive booting on this medium says what it found (hdc_drive_boot's store_state). */
static void boot_drive(store_run *s)
{
    hdc_drive drive;
    hdc_config cfg;
    hdc_drive_limits limits;
    load_result want;
    hdc_store_origin origin;
    hdc_params_defaults(&cfg, &limits);
    if (hdc_drive_init(&drive, &cfg, &limits) != HDC_OK) {
        violation("the drive refuses the table's defaults");
    }
    expected_load(s, (uint32_t)HDC_PARAMS_STORED_BYTES, &want);
    if (want.status == HDC_STORE_EMPTY) {
        origin = want.health == HDC_STORE_HEALTH_CORRUPT ? HDC_STORE_ORIGIN_CORRUPT
                                                         : HDC_STORE_ORIGIN_DEFAULTS;
    } else if (want.status != HDC_STORE_OK
               || hdc_params_deserialise(want.payload, want.length, &cfg, &limits, 0, 0) != HDC_PARAM_OK) {
        origin = HDC_STORE_ORIGIN_REJECTED;
    } else {
        origin = want.health == HDC_STORE_HEALTH_RECOVERED ? HDC_STORE_ORIGIN_RECOVERED
                                                           : HDC_STORE_ORIGIN_LOADED;
    }
    hdc_drive_boot(&drive, &s->flash);
    if (drive.store_origin != origin) {
        violation("a booting drive reports another store state than the medium calls for");
    }
    if (hdc_params_validate(&drive.cfg, &drive.limits) != HDC_OK) {
        violation("a drive booted on the store runs a set that does not validate");
    }
    if ((drive.state == HDC_DRIVE_FAULT) != (origin == HDC_STORE_ORIGIN_REJECTED
                                             || origin == HDC_STORE_ORIGIN_CORRUPT
                                             || origin == HDC_STORE_ORIGIN_RECOVERED)) {
        violation("FAULT STORE at boot is not exactly a doubtful store");
    }
}

static void save_parameter_set(store_run *s, fuzz_input *in, uint8_t arg)
{
    hdc_config cfg;
    hdc_drive_limits limits;
    uint8_t p[HDC_PARAMS_STORED_BYTES];
    uint32_t n;
    unsigned k;
    hdc_params_defaults(&cfg, &limits);
    for (k = 0U; k < (unsigned)(arg & 3U); ++k) { /* a few writes, each checked */
        const hdc_param_info *info = hdc_param_info_at((unsigned)fuzz_u8(in) % (unsigned)HDC_PARAM_COUNT);
        if (info != NULL) {
            const float v = info->min + (info->max - info->min) * ((float)fuzz_u8(in) / 255.0f);
            (void)hdc_params_write(&cfg, &limits, info->id,
                                   info->type == (uint8_t)HDC_PARAM_TYPE_F32 ? v : (float)(int32_t)v, 0);
        }
    }
    n = hdc_params_serialise(&cfg, &limits, p, (uint32_t)sizeof p);
    if ((arg & 4U) != 0U && n > 4U) { /* a set from another firmware: a value it refuses */
        p[4U + 6U * ((unsigned)fuzz_u8(in) % ((n - 4U) / 6U)) + 5U] = 0xFFU; /* NaN or -huge */
    }
    save(s, p, n, -1, false);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    store_run s;
    fuzz_input in;
    const geometry *g;
    uint32_t slot;
    uint8_t fill;
    fuzz_input_init(&in, data, size);
    g = &GEOMETRIES[fuzz_u8(&in) % 6U];
    memset(&s, 0, sizeof s);
    if (!hdc_ram_flash_init(&s.rf, &s.flash, g->page_size, g->page_count, g->write_unit)) {
        violation("a geometry of the harness does not fit the RAM medium");
    }
    s.slot_size = g->page_size * g->page_count / 2U;
    s.span = ((uint32_t)HEADER_BYTES + g->write_unit - 1U) / g->write_unit * g->write_unit;
    s.max_len = s.slot_size - s.span < (uint32_t)HDC_STORE_MAX_PAYLOAD ? s.slot_size - s.span
                                                                      : (uint32_t)HDC_STORE_MAX_PAYLOAD;
    fill = fuzz_u8(&in);
    memset(s.rf.mem, fill, s.rf.size);
    for (slot = 0U; slot < 2U; ++slot) { /* headers and payloads of the fuzzer's making */
        const uint32_t n = (uint32_t)fuzz_u16(&in) % (s.slot_size + 1U);
        fuzz_bytes(&in, &s.rf.mem[slot * s.slot_size], n);
    }
    remember_valid_copies(&s);
    full_load(&s, &s.prev);
    while (fuzz_input_more(&in)) {
        const uint8_t op = fuzz_u8(&in);
        const uint8_t arg = (uint8_t)(op >> 4);
        uint8_t p[HDC_STORE_MAX_PAYLOAD + 8U];
        uint32_t n;
        switch (op & 15U) {
        case 0U:
            n = take_payload(&s, &in, arg, p);
            save(&s, p, n, -1, false);
            break;
        case 1U: {
            const int32_t cut = (int32_t)(fuzz_u8(&in) % 40U);
            n = take_payload(&s, &in, arg, p);
            save(&s, p, n, cut, (arg & 2U) != 0U);
            break;
        }
        case 2U: {
            load_result r;
            load_and_check(&s, (uint32_t)fuzz_u16(&in) % (s.max_len + 1U), &r);
            break;
        }
        case 3U:
            erase(&s, -1, false);
            break;
        case 4U:
            erase(&s, (int32_t)(fuzz_u8(&in) % 40U), (arg & 1U) != 0U);
            break;
        case 5U:
            if (s.flips < (unsigned)MAX_FLIPS) {
                const uint16_t at = fuzz_u16(&in);
                s.rf.mem[at % s.rf.size] ^= (uint8_t)(1U << (arg & 7U));
                s.flips++;
                remember_valid_copies(&s); /* someone else's writing, not the store's */
                full_load(&s, &s.prev);
            }
            break;
        case 6U:
            boot_drive(&s);
            break;
        case 7U:
            save_parameter_set(&s, &in, arg);
            break;
        case 8U:
            dead_medium(&s, &in);
            break;
        case 9U:
            other_geometry(&s, &in);
            break;
        default: { /* a full load (the check after every operation, on its own) */
            load_result r;
            full_load(&s, &r);
            break;
        }
        }
    }
    return 0;
}
