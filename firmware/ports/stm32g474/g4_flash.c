/* hdc_flash media on the STM32G474's flash (RM0440 3.3, 3.7), the ECC-safe load and the
 * NMI that serves it. See g4_flash.h. */
#include "g4_flash.h"

#include <stddef.h>

#include "g4_mmio.h"

static int flash_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len);
static int flash_erase_page(void *ctx, uint32_t page);
static int flash_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len);

#define ECC_FLAG_WORD 32U

uint32_t hdc_g4_flash_page_size(hdc_g4_flash_regs *regs)
{
    /* RM0440 3.3.1: DBANK = 1, 2 x 128 pages of 2 KiB; DBANK = 0, 128 pages of 4 KiB */
    return ((HDC_G4_RD(regs->OPTR) & HDC_FLASH_OPTR_DBANK) != 0U) ? (uint32_t)2048U
                                                                  : (uint32_t)4096U;
}

static bool whole_pages_inside(uint32_t offset, uint32_t size, uint32_t limit, uint32_t page_size)
{
    return (offset <= limit) && (size <= (limit - offset)) && ((offset % page_size) == 0U) &&
           ((size % page_size) == 0U);
}

int hdc_g4_flash_open_window(hdc_g4_flash *flash, hdc_g4_flash_regs *regs,
                             volatile uint32_t *region, uint32_t region_offset,
                             uint32_t region_size, uint32_t write_offset, uint32_t write_size,
                             uint32_t busy_poll_limit, hdc_flash *medium)
{
    static const hdc_flash_ops G4_FLASH_OPS = {flash_read, flash_erase_page, flash_program};
    uint32_t page_size;
    if ((flash == NULL) || (regs == NULL) || (region == NULL) || (medium == NULL) ||
        (busy_poll_limit == 0U) || (((uintptr_t)region % HDC_G4_FLASH_DOUBLE_WORD) != 0U)) {
        return HDC_FLASH_E_RANGE;
    }
    page_size = hdc_g4_flash_page_size(regs);
    if ((region_size == 0U) ||
        !whole_pages_inside(region_offset, region_size, (uint32_t)HDC_G4_FLASH_SIZE, page_size) ||
        !whole_pages_inside(write_offset, write_size, region_size, page_size)) {
        return HDC_FLASH_E_RANGE;
    }
    flash->regs = regs;
    flash->region = region;
    flash->region_offset = region_offset;
    flash->region_size = region_size;
    flash->write_offset = write_offset;
    flash->write_size = write_size;
    flash->page_size = page_size;
    flash->busy_poll_limit = busy_poll_limit;
    flash->last_error_flags = 0U;
    flash->ecc_errors = 0U;
    medium->ops = &G4_FLASH_OPS;
    medium->ctx = flash;
    medium->page_size = page_size;
    medium->page_count = region_size / page_size;
    medium->write_unit = HDC_G4_FLASH_DOUBLE_WORD;
    return HDC_FLASH_OK;
}

int hdc_g4_flash_open(hdc_g4_flash *flash, hdc_g4_flash_regs *regs, volatile uint32_t *region,
                      uint32_t region_offset, uint32_t region_size, uint32_t busy_poll_limit,
                      hdc_flash *medium)
{
    /* the store keeps two copies: at least two pages, all of them its own to write */
    if ((regs == NULL) || (region_size < (2U * hdc_g4_flash_page_size(regs)))) {
        return HDC_FLASH_E_RANGE;
    }
    return hdc_g4_flash_open_window(flash, regs, region, region_offset, region_size, 0U,
                                    region_size, busy_poll_limit, medium);
}

static bool in_region(const hdc_g4_flash *f, uint32_t offset, uint32_t len)
{
    return (offset <= f->region_size) && (len <= (f->region_size - offset));
}

static bool in_window(const hdc_g4_flash *f, uint32_t offset, uint32_t len)
{
    return (offset >= f->write_offset) && ((offset - f->write_offset) <= f->write_size) &&
           (len <= (f->write_size - (offset - f->write_offset)));
}

