/* The flash map (see boot_map.h). */
#include "boot_map.h"

#include <stddef.h>

hdc_boot_slot hdc_boot_map_other(hdc_boot_slot slot)
{
    hdc_boot_slot other = HDC_BOOT_SLOT_NONE;
    if (slot == HDC_BOOT_SLOT_A) {
        other = HDC_BOOT_SLOT_B;
    } else if (slot == HDC_BOOT_SLOT_B) {
        other = HDC_BOOT_SLOT_A;
    } else {
        other = HDC_BOOT_SLOT_NONE;
    }
    return other;
}

uint32_t hdc_boot_map_slot_base(hdc_boot_slot slot)
{
    uint32_t base = 0U;
    if (slot == HDC_BOOT_SLOT_A) {
        base = (uint32_t)HDC_BOOT_SLOT_A_BASE;
    } else if (slot == HDC_BOOT_SLOT_B) {
        base = (uint32_t)HDC_BOOT_SLOT_B_BASE;
    } else {
        base = 0U;
    }
    return base;
}

uint32_t hdc_boot_map_load_address(hdc_boot_slot slot)
{
    uint32_t base = hdc_boot_map_slot_base(slot);
    return (base == 0U) ? 0U : (base + (uint32_t)HDC_BOOT_HEADER_AREA_BYTES);
}

static bool inside(uint32_t address, uint32_t size, uint32_t base, uint32_t bytes)
{
    /* written so that no sum can overflow */
    return (address >= base) && ((address - base) < bytes) && (size <= (bytes - (address - base)));
}

hdc_boot_slot hdc_boot_map_slot_of(uint32_t address, uint32_t size)
{
    hdc_boot_slot slot = HDC_BOOT_SLOT_NONE;
    if (size == 0U) {
        slot = HDC_BOOT_SLOT_NONE;
    } else if (inside(address, size, (uint32_t)HDC_BOOT_SLOT_A_BASE, (uint32_t)HDC_BOOT_SLOT_BYTES)) {
        slot = HDC_BOOT_SLOT_A;
    } else if (inside(address, size, (uint32_t)HDC_BOOT_SLOT_B_BASE, (uint32_t)HDC_BOOT_SLOT_BYTES)) {
        slot = HDC_BOOT_SLOT_B;
    } else {
        slot = HDC_BOOT_SLOT_NONE;
    }
    return slot;
}

bool hdc_boot_map_offset(uint32_t address, uint32_t *offset)
{
    bool ok = false;
    if ((offset != NULL) && (address >= (uint32_t)HDC_BOOT_FLASH_BASE)
        && ((address - (uint32_t)HDC_BOOT_FLASH_BASE) < (uint32_t)HDC_BOOT_FLASH_BYTES)) {
        *offset = address - (uint32_t)HDC_BOOT_FLASH_BASE;
        ok = true;
    }
    return ok;
}

bool hdc_boot_map_fits(const hdc_flash *flash)
{
    bool ok = false;
    if ((flash != NULL) && (flash->ops != NULL) && (flash->page_size >= (uint32_t)HDC_BOOT_HEADER_AREA_BYTES)
        && (flash->write_unit != 0U)) {
        ok = (((uint32_t)HDC_BOOT_MAP_ALIGN % flash->page_size) == 0U)
            && (((uint32_t)HDC_BOOT_WRITE_UNIT % flash->write_unit) == 0U)
            && (flash->page_count == ((uint32_t)HDC_BOOT_FLASH_BYTES / flash->page_size));
    }
    return ok;
}
