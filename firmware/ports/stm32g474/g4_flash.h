/* hdc_flash media (firmware/store/flash.h) on the STM32G474's own flash (RM0440 chapter 3):
 * the parameter store's last 8 KiB, the bootloader's whole array, and the application's
 * one-page window for its confirm mark.
 *
 * Geometry comes from the part: with FLASH_OPTR.DBANK = 1 (the factory setting) the array is
 * two banks of 128 pages of 2 KiB, with DBANK = 0 one bank of 128 pages of 4 KiB (RM0440
 * 3.3.1). A region is whole pages either way (every boundary of the map is a multiple of
 * 8 KiB). Programming is by 64-bit double word (write_unit 8, RM0440 3.3.7); erase by page
 * (PER/PNB/BKER, 3.3.6: the page number within its bank, BKER for bank 2). Every operation
 * waits for BSY with a bound, checks the error flags and relocks the control register (LOCK)
 * when it is done.
 *
 * A region is readable as a whole; erase and program are refused (HDC_FLASH_E_RANGE) outside
 * its write window: the store writes all of its region, the bootloader's whole-array medium
 * only the two slots, the application's only its own slot's header page (the confirm mark).
 *
 * ECC (RM0440 3.3.9): a power cut during a double-word program or a page erase can leave data
 * and ECC inconsistent; a read of that double word then raises an ECC double error, which
 * the part signals as an NMI and an unhandled one stops the core for good. Every read of
 * flash data here (the medium's reads, the erased check before a program, the read-back
 * after it) is one ECC-safe load: the NMI handler (hdc_g4_flash_nmi) recognises a double
 * error raised by that load in the slots, the reserved pages or the store, clears it and
 * makes the load return an error flag; the read then returns HDC_FLASH_E_ECC. The same NMI
 * anywhere else (an instruction fetch, the bootloader's pages, another NMI source) stays
 * fatal.
 *
 * State lives in the hdc_g4_flash the port owns; registers and the mapped region are passed
 * in, so host tests run it against a register-and-memory fake (tests/stm32/fake_g4.c, which
 * also plays the NMI: with HDC_G4_FAKE_BUS the ECC-safe load is the fake's). */
#ifndef HDC_G4_FLASH_H
#define HDC_G4_FLASH_H

#include <stdbool.h>
#include <stdint.h>

#include "flash.h"
#include "g4_regs.h"

enum {
    HDC_G4_FLASH_SIZE = 512 * 1024,
    HDC_G4_FLASH_PAGES_PER_BANK = 128,
    HDC_G4_FLASH_BANK_SIZE = 256 * 1024, /* dual-bank mode: bank 2 starts at 0x08040000 */
    HDC_G4_FLASH_DOUBLE_WORD = 8,
    /* flash offsets where an ECC double error of the ECC-safe load is handled: everything
     * after the bootloader's 48 KiB (slots, reserved pages, store) */
    HDC_G4_ECC_HANDLED_FROM = 0xC000,
    HDC_G4_ECC_HANDLED_TO = 0x80000
};

typedef struct {
    hdc_g4_flash_regs *regs;
    volatile uint32_t *region;   /* the region's first word as mapped (0x0807E000 for the store) */
    uint32_t region_offset;      /* its offset from the start of flash, bytes */
    uint32_t region_size;        /* bytes, whole pages */
    uint32_t write_offset;       /* erase/program window, relative to the region, whole pages */
    uint32_t write_size;         /* 0: read-only */
    uint32_t page_size;          /* 2048 (dual bank) or 4096 (single bank) */
    uint32_t busy_poll_limit;    /* bound on each BSY wait (a 2 KiB page erase: ~22 ms) */
    uint32_t last_error_flags;   /* FLASH_SR error bits of the last failed operation */
    uint32_t ecc_errors;         /* reads that met an ECC double error (saturating) */
} hdc_g4_flash;

/* The page size the part runs with: 2048 (OPTR.DBANK = 1) or 4096. */
uint32_t hdc_g4_flash_page_size(hdc_g4_flash_regs *regs);

/* The parameter store's medium: ops, ctx = flash, the page geometry from OPTR.DBANK; the
 * whole region writable. HDC_FLASH_OK, or HDC_FLASH_E_RANGE for a region that is not at
 * least two whole pages inside the array (the store keeps two copies), NULL pointers or a
 * misaligned mapping. */
int hdc_g4_flash_open(hdc_g4_flash *flash, hdc_g4_flash_regs *regs, volatile uint32_t *region,
                      uint32_t region_offset, uint32_t region_size, uint32_t busy_poll_limit,
                      hdc_flash *medium);

/* Any region of one or more whole pages (the whole array: offset 0, 512 KiB), writable only
 * in [write_offset, write_offset + write_size) relative to it (whole pages inside the region;
 * write_size 0: read-only). HDC_FLASH_E_RANGE for anything else. */
int hdc_g4_flash_open_window(hdc_g4_flash *flash, hdc_g4_flash_regs *regs,
                             volatile uint32_t *region, uint32_t region_offset,
                             uint32_t region_size, uint32_t write_offset, uint32_t write_size,
                             uint32_t busy_poll_limit, hdc_flash *medium);

/* ---- the ECC-safe load and its NMI ----------------------------------------------------
 * One 32-bit load of *addr. The low word of the result is the value, the high word 0, or 1
 * if the load met an ECC double error that the NMI handler took (the value is then
 * 0xFFFFFFFF). On the part an assembly routine (g4_flash.c); in the host tests the fake's. */
uint64_t hdc_g4_ecc_load(const volatile uint32_t *addr);

/* The NMI's decision (the NMI entry is board.c's hdc_g4_nmi_handler), apart from the
 * exception entry so that host tests run it. frame: the
 * stacked r0, r1, r2, r3, r12, lr, pc, xPSR; load_pc..end_pc: the ECC-safe load's instruction
 * and the last instruction before its return (the NMI of a load is taken on one of them).
 * True if it was an ECC double error of that load at a handled flash offset: ECCD cleared,
 * r1 = 1 and r0 = 0xFFFFFFFF in the frame (and pc past the load if it was not done). False
 * otherwise: the caller treats the NMI as fatal. */
bool hdc_g4_flash_ecc_nmi(hdc_g4_flash_regs *regs, uint32_t frame[8], uint32_t load_pc,
                          uint32_t end_pc);

/* The load's instruction and its return (labels of the assembly routine: only their
 * addresses are used, for the NMI's stacked-PC check). Not in the host tests' builds. */
extern const uint16_t hdc_g4_ecc_load_insn;
extern const uint16_t hdc_g4_ecc_load_end;

#endif
