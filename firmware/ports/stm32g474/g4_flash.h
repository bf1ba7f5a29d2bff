/* The parameter store's medium (firmware/store/flash.h) on the STM32G474's own flash: the
 * last pages of the 512 KiB array (RM0440 chapter 3), reserved for it by link.ld.
 *
 * Geometry comes from the part: with FLASH_OPTR.DBANK = 1 (the factory setting) the array is
 * two banks of 128 pages of 2 KiB, with DBANK = 0 one bank of 128 pages of 4 KiB (RM0440
 * 3.3.1). The region must be whole pages either way (8 KiB at 0x0807E000 is: 4 or 2 pages).
 * Programming is by 64-bit double word (write_unit 8, RM0440 3.3.7); erase by page
 * (PER/PNB/BKER, 3.3.6). Every operation waits for BSY with a bound, checks the error flags
 * and relocks the control register (LOCK) when it is done.
 *
 * State lives in the hdc_g4_flash the port owns; registers and the mapped region are passed
 * in, so host tests run it against a register-and-memory fake. */
#ifndef HDC_G4_FLASH_H
#define HDC_G4_FLASH_H

#include <stdint.h>

#include "flash.h"
#include "g4_regs.h"

enum {
    HDC_G4_FLASH_SIZE = 512 * 1024,
    HDC_G4_FLASH_PAGES_PER_BANK = 128,
    HDC_G4_FLASH_DOUBLE_WORD = 8
};

typedef struct {
    hdc_g4_flash_regs *regs;
    volatile uint32_t *region;   /* the store's first word as mapped (0x0807E000 on the part) */
    uint32_t region_offset;      /* its offset from the start of flash, bytes */
    uint32_t region_size;        /* bytes, whole pages */
    uint32_t page_size;          /* 2048 (dual bank) or 4096 (single bank) */
    uint32_t busy_poll_limit;    /* bound on each BSY wait (a 2 KiB page erase: ~22 ms) */
    uint32_t last_error_flags;   /* FLASH_SR error bits of the last failed operation */
} hdc_g4_flash;

/* Fills medium for the store: ops, ctx = flash, the page geometry from OPTR.DBANK.
 * HDC_FLASH_OK, or HDC_FLASH_E_RANGE for a region that is not whole pages inside the
 * array, NULL pointers or a misaligned mapping. */
int hdc_g4_flash_open(hdc_g4_flash *flash, hdc_g4_flash_regs *regs, volatile uint32_t *region,
                      uint32_t region_offset, uint32_t region_size, uint32_t busy_poll_limit,
                      hdc_flash *medium);

#endif
