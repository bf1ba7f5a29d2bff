/* A flash medium in RAM with the semantics of real NOR flash, and power-cut injection: the
 * tests and the in-process bench use it. A cut after n operations makes op n+1 (and all later
 * ones) fail; with `tear` set, that op is half done first (an erase leaves the first half of
 * the page erased, a program writes the first half of its bytes), as a real cut can. */
#ifndef HDC_RAM_FLASH_H
#define HDC_RAM_FLASH_H

#include <stdbool.h>
#include <stdint.h>

#include "flash.h"

enum { HDC_RAM_FLASH_MAX_BYTES = 8192 };

typedef struct {
    uint8_t mem[HDC_RAM_FLASH_MAX_BYTES];
    uint32_t size;          /* page_size * page_count */
    int32_t ops_left;       /* operations (erase or program) before the power is cut; -1 = never */
    bool tear;              /* the op at the cut is half done */
    bool powered;           /* false once cut: every op fails with HDC_FLASH_E_IO */
    uint32_t erases;        /* counters, for wear figures */
    uint32_t programs;
    uint32_t page_size;     /* geometry, set by init: the ops get only this struct as ctx */
    uint32_t write_unit;
    hdc_flash_ops ops;      /* what flash->ops points to: kept here, not in a const table,
                             * which PIC builds put in relocated data (.data.rel.ro) that
                             * the no-mutable-globals code rule rejects */
} hdc_ram_flash;

/* Erased medium of page_count pages; fills *flash to use it. False if it does not fit. */
bool hdc_ram_flash_init(hdc_ram_flash *rf, hdc_flash *flash, uint32_t page_size,
                        uint32_t page_count, uint32_t write_unit);

/* Cut the power after n more operations (n < 0: never). Restores power first. */
void hdc_ram_flash_cut_after(hdc_ram_flash *rf, int32_t n, bool tear);

#endif
