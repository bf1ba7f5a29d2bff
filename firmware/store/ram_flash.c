/* The RAM flash medium: NOR semantics and power-cut injection (see ram_flash.h).
 *
 * What a cut does, and why it is modelled so:
 * - Arguments are checked before anything else: a real flash controller refuses a bad
 *   address, alignment or a program over programmed bytes before it touches the array, so a
 *   refused op is not an "operation" for the power-cut counter and changes nothing.
 * - The op at the cut fails with HDC_FLASH_E_IO and the medium stays unpowered (reads fail
 *   too) until hdc_ram_flash_cut_after() "reboots" it.
 * - Torn erase: the first half of the page is erased (0xFF); the second half is partly
 *   erased, each byte old | noise. An erase only ever sets bits, so any such value is one a
 *   real cut can leave, and it is harsher than leaving the old bytes intact.
 * - Torn program: the STM32G4 programs one write unit (double word) after the other, so the
 *   first half of the units (rounded down) is fully written, the unit in flight is torn and
 *   the rest is untouched. The torn unit becomes old & noise: programming only clears bits,
 *   so every torn byte is some "old & x"; we let x be arbitrary rather than "new | x" (the
 *   physically likelier subset), which makes the garbage harsher than a real cut's.
 * - ECC mode: the units such a tear leaves (the unit in flight of a program, every unit of the
 *   partly erased half of a page) are marked in ecc_bad; a read covering a marked unit fails
 *   with HDC_FLASH_E_ECC, as the STM32G4's ECC double-error detection does, until an erase of
 *   the page completes. The map is kept with ECC mode off too, so a test can switch it on
 *   after the fact.
 * The noise is a hash of the address and the wear counters: deterministic, so a failing
 * test replays exactly, and no mutable state outside the struct (the ops table too lives in
 * the struct: the code rules allow no writable data, and a PIC build puts a const table of
 * function pointers in relocated .data.rel.ro). */
#include "ram_flash.h"

#include <stddef.h>
#include <string.h>

static int ram_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len);
static int ram_erase_page(void *ctx, uint32_t page);
static int ram_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len);

/* A 32-bit integer hash (the "lowbias32" finaliser): well-spread noise bytes from an index. */
static uint32_t mix32(uint32_t x)
{
    uint32_t h = x;
    h ^= h >> 16;
    h *= 0x7FEB352DU;
    h ^= h >> 15;
    h *= 0x846CA68BU;
    h ^= h >> 16;
    return h;
}

static uint8_t noise(const hdc_ram_flash *rf, uint32_t addr)
{
    uint32_t seed = mix32((rf->erases * 0x9E3779B9U) + rf->programs);
    return (uint8_t)(mix32(seed ^ addr) >> 8);
}

/* Torn-unit map: one bit per write unit. */
static void set_ecc_bad(hdc_ram_flash *rf, uint32_t offset, uint32_t len, bool bad)
{
    uint32_t u;
    uint32_t first = offset / rf->write_unit;
    uint32_t end = (offset + len + rf->write_unit - 1U) / rf->write_unit;
    for (u = first; u < end; ++u) {
        if (bad) {
            rf->ecc_bad[u / 8U] = (uint8_t)(rf->ecc_bad[u / 8U] | (uint8_t)(1U << (u % 8U)));
        } else {
            rf->ecc_bad[u / 8U] = (uint8_t)(rf->ecc_bad[u / 8U] & (uint8_t)~(1U << (u % 8U)));
        }
    }
}

static bool any_ecc_bad(const hdc_ram_flash *rf, uint32_t offset, uint32_t len)
{
    uint32_t u;
    uint32_t first = offset / rf->write_unit;
    uint32_t end = (offset + len + rf->write_unit - 1U) / rf->write_unit;
    for (u = first; u < end; ++u) {
        if ((rf->ecc_bad[u / 8U] & (uint8_t)(1U << (u % 8U))) != 0U) {
            return true;
        }
    }
    return false;
}

/* Counts an op touching [offset, offset + len) against the watched region. */
static void watch(hdc_ram_flash *rf, uint32_t offset, uint32_t len)
{
    if ((rf->watch_len > 0U) && (offset < (rf->watch_offset + rf->watch_len))
        && (rf->watch_offset < (offset + len))) {
        rf->watch_hits++;
    }
}