/* One word of the region through the ECC-safe load: false on an ECC double error. */
static bool read_word(hdc_g4_flash *f, uint32_t word, uint32_t *value)
{
    const uint64_t r = hdc_g4_ecc_load(&f->region[word]);
    *value = (uint32_t)r;
    if ((r >> ECC_FLAG_WORD) != 0U) {
        f->ecc_errors = (f->ecc_errors == 0xFFFFFFFFUL) ? f->ecc_errors : (f->ecc_errors + 1U);
        return false;
    }
    return true;
}

static int flash_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    hdc_g4_flash *f = ctx;
    uint32_t i = 0U;
    if ((f == NULL) || ((dst == NULL) && (len != 0U)) || !in_region(f, offset, len)) {
        return HDC_FLASH_E_RANGE;
    }
    /* one load per word (the array is read 64 bits at a time anyway); little-endian bytes */
    while (i < len) {
        const uint32_t at = offset + i;
        uint32_t w;
        uint32_t b;
        if (!read_word(f, at / 4U, &w)) {
            return HDC_FLASH_E_ECC;
        }
        for (b = at % 4U; (b < 4U) && (i < len); ++b) {
            dst[i] = (uint8_t)(w >> (8U * b));
            ++i;
        }
    }
    return HDC_FLASH_OK;
}

static bool wait_not_busy(const hdc_g4_flash *f)
{
    uint32_t n;
    for (n = 0U; n < f->busy_poll_limit; ++n) {
        if ((HDC_G4_RD(f->regs->SR) & HDC_FLASH_SR_BSY) == 0U) {
            return true;
        }
    }
    return false;
}

/* The data cache may hold words of the region from before the operation: reset it
 * (DCRST only acts while DCEN = 0, RM0440 3.3.4). */
static void flush_data_cache(const hdc_g4_flash *f)
{
    const uint32_t acr = HDC_G4_RD(f->regs->ACR);
    if ((acr & HDC_FLASH_ACR_DCEN) == 0U) {
        return;
    }
    HDC_G4_WR(f->regs->ACR, acr & ~HDC_FLASH_ACR_DCEN);
    HDC_G4_WR(f->regs->ACR, (acr & ~HDC_FLASH_ACR_DCEN) | HDC_FLASH_ACR_DCRST);
    HDC_G4_WR(f->regs->ACR, acr & ~HDC_FLASH_ACR_DCRST);
}

static void lock(const hdc_g4_flash *f)
{
    HDC_G4_WR(f->regs->CR, HDC_FLASH_CR_LOCK);
}

/* Before any operation: not busy, no error flag left from before (a stale PGSERR would
 * refuse the next operation), control register unlocked (RM0440 3.3.5). */
static bool begin(hdc_g4_flash *f)
{
    if (!wait_not_busy(f)) {
        return false;
    }
    HDC_G4_WR(f->regs->SR, HDC_FLASH_SR_ERRORS | HDC_FLASH_SR_EOP); /* write 1 to clear */
    if ((HDC_G4_RD(f->regs->SR) & HDC_FLASH_SR_ERRORS) != 0U) {
        f->last_error_flags = HDC_G4_RD(f->regs->SR) & HDC_FLASH_SR_ERRORS;
        return false;
    }
    if ((HDC_G4_RD(f->regs->CR) & HDC_FLASH_CR_LOCK) != 0U) {
        HDC_G4_WR(f->regs->KEYR, HDC_FLASH_KEY1);
        HDC_G4_WR(f->regs->KEYR, HDC_FLASH_KEY2);
    }
    return (HDC_G4_RD(f->regs->CR) & HDC_FLASH_CR_LOCK) == 0U;
}

