/* Power-cut injection (see boot_cut.h). */
#define _POSIX_C_SOURCE 200809L
#include "boot_cut.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>

static int cut_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len);
static int cut_erase_page(void *ctx, uint32_t page);
static int cut_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len);

/* The power goes now: SIGKILL cannot be caught, so nothing after this runs. */
static void power_cut(const hdc_boot_cut *cut, const char *what, uint32_t where)
{
    (void)fprintf(stderr, "boot-cut: power cut at flash op %lu (%s %lu%s)\n",
            (unsigned long)cut->ops_done + 1UL, what, (unsigned long)where,
            cut->tear ? ", torn" : "");
    (void)fflush(stderr);
    (void)raise(SIGKILL);
}

/* True: the op goes ahead; false: this is the op at the cut (which does not return). */
static bool op_survives(hdc_boot_cut *cut)
{
    if (cut->ops_left == 0) {
        return false;
    }
    if (cut->ops_left > 0) {
        cut->ops_left--;
    }
    return true;
}

static int cut_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    const hdc_boot_cut *cut = (const hdc_boot_cut *)ctx;
    return cut->inner.ops->read(cut->inner.ctx, offset, dst, len);
}

static int cut_erase_page(void *ctx, uint32_t page)
{
    hdc_boot_cut *cut = (hdc_boot_cut *)ctx;
    int rc;
    if (page >= cut->inner.page_count) {
        return HDC_FLASH_E_RANGE; /* refused before the array is touched: no op (ram_flash.c) */
    }
    if (!op_survives(cut)) {
        if (cut->tear) {
            (void)hdc_flash_file_tear_erase(cut->file, page);
        }
        power_cut(cut, "erase page", page);
    }
    rc = cut->inner.ops->erase_page(cut->inner.ctx, page);
    if (rc == (int)HDC_FLASH_OK) {
        cut->ops_done++;
        if (cut->trace) {
            (void)fprintf(stderr, "flash op %lu: erase page %lu\n", (unsigned long)cut->ops_done,
                    (unsigned long)page);
        }
    }
    return rc;
}

/* A program the medium would refuse (range, alignment, not erased) is no op: checked first,
 * as the medium checks it, by reading the target bytes. */
static bool program_acceptable(const hdc_boot_cut *cut, uint32_t offset, uint32_t len)
{
    uint8_t cur[64];
    uint32_t off;
    uint32_t n;
    uint32_t i;
    const uint32_t size = cut->inner.page_size * cut->inner.page_count;
    if ((offset > size) || (len > (size - offset)) || (len == 0U)
        || ((offset % cut->inner.write_unit) != 0U) || ((len % cut->inner.write_unit) != 0U)) {
        return false;
    }
    for (off = 0U; off < len; off += n) {
        const uint32_t rest = len - off;
        n = (rest < (uint32_t)sizeof(cur)) ? rest : (uint32_t)sizeof(cur);
        if (cut->inner.ops->read(cut->inner.ctx, offset + off, cur, n) != (int)HDC_FLASH_OK) {
            return false;
        }
        for (i = 0U; i < n; ++i) {
            if (cur[i] != 0xFFU) {
                return false;
            }
        }
    }
    return true;
}

static int cut_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len)
{
    hdc_boot_cut *cut = (hdc_boot_cut *)ctx;
    int rc;
    if ((src != NULL) && program_acceptable(cut, offset, len) && !op_survives(cut)) {
        if (cut->tear) {
            (void)hdc_flash_file_tear_program(cut->file, offset, src, len);
        }
        power_cut(cut, "program at", offset);
    }
    rc = cut->inner.ops->program(cut->inner.ctx, offset, src, len);
    if ((rc == (int)HDC_FLASH_OK) && (len > 0U)) {
        cut->ops_done++;
        if (cut->trace) {
            (void)fprintf(stderr, "flash op %lu: program %lu bytes at 0x%05lX\n",
                    (unsigned long)cut->ops_done, (unsigned long)len, (unsigned long)offset);
        }
    }
    return rc;
}

void hdc_boot_cut_wrap(hdc_boot_cut *cut, hdc_flash *flash, hdc_flash_file *file,
                       int32_t after_ops, bool tear, bool trace)
{
    (void)memset(cut, 0, sizeof(*cut));
    cut->inner = *flash;
    cut->file = file;
    cut->ops_left = (after_ops < 0) ? -1 : after_ops;
    cut->tear = tear;
    cut->trace = trace;
    cut->ops.read = cut_read;
    cut->ops.erase_page = cut_erase_page;
    cut->ops.program = cut_program;
    flash->ops = &cut->ops;
    flash->ctx = cut;
}

int32_t hdc_boot_cut_left(const hdc_boot_cut *cut)
{
    return cut->ops_left;
}
