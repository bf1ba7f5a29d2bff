/* Power-cut injection for the process-level tests of the update (tests/boot): a wrapper around
 * the file-backed flash that counts erase and program operations and, at the chosen one, cuts
 * the power the way a real cut does: the op is left undone or torn (flash_file.h's tear), the
 * file synced, and the process dies by SIGKILL at once (no handler, no clean-up, no reply on
 * the bus). Compiled into hdc-boot and hdc-drive, so one count runs across the execs of a
 * power-on (hdc-boot -> hdc-drive -> hdc-boot): each passes what is left to the next.
 * Reads are never counted. Without a cut armed it only counts (and traces, if asked). */
#ifndef HDC_BOOT_CUT_H
#define HDC_BOOT_CUT_H

#include <stdbool.h>
#include <stdint.h>

#include "flash.h"
#include "flash_file.h"

typedef struct {
    hdc_flash inner;       /* the file's own medium */
    hdc_flash_file *file;  /* for the torn op */
    hdc_flash_ops ops;     /* the wrapper's table: kept here, not in a const table (see
                            * ram_flash.h: no relocated data in PIC/PIE builds) */
    int32_t ops_left;      /* ops that still complete before the cut; -1: never */
    bool tear;             /* the op at the cut is torn, not just not done */
    bool trace;            /* one line per op on stderr: "flash op K: erase page P" */
    uint32_t ops_done;     /* completed erase and program ops in this process */
} hdc_boot_cut;

/* Wraps *flash (the file's medium, from hdc_flash_file_open) in place. after_ops < 0: no cut. */
void hdc_boot_cut_wrap(hdc_boot_cut *cut, hdc_flash *flash, hdc_flash_file *file,
                       int32_t after_ops, bool tear, bool trace);

/* Ops still allowed before the cut (-1: none armed): what an exec passes on. */
int32_t hdc_boot_cut_left(const hdc_boot_cut *cut);

#endif