/* After the operation (or its failure): what went wrong, flags cleared, relocked. */
static int finish(hdc_g4_flash *f, bool completed)
{
    const uint32_t errors = HDC_G4_RD(f->regs->SR) & HDC_FLASH_SR_ERRORS;
    HDC_G4_WR(f->regs->CR, 0U);       /* PG / PER off */
    if (errors != 0U) {
        f->last_error_flags = errors;
        HDC_G4_WR(f->regs->SR, errors);
    }
    lock(f);
    flush_data_cache(f);
    return (completed && (errors == 0U)) ? HDC_FLASH_OK : HDC_FLASH_E_IO;
}

static int flash_erase_page(void *ctx, uint32_t page)
{
    hdc_g4_flash *f = ctx;
    uint32_t global_page;
    uint32_t cr;
    bool done;
    if ((f == NULL) || (page >= (f->region_size / f->page_size)) ||
        !in_window(f, page * f->page_size, f->page_size)) {
        return HDC_FLASH_E_RANGE;
    }
    if (!begin(f)) {
        return finish(f, false);
    }
    /* RM0440 3.3.6 page erase: PER, the page number in its bank (PNB) and the bank (BKER,
     * dual-bank mode), then STRT; wait for BSY to clear */
    global_page = (f->region_offset / f->page_size) + page;
    if (f->page_size == 2048U) {
        cr = (uint32_t)HDC_FLASH_CR_PER |
             ((global_page % (uint32_t)HDC_G4_FLASH_PAGES_PER_BANK) << HDC_FLASH_CR_PNB_POS);
        if (global_page >= (uint32_t)HDC_G4_FLASH_PAGES_PER_BANK) {
            cr |= (uint32_t)HDC_FLASH_CR_BKER;
        }
    } else {
        cr = (uint32_t)HDC_FLASH_CR_PER |
             ((global_page & (uint32_t)HDC_FLASH_CR_PNB_MASK) << HDC_FLASH_CR_PNB_POS);
    }
    HDC_G4_WR(f->regs->CR, cr);
    HDC_G4_WR(f->regs->CR, cr | HDC_FLASH_CR_STRT);
    done = wait_not_busy(f);
    return finish(f, done);
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static int flash_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len)
{
    hdc_g4_flash *f = ctx;
    uint32_t i;
    uint32_t w;
    if ((f == NULL) || ((src == NULL) && (len != 0U)) || !in_region(f, offset, len) ||
        !in_window(f, offset, len)) {
        return HDC_FLASH_E_RANGE;
    }
    if (((offset % HDC_G4_FLASH_DOUBLE_WORD) != 0U) || ((len % HDC_G4_FLASH_DOUBLE_WORD) != 0U)) {
        return HDC_FLASH_E_ALIGN;
    }
    /* The medium's contract: only erased bytes are programmed (the part would refuse with
     * PROGERR, RM0440 3.3.7; checked first so that the caller gets the precise reason). A
     * double word with an ECC error is not erased either. */
    for (i = 0U; i < len; i += 4U) {
        if (!read_word(f, (offset + i) / 4U, &w) || (w != 0xFFFFFFFFUL)) {
            return HDC_FLASH_E_NOT_ERASED;
        }
    }
    if (len == 0U) {
        return HDC_FLASH_OK;
    }
    if (!begin(f)) {
        return finish(f, false);
    }
    /* RM0440 3.3.7 standard programming: PG, then the two words of a double word, low
     * address first; programming starts on the second write; wait BSY per double word */
    HDC_G4_WR(f->regs->CR, HDC_FLASH_CR_PG);
    for (i = 0U; i < len; i += HDC_G4_FLASH_DOUBLE_WORD) {
        const uint32_t at = (offset + i) / 4U;
        HDC_G4_WR(f->region[at], le32(&src[i]));
        HDC_G4_WR(f->region[at + 1U], le32(&src[i + 4U]));
        if (!wait_not_busy(f) || ((HDC_G4_RD(f->regs->SR) & HDC_FLASH_SR_ERRORS) != 0U)) {
            return finish(f, false);
        }
    }
    if (finish(f, true) != (int)HDC_FLASH_OK) {
        return HDC_FLASH_E_IO;
    }
    for (i = 0U; i < len; i += 4U) { /* read back: a program that did not take is an error */
        if (!read_word(f, (offset + i) / 4U, &w) || (w != le32(&src[i]))) {
            return HDC_FLASH_E_IO;
        }
    }
    return HDC_FLASH_OK;
}

