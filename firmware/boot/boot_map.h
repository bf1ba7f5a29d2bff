/* The flash map of the drive (design section 1): 512 KiB, the same addresses on both ports.
 *
 *   bootloader 0x08000000  48 KiB   (STM32 only; unused in the native flash file)
 *   slot A     0x0800C000 208 KiB   header area 512 B, then the payload at 0x0800C200
 *   slot B     0x08040000 208 KiB   same layout, payload at 0x08040200
 *   reserved   0x08074000  40 KiB   never written
 *   store      0x0807E000   8 KiB   the parameter store (param_store.c), never written here
 *
 * The core reaches flash through one hdc_flash (firmware/store/flash.h) that covers the whole
 * array: medium offset 0 is address HDC_BOOT_FLASH_BASE. Every boundary is a multiple of
 * 8 KiB, so the map is whole pages with 2 KiB (DBANK=1) and 4 KiB (DBANK=0) pages. */
#ifndef HDC_BOOT_MAP_H
#define HDC_BOOT_MAP_H

#include <stdbool.h>
#include <stdint.h>

#include "flash.h"

enum {
    HDC_BOOT_FLASH_BASE = 0x08000000,
    HDC_BOOT_FLASH_BYTES = 0x80000,      /* 524,288 */
    HDC_BOOT_LOADER_BASE = 0x08000000,
    HDC_BOOT_LOADER_BYTES = 0xC000,      /* 49,152 (the verify code alone is ~25 KB: design R2) */
    HDC_BOOT_INFO_BASE = 0x0800BF00,     /* boot info block: last 256 B of the bootloader */
    HDC_BOOT_INFO_BYTES = 0x100,
    HDC_BOOT_SLOT_A_BASE = 0x0800C000,
    HDC_BOOT_SLOT_B_BASE = 0x08040000,
    HDC_BOOT_SLOT_BYTES = 0x34000,       /* 212,992 */
    HDC_BOOT_HEADER_AREA_BYTES = 0x200,  /* 512: header, signature, marks; payload after it */
    HDC_BOOT_PAYLOAD_MAX = 0x33E00,      /* 212,480 = slot - header area */
    HDC_BOOT_RESERVED_REGION_BASE = 0x08074000,
    HDC_BOOT_RESERVED_REGION_BYTES = 0xA000,
    HDC_BOOT_STORE_BASE = 0x0807E000,
    HDC_BOOT_STORE_BYTES = 0x2000,
    HDC_BOOT_MAP_ALIGN = 0x2000,         /* every region boundary is a multiple of this */
    HDC_BOOT_WRITE_UNIT = 8              /* marks are one double word: write_unit must divide it */
};

typedef enum {
    HDC_BOOT_SLOT_NONE = -1,
    HDC_BOOT_SLOT_A = 0,
    HDC_BOOT_SLOT_B = 1
} hdc_boot_slot;

/* The other slot (NONE stays NONE). */
hdc_boot_slot hdc_boot_map_other(hdc_boot_slot slot);

/* Base address of a slot (its header area); 0 for NONE. */
uint32_t hdc_boot_map_slot_base(hdc_boot_slot slot);

/* Where payload byte 0 of an image for this slot goes: base + 0x200 (the load address the
 * header must carry); 0 for NONE. */
uint32_t hdc_boot_map_load_address(hdc_boot_slot slot);

/* The slot that holds all of [address, address + size) (size >= 1), else NONE. Written so
 * that address + size cannot overflow. */
hdc_boot_slot hdc_boot_map_slot_of(uint32_t address, uint32_t size);

/* Medium offset of an address inside the map; false outside it. */
bool hdc_boot_map_offset(uint32_t address, uint32_t *offset);

/* True if the medium covers exactly the 512 KiB map with a geometry the core supports: pages
 * that divide HDC_BOOT_MAP_ALIGN and hold the whole header area, and a write unit that
 * divides a mark (8 bytes). Ports check it once at start-up. */
bool hdc_boot_map_fits(const hdc_flash *flash);

#endif