static bool in_range(const hdc_ram_flash *rf, uint32_t offset, uint32_t len)
{
    /* written so that offset + len cannot overflow */
    return (offset <= rf->size) && (len <= (rf->size - offset));
}

/* Counts one erase/program op against the cut. True: go ahead; false: the power goes now. */
static bool survives_op(hdc_ram_flash *rf)
{
    if (rf->ops_left == 0) {
        rf->powered = false;
        return false;
    }
    if (rf->ops_left > 0) {
        rf->ops_left--;
    }
    return true;
}

static int ram_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    const hdc_ram_flash *rf = (const hdc_ram_flash *)ctx;
    if ((rf == NULL) || !rf->powered) {
        return HDC_FLASH_E_IO;
    }
    if (!in_range(rf, offset, len) || ((dst == NULL) && (len > 0U))) {
        return HDC_FLASH_E_RANGE;
    }
    if (rf->ecc && (len > 0U) && any_ecc_bad(rf, offset, len)) {
        return HDC_FLASH_E_ECC;
    }
    if (len > 0U) {
        (void)memcpy(dst, &rf->mem[offset], len);
    }
    return HDC_FLASH_OK;
}

static int ram_erase_page(void *ctx, uint32_t page)
{
    hdc_ram_flash *rf = (hdc_ram_flash *)ctx;
    uint32_t base;
    uint32_t half;
    uint32_t i;
    if ((rf == NULL) || !rf->powered) {
        return HDC_FLASH_E_IO;
    }
    if ((rf->page_size == 0U) || (page >= (rf->size / rf->page_size))) {
        return HDC_FLASH_E_RANGE;
    }
    base = page * rf->page_size;
    if (!survives_op(rf)) {
        if (rf->tear) {
            watch(rf, base, rf->page_size);
            half = rf->page_size / 2U;
            (void)memset(&rf->mem[base], 0xFF, half);
            set_ecc_bad(rf, base, half, false);
            for (i = half; i < rf->page_size; ++i) {
                rf->mem[base + i] = (uint8_t)(rf->mem[base + i] | noise(rf, base + i));
            }
            set_ecc_bad(rf, base + half, rf->page_size - half, true);
            rf->erases++;
        }
        return HDC_FLASH_E_IO;
    }
    watch(rf, base, rf->page_size);
    (void)memset(&rf->mem[base], 0xFF, rf->page_size);
    set_ecc_bad(rf, base, rf->page_size, false);
    rf->erases++;
    return HDC_FLASH_OK;
}

static int ram_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len)
{
    hdc_ram_flash *rf = (hdc_ram_flash *)ctx;
    uint32_t i;
    uint32_t done;
    uint32_t torn_end;
    if ((rf == NULL) || !rf->powered) {
        return HDC_FLASH_E_IO;
    }
    if (!in_range(rf, offset, len) || ((src == NULL) && (len > 0U))) {
        return HDC_FLASH_E_RANGE;
    }
    if ((rf->write_unit == 0U) || ((offset % rf->write_unit) != 0U)
        || ((len % rf->write_unit) != 0U)) {
        return HDC_FLASH_E_ALIGN;
    }
    for (i = 0U; i < len; ++i) {
        if (rf->mem[offset + i] != 0xFFU) {
            return HDC_FLASH_E_NOT_ERASED; /* checked in full first: nothing is written */
        }
    }
    if (!survives_op(rf)) {
        if (rf->tear && (len > 0U)) {
            watch(rf, offset, len);
            done = (len / rf->write_unit / 2U) * rf->write_unit;
            (void)memcpy(&rf->mem[offset], src, done);
            torn_end = done + rf->write_unit;
            for (i = done; i < torn_end; ++i) {
                rf->mem[offset + i] = (uint8_t)(rf->mem[offset + i] & noise(rf, offset + i));
            }
            set_ecc_bad(rf, offset + done, rf->write_unit, true);
            rf->programs++;
        }
        return HDC_FLASH_E_IO;
    }
    watch(rf, offset, len);
    if (len > 0U) {
        (void)memcpy(&rf->mem[offset], src, len);
    }
    rf->programs++;
    return HDC_FLASH_OK;
}

