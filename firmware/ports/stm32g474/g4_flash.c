/* Flash backend of the parameter store on the STM32G474 (RM0440 3.3, 3.7). See g4_flash.h. */
#include "g4_flash.h"

#include <stdbool.h>
#include <stddef.h>

#include "g4_mmio.h"

static int flash_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len);
static int flash_erase_page(void *ctx, uint32_t page);
static int flash_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len);

int hdc_g4_flash_open(hdc_g4_flash *flash, hdc_g4_flash_regs *regs, volatile uint32_t *region,
                      uint32_t region_offset, uint32_t region_size, uint32_t busy_poll_limit,
                      hdc_flash *medium)
{
    static const hdc_flash_ops G4_FLASH_OPS = {flash_read, flash_erase_page, flash_program};
    uint32_t page_size;
    if ((flash == NULL) || (regs == NULL) || (region == NULL) || (medium == NULL) ||
        (busy_poll_limit == 0U) || (((uintptr_t)region % HDC_G4_FLASH_DOUBLE_WORD) != 0U)) {
        return HDC_FLASH_E_RANGE;
    }
    /* RM0440 3.3.1: DBANK = 1, 2 x 128 pages of 2 KiB; DBANK = 0, 128 pages of 4 KiB */
    page_size = ((HDC_G4_RD(regs->OPTR) & HDC_FLASH_OPTR_DBANK) != 0U) ? (uint32_t)2048U
                                                                       : (uint32_t)4096U;
    if ((region_size == 0U) || (region_offset > (uint32_t)HDC_G4_FLASH_SIZE) ||
        (region_size > ((uint32_t)HDC_G4_FLASH_SIZE - region_offset)) ||
        ((region_offset % page_size) != 0U) || ((region_size % page_size) != 0U) ||
        ((region_size / page_size) < 2U)) {
        return HDC_FLASH_E_RANGE;
    }
    flash->regs = regs;
    flash->region = region;
    flash->region_offset = region_offset;
    flash->region_size = region_size;
    flash->page_size = page_size;
    flash->busy_poll_limit = busy_poll_limit;
    flash->last_error_flags = 0U;
    medium->ops = &G4_FLASH_OPS;
    medium->ctx = flash;
    medium->page_size = page_size;
    medium->page_count = region_size / page_size;
    medium->write_unit = HDC_G4_FLASH_DOUBLE_WORD;
    return HDC_FLASH_OK;
}

static bool in_region(const hdc_g4_flash *f, uint32_t offset, uint32_t len)
{
    return (offset <= f->region_size) && (len <= (f->region_size - offset));
}

static int flash_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    const hdc_g4_flash *f = ctx;
    uint32_t i;
    if ((f == NULL) || ((dst == NULL) && (len != 0U)) || !in_region(f, offset, len)) {
        return HDC_FLASH_E_RANGE;
    }
    /* word reads (the array is read 64 bits at a time anyway); little-endian bytes */
    for (i = 0U; i < len; ++i) {
        const uint32_t at = offset + i;
        dst[i] = (uint8_t)(f->region[at / 4U] >> (8U * (at % 4U)));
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
    if ((f == NULL) || (page >= (f->region_size / f->page_size))) {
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
    if ((f == NULL) || ((src == NULL) && (len != 0U)) || !in_region(f, offset, len)) {
        return HDC_FLASH_E_RANGE;
    }
    if (((offset % HDC_G4_FLASH_DOUBLE_WORD) != 0U) || ((len % HDC_G4_FLASH_DOUBLE_WORD) != 0U)) {
        return HDC_FLASH_E_ALIGN;
    }
    /* The medium's contract: only erased bytes are programmed (the part would refuse with
     * PROGERR, RM0440 3.3.7; checked first so that the caller gets the precise reason) */
    for (i = 0U; i < len; i += 4U) {
        if (f->region[(offset + i) / 4U] != 0xFFFFFFFFUL) {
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
        const uint32_t w = (offset + i) / 4U;
        HDC_G4_WR(f->region[w], le32(&src[i]));
        HDC_G4_WR(f->region[w + 1U], le32(&src[i + 4U]));
        if (!wait_not_busy(f) || (HDC_G4_RD(f->regs->SR) & HDC_FLASH_SR_ERRORS) != 0U) {
            return finish(f, false);
        }
    }
    if (finish(f, true) != (int)HDC_FLASH_OK) {
        return HDC_FLASH_E_IO;
    }
    for (i = 0U; i < len; i += 4U) { /* read back: a program that did not take is an error */
        if (f->region[(offset + i) / 4U] != le32(&src[i])) {
            return HDC_FLASH_E_IO;
        }
    }
    return HDC_FLASH_OK;
}
