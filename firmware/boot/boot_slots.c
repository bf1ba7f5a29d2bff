/* The slot writer and the mark writer (see boot_slots.h). */
#include "boot_slots.h"

#include <stddef.h>

static bool slot_base_offset(hdc_boot_slot slot, uint32_t *base)
{
    return (slot != HDC_BOOT_SLOT_NONE) && hdc_boot_map_offset(hdc_boot_map_slot_base(slot), base);
}

/* [rel, rel + len) inside the slot, written so that no sum can overflow. */
static bool in_slot(uint32_t rel, uint32_t len)
{
    return (rel < (uint32_t)HDC_BOOT_SLOT_BYTES) && (len <= ((uint32_t)HDC_BOOT_SLOT_BYTES - rel));
}

static bool is_open(const hdc_boot_slot_writer *w)
{
    return (w != NULL) && (w->slot != HDC_BOOT_SLOT_NONE) && (w->flash != NULL) && (w->flash->ops != NULL);
}

bool hdc_boot_slot_writer_open(hdc_boot_slot_writer *w, const hdc_flash *flash,
                               hdc_boot_slot slot, const hdc_boot_config *cfg)
{
    uint32_t base = 0U;
    bool ok = false;
    if (w == NULL) {
        return false;
    }
    w->flash = flash;
    w->slot = HDC_BOOT_SLOT_NONE;
    w->base = 0U;
    w->kick = (cfg != NULL) ? cfg->kick : NULL;
    w->kick_ctx = (cfg != NULL) ? cfg->kick_ctx : NULL;
    if (hdc_boot_map_fits(flash) && slot_base_offset(slot, &base)) {
        w->slot = slot;
        w->base = base;
        ok = true;
    }
    return ok;
}

int hdc_boot_slot_erase(const hdc_boot_slot_writer *w, uint32_t rel, uint32_t len)
{
    uint32_t ps;
    uint32_t header_page;
    uint32_t first;
    uint32_t last;
    uint32_t page;
    int result;
    if (!is_open(w) || (len == 0U) || !in_slot(rel, len)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    ps = w->flash->page_size;
    header_page = w->base / ps;
    first = (w->base + rel) / ps;
    last = (w->base + rel + len - 1U) / ps;
    /* the header page first: from this op on the slot is no candidate, whatever follows */
    result = w->flash->ops->erase_page(w->flash->ctx, header_page);
    for (page = first; (page <= last) && (result == (int)HDC_FLASH_OK); ++page) {
        if (w->kick != NULL) {
            w->kick(w->kick_ctx);
        }
        if (page != header_page) {
            result = w->flash->ops->erase_page(w->flash->ctx, page);
        }
    }
    return result;
}

int hdc_boot_slot_erase_page(const hdc_boot_slot_writer *w, uint32_t rel)
{
    if (!is_open(w) || !in_slot(rel, 1U)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    if (w->kick != NULL) {
        w->kick(w->kick_ctx);
    }
    return w->flash->ops->erase_page(w->flash->ctx, (w->base + rel) / w->flash->page_size);
}

int hdc_boot_slot_program(const hdc_boot_slot_writer *w, uint32_t rel, const uint8_t *data,
                          uint32_t len)
{
    if (!is_open(w) || (data == NULL) || (rel < (uint32_t)HDC_BOOT_HEADER_AREA_BYTES) || !in_slot(rel, len)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    return w->flash->ops->program(w->flash->ctx, w->base + rel, data, len);
}

int hdc_boot_slot_program_header(const hdc_boot_slot_writer *w,
                                 const uint8_t header[HDC_BOOT_HEADER_BYTES])
{
    if (!is_open(w) || (header == NULL)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    return w->flash->ops->program(w->flash->ctx, w->base, header, (uint32_t)HDC_BOOT_HEADER_BYTES);
}

int hdc_boot_slot_read(const hdc_boot_slot_writer *w, uint32_t rel, uint8_t *dst, uint32_t len)
{
    if (!is_open(w) || (dst == NULL) || !in_slot(rel, len)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    return w->flash->ops->read(w->flash->ctx, w->base + rel, dst, len);
}

static int write_mark(const hdc_flash *flash, hdc_boot_slot slot, uint32_t offset,
                      const uint8_t value[HDC_BOOT_MARK_BYTES])
{
    uint32_t base = 0U;
    if (!hdc_boot_map_fits(flash) || !slot_base_offset(slot, &base)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    return flash->ops->program(flash->ctx, base + offset, value, (uint32_t)HDC_BOOT_MARK_BYTES);
}

int hdc_boot_mark_installed(const hdc_flash *flash, hdc_boot_slot slot, uint32_t sequence)
{
    uint8_t v[HDC_BOOT_MARK_BYTES];
    hdc_boot_mark_installed_bytes(sequence, v);
    return write_mark(flash, slot, (uint32_t)HDC_BOOT_MARK_INSTALLED, v);
}

int hdc_boot_mark_tried(const hdc_flash *flash, hdc_boot_slot slot)
{
    uint8_t v[HDC_BOOT_MARK_BYTES];
    hdc_boot_mark_value(HDC_BOOT_MARK_KIND_TRIED, v);
    return write_mark(flash, slot, (uint32_t)HDC_BOOT_MARK_TRIED, v);
}

int hdc_boot_mark_confirmed(const hdc_flash *flash, hdc_boot_slot slot)
{
    uint8_t v[HDC_BOOT_MARK_BYTES];
    hdc_boot_mark_value(HDC_BOOT_MARK_KIND_CONFIRMED, v);
    return write_mark(flash, slot, (uint32_t)HDC_BOOT_MARK_CONFIRMED, v);
}