/* Common part of both inits: the caller has checked the geometry against the cells. */
static void start(hdc_ram_flash *rf, hdc_flash *flash, uint32_t page_size, uint32_t page_count,
                  uint32_t write_unit)
{
    rf->size = page_size * page_count;
    (void)memset(rf->mem, 0xFF, rf->size);
    (void)memset(rf->ecc_bad, 0, ((rf->size / write_unit) + 7U) / 8U);
    rf->ops_left = -1;
    rf->tear = false;
    rf->powered = true;
    rf->ecc = false;
    rf->erases = 0U;
    rf->programs = 0U;
    rf->watch_offset = 0U;
    rf->watch_len = 0U;
    rf->watch_hits = 0U;
    rf->page_size = page_size;
    rf->write_unit = write_unit;
    rf->ops.read = ram_read;
    rf->ops.erase_page = ram_erase_page;
    rf->ops.program = ram_program;
    flash->ops = &rf->ops;
    flash->ctx = rf;
    flash->page_size = page_size;
    flash->page_count = page_count;
    flash->write_unit = write_unit;
}

static bool geometry_ok(uint32_t page_size, uint32_t page_count, uint32_t write_unit,
                        uint32_t mem_bytes)
{
    return (page_size != 0U) && (page_count != 0U) && (write_unit != 0U)
        && ((page_size % write_unit) == 0U) && (page_count <= (mem_bytes / page_size));
}

bool hdc_ram_flash_init(hdc_ram_flash *rf, hdc_flash *flash, uint32_t page_size,
                        uint32_t page_count, uint32_t write_unit)
{
    if ((rf == NULL) || (flash == NULL)
        || !geometry_ok(page_size, page_count, write_unit, (uint32_t)HDC_RAM_FLASH_MAX_BYTES)) {
        return false;
    }
    (void)memset(rf, 0, sizeof(*rf));
    (void)memset(rf->own_mem, 0xFF, sizeof(rf->own_mem));
    rf->mem = rf->own_mem;
    rf->ecc_bad = rf->own_ecc;  /* 1 bit per unit, unit >= 1 B: always big enough */
    start(rf, flash, page_size, page_count, write_unit);
    return true;
}

bool hdc_ram_flash_init_on(hdc_ram_flash *rf, hdc_flash *flash, uint8_t *mem, uint32_t mem_bytes,
                           uint8_t *ecc_bad, uint32_t ecc_bytes, uint32_t page_size,
                           uint32_t page_count, uint32_t write_unit)
{
    if ((rf == NULL) || (flash == NULL) || (mem == NULL) || (ecc_bad == NULL)
        || !geometry_ok(page_size, page_count, write_unit, mem_bytes)
        || (((((page_size * page_count) / write_unit) + 7U) / 8U) > ecc_bytes)) {
        return false;
    }
    (void)memset(rf, 0, sizeof(*rf));
    rf->mem = mem;
    rf->ecc_bad = ecc_bad;
    start(rf, flash, page_size, page_count, write_unit);
    return true;
}

void hdc_ram_flash_cut_after(hdc_ram_flash *rf, int32_t n, bool tear)
{
    if (rf == NULL) {
        return;
    }
    rf->powered = true;
    rf->ops_left = (n < 0) ? -1 : n;
    rf->tear = tear;
}

void hdc_ram_flash_set_ecc(hdc_ram_flash *rf, bool on)
{
    if (rf != NULL) {
        rf->ecc = on;
    }
}

void hdc_ram_flash_clear_ecc(hdc_ram_flash *rf)
{
    if ((rf != NULL) && (rf->ecc_bad != NULL) && (rf->write_unit != 0U)) {
        (void)memset(rf->ecc_bad, 0, ((rf->size / rf->write_unit) + 7U) / 8U);
    }
}

void hdc_ram_flash_watch(hdc_ram_flash *rf, uint32_t offset, uint32_t len)
{
    if (rf != NULL) {
        rf->watch_offset = offset;
        rf->watch_len = len;
        rf->watch_hits = 0U;
    }
}
