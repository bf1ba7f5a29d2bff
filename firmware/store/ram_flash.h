/* A flash medium in RAM with the semantics of real NOR flash, and power-cut injection: the
 * tests and the in-process bench use it. A cut after n operations makes op n+1 (and all later
 * ones) fail; with `tear` set, that op is half done first (an erase leaves the first half of
 * the page erased, a program writes the first half of its bytes), as a real cut can.
 *
 * Two sizes: hdc_ram_flash_init uses the struct's own cells (HDC_RAM_FLASH_MAX_BYTES, the
 * store's media); hdc_ram_flash_init_on uses cells the caller owns, as large as it likes (the
 * bootloader's 512 KiB flash map), plus the caller's ECC map.
 *
 * ECC mode (off unless hdc_ram_flash_set_ecc): as on the STM32G4, a write unit left torn by a
 * cut (the unit in flight of a torn program, the partly erased units of a torn erase) holds
 * data its ECC does not match, so every read that covers it fails with HDC_FLASH_E_ECC until
 * its page is erased again. */
#ifndef HDC_RAM_FLASH_H
#define HDC_RAM_FLASH_H

#include <stdbool.h>
#include <stdint.h>

#include "flash.h"

enum {
    HDC_RAM_FLASH_MAX_BYTES = 8192,
    HDC_RAM_FLASH_OWN_ECC_BYTES = 1024   /* one bit per unit of the own cells (unit >= 1 B) */
};

typedef struct {
    uint8_t *mem;           /* the cells: own_mem, or the caller's (init_on) */
    uint8_t *ecc_bad;       /* one bit per write unit: 1 = torn (reads fail in ECC mode) */
    uint32_t size;          /* page_size * page_count */
    int32_t ops_left;       /* operations (erase or program) before the power is cut; -1 = never */
    bool tear;              /* the op at the cut is half done */
    bool powered;           /* false once cut: every op fails with HDC_FLASH_E_IO */
    bool ecc;               /* ECC mode: torn units read back HDC_FLASH_E_ECC */
    uint32_t erases;        /* counters, for wear figures */
    uint32_t programs;
    uint32_t watch_offset;  /* ops (erase or program, done or torn) that touch [watch_offset, */
    uint32_t watch_len;     /* watch_offset + watch_len) are counted in watch_hits: a test's */
    uint32_t watch_hits;    /* proof that a region never saw a write. watch_len 0: none */
    uint32_t page_size;     /* geometry, set by init: the ops get only this struct as ctx */
    uint32_t write_unit;
    hdc_flash_ops ops;      /* what flash->ops points to: kept here, not in a const table,
                             * which PIC builds put in relocated data (.data.rel.ro) that
                             * the no-mutable-globals code rule rejects */
    uint8_t own_mem[HDC_RAM_FLASH_MAX_BYTES];
    uint8_t own_ecc[HDC_RAM_FLASH_OWN_ECC_BYTES];
} hdc_ram_flash;

/* Erased medium of page_count pages in the struct's own cells; fills *flash to use it. False
 * if it does not fit. */
bool hdc_ram_flash_init(hdc_ram_flash *rf, hdc_flash *flash, uint32_t page_size,
                        uint32_t page_count, uint32_t write_unit);

/* The same on the caller's cells: mem holds mem_bytes >= page_size * page_count, ecc_bad at
 * least (page_size * page_count / write_unit + 7) / 8 bytes. Both must outlive the medium. */
bool hdc_ram_flash_init_on(hdc_ram_flash *rf, hdc_flash *flash, uint8_t *mem, uint32_t mem_bytes,
                           uint8_t *ecc_bad, uint32_t ecc_bytes, uint32_t page_size,
                           uint32_t page_count, uint32_t write_unit);

/* Cut the power after n more operations (n < 0: never). Restores power first. */
void hdc_ram_flash_cut_after(hdc_ram_flash *rf, int32_t n, bool tear);

/* ECC mode on or off (the torn-unit map is kept either way). */
void hdc_ram_flash_set_ecc(hdc_ram_flash *rf, bool on);

/* Forget every torn unit (a test restoring a snapshot of the cells restores the map too:
 * copy ecc_bad). */
void hdc_ram_flash_clear_ecc(hdc_ram_flash *rf);

/* Count ops that touch [offset, offset + len) in watch_hits (reset to 0). */
void hdc_ram_flash_watch(hdc_ram_flash *rf, uint32_t offset, uint32_t len);

#endif
