/* DID FD00, the boot state record (boot_state_did.h). */
#include "boot_state_did.h"

#include <stddef.h>
#include <string.h>

enum {
    SLOT_RECORD_BYTES = 12,
    SLOT_RECORD_AT = 8
};

static uint8_t slot_code(hdc_boot_slot slot)
{
    uint8_t code;
    if (slot == HDC_BOOT_SLOT_A) {
        code = 0U;
    } else if (slot == HDC_BOOT_SLOT_B) {
        code = 1U;
    } else {
        code = (uint8_t)HDC_BOOT_STATE_SLOT_NONE;
    }
    return code;
}

static void state_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)((v >> 16) & 0xFFU);
    p[2] = (uint8_t)((v >> 8) & 0xFFU);
    p[3] = (uint8_t)(v & 0xFFU);
}

void hdc_boot_state_slot_from_info(const hdc_boot_slot_info *info, hdc_boot_state_slot *out)
{
    uint8_t marks = 0U;
    if ((info == NULL) || (out == NULL)) {
        return;
    }
    (void)memset(out, 0, sizeof *out);
    out->cls = (uint8_t)info->cls;
    out->reason = (uint8_t)info->reason;
    if (info->installed_mark == HDC_BOOT_MARK_SET) {
        marks = (uint8_t)(marks | (uint8_t)HDC_BOOT_STATE_MARK_INSTALLED);
        out->sequence = info->sequence;
    }
    if (info->tried) {
        marks = (uint8_t)(marks | (uint8_t)HDC_BOOT_STATE_MARK_TRIED);
    }
    if (info->confirmed) {
        marks = (uint8_t)(marks | (uint8_t)HDC_BOOT_STATE_MARK_CONFIRMED);
    }
    out->marks = marks;
    if (info->header_parsed) {
        out->version_code = info->header.version_code;
    }
}

static uint8_t run_state_of(hdc_boot_rule rule)
{
    uint8_t state;
    switch (rule) {
    case HDC_BOOT_RULE_CONFIRMED:
        state = (uint8_t)HDC_BOOT_RUN_CONFIRMED;
        break;
    case HDC_BOOT_RULE_TRIAL:
        state = (uint8_t)HDC_BOOT_RUN_TRIAL;
        break;
    case HDC_BOOT_RULE_ROLLBACK:
        state = (uint8_t)HDC_BOOT_RUN_ROLLED_BACK;
        break;
    case HDC_BOOT_RULE_DEGRADED:
        state = (uint8_t)HDC_BOOT_RUN_DEGRADED;
        break;
    default:
        state = (uint8_t)HDC_BOOT_RUN_NO_IMAGE;
        break;
    }
    return state;
}

void hdc_boot_state_from_decision(const hdc_boot_decision *d, const hdc_boot_slot_info slots[2],
                                  hdc_boot_slot running, bool programming,
                                  hdc_boot_state_record *out)
{
    if ((d == NULL) || (slots == NULL) || (out == NULL)) {
        return;
    }
    (void)memset(out, 0, sizeof *out);
    out->running_slot = slot_code(running);
    if (running != HDC_BOOT_SLOT_NONE) {
        out->run_state = run_state_of(d->rule);
    } else if ((d->rule == HDC_BOOT_RULE_NO_IMAGE) && (!programming)) {
        out->run_state = (uint8_t)HDC_BOOT_RUN_NO_IMAGE;
    } else {
        /* the bootloader answers with an image to boot: it was asked to stay */
        out->run_state = (uint8_t)HDC_BOOT_RUN_PROGRAMMING;
    }
    out->target_slot = slot_code(d->target);
    out->target_base = hdc_boot_map_slot_base(d->target);
    out->last_refusal = 0U;
    hdc_boot_state_slot_from_info(&slots[0], &out->slot[0]);
    hdc_boot_state_slot_from_info(&slots[1], &out->slot[1]);
}

void hdc_boot_state_encode(const hdc_boot_state_record *rec,
                           uint8_t out[HDC_BOOT_STATE_DID_BYTES])
{
    uint32_t i;
    if ((rec == NULL) || (out == NULL)) {
        return;
    }
    (void)memset(out, 0, (size_t)HDC_BOOT_STATE_DID_BYTES);
    out[0] = rec->running_slot;
    out[1] = rec->run_state;
    out[2] = rec->target_slot;
    out[3] = rec->last_refusal;
    state_put_u32(&out[4], rec->target_base);
    for (i = 0U; i < 2U; i++) {
        uint32_t at = (uint32_t)SLOT_RECORD_AT + (i * (uint32_t)SLOT_RECORD_BYTES);
        out[at] = rec->slot[i].cls;
        out[at + 1U] = rec->slot[i].reason;
        out[at + 2U] = rec->slot[i].marks;
        out[at + 3U] = 0U;
        state_put_u32(&out[at + 4U], rec->slot[i].version_code);
        state_put_u32(&out[at + 8U], rec->slot[i].sequence);
    }
}
