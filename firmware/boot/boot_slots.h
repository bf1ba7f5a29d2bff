/* The slot writer: the only code that erases or programs slot pages (design 3.3). It takes
 * offsets relative to one target slot and refuses anything outside it, so a download can never
 * touch the bootloader, the other slot or the parameter store. Erase always does the slot's
 * header page first: from that op on the slot is no candidate. The mark writer programs one
 * mark double word in a slot's header page and nothing else (the application's confirm, the
 * bootloader's tried and installed marks).
 *
 * Results are hdc_flash results (flash.h): HDC_FLASH_E_RANGE for a refusal. */
#ifndef HDC_BOOT_SLOTS_H
#define HDC_BOOT_SLOTS_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_image.h"
#include "boot_map.h"
#include "flash.h"

typedef struct {
    const hdc_flash *flash;
    hdc_boot_slot slot;            /* NONE: closed, every op refused */
    uint32_t base;                 /* medium offset of the slot */
    void (*kick)(void *ctx);       /* optional, between page erases */
    void *kick_ctx;
} hdc_boot_slot_writer;

/* Open a writer on one slot. False (writer closed) for NONE or a medium that does not fit the
 * map (hdc_boot_map_fits). */
bool hdc_boot_slot_writer_open(hdc_boot_slot_writer *w, const hdc_flash *flash,
                               hdc_boot_slot slot, const hdc_boot_config *cfg);

/* Erase the pages covering [rel, rel + len) of the slot, the header page first (always, even
 * if the range does not include it). */
int hdc_boot_slot_erase(const hdc_boot_slot_writer *w, uint32_t rel, uint32_t len);

/* Erase the one page holding rel (inside the slot), nothing else: a step of an erase spread
 * over several calls (boot_update.h), whose caller erases the header page (rel 0) first, as
 * hdc_boot_slot_erase does. */
int hdc_boot_slot_erase_page(const hdc_boot_slot_writer *w, uint32_t rel);

/* Program payload bytes at rel >= HDC_BOOT_HEADER_AREA_BYTES (whole write units). */
int hdc_boot_slot_program(const hdc_boot_slot_writer *w, uint32_t rel, const uint8_t *data,
                          uint32_t len);

/* Program header bytes 0x000-0x0BF (step H). */
int hdc_boot_slot_program_header(const hdc_boot_slot_writer *w,
                                 const uint8_t header[HDC_BOOT_HEADER_BYTES]);

/* Read bytes of the slot (rel, len inside it). */
int hdc_boot_slot_read(const hdc_boot_slot_writer *w, uint32_t rel, uint8_t *dst, uint32_t len);

/* Mark writers: one double word each, in `slot`'s header page only. */
int hdc_boot_mark_installed(const hdc_flash *flash, hdc_boot_slot slot, uint32_t sequence);
int hdc_boot_mark_tried(const hdc_flash *flash, hdc_boot_slot slot);
int hdc_boot_mark_confirmed(const hdc_flash *flash, hdc_boot_slot slot);

#endif