/* ---- the NMI's decision ---------------------------------------------------------------- */

enum { FRAME_R0 = 0, FRAME_R1 = 1, FRAME_PC = 6, THUMB_LOAD_BYTES = 2 };

bool hdc_g4_flash_ecc_nmi(hdc_g4_flash_regs *regs, uint32_t frame[8], uint32_t load_pc,
                          uint32_t end_pc)
{
    uint32_t eccr;
    uint32_t at;
    uint32_t pc;
    if ((regs == NULL) || (frame == NULL)) {
        return false;
    }
    eccr = HDC_G4_RD(regs->ECCR);
    pc = frame[FRAME_PC];
    if (((eccr & HDC_FLASH_ECCR_ECCD) == 0U) || ((eccr & HDC_FLASH_ECCR_SYSF_ECC) != 0U) ||
        (pc < load_pc) || (pc > end_pc)) {
        return false; /* another NMI source, ST's system flash, or not our load: fatal */
    }
    at = eccr & (uint32_t)HDC_FLASH_ECCR_ADDR_MASK;
    if (((HDC_G4_RD(regs->OPTR) & HDC_FLASH_OPTR_DBANK) != 0U) &&
        ((eccr & HDC_FLASH_ECCR_BK_ECC) != 0U)) {
        at += (uint32_t)HDC_G4_FLASH_BANK_SIZE;
    }
    if ((at < (uint32_t)HDC_G4_ECC_HANDLED_FROM) || (at >= (uint32_t)HDC_G4_ECC_HANDLED_TO)) {
        return false; /* the bootloader's own pages: its code may be damaged, stop */
    }
    /* ECCD and ECCC are write-1-to-clear: clear ECCD only, keep ECCCIE as it was */
    HDC_G4_WR(regs->ECCR, (eccr & HDC_FLASH_ECCR_ECCCIE) | HDC_FLASH_ECCR_ECCD);
    frame[FRAME_R0] = 0xFFFFFFFFUL;
    frame[FRAME_R1] = 1U;
    if (pc == load_pc) {
        frame[FRAME_PC] = load_pc + (uint32_t)THUMB_LOAD_BYTES; /* the load was not done */
    }
    return true;
}

#if !(defined(HDC_G4_FAKE_BUS) && HDC_G4_FAKE_BUS)
/* The ECC-safe load (AAPCS: the address in r0, the 64-bit result in r0:r1). r1 = 0, one
 * 16-bit ldr, then dsb + isb: the load has completed and a pending NMI is taken before the
 * return, so the stacked PC is one of ldr .. bx and the handler's r1 = 1 reaches the caller. */
__asm__(
    "    .pushsection .text.hdc_g4_ecc_load,\"ax\",%progbits\n"
    "    .syntax unified\n"
    "    .thumb\n"
    "    .global hdc_g4_ecc_load\n"
    "    .global hdc_g4_ecc_load_insn\n"
    "    .global hdc_g4_ecc_load_end\n"
    "    .type hdc_g4_ecc_load, %function\n"
    "    .thumb_func\n"
    "hdc_g4_ecc_load:\n"
    "    movs r1, #0\n"
    "hdc_g4_ecc_load_insn:\n"
    "    ldr r0, [r0]\n"
    "    dsb\n"
    "    isb\n"
    "hdc_g4_ecc_load_end:\n"
    "    bx lr\n"
    "    .size hdc_g4_ecc_load, . - hdc_g4_ecc_load\n"
    "    .popsection\n");

#endif
