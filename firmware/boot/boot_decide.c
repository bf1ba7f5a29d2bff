/* The boot decision (see boot_decide.h). */
#include "boot_decide.h"

#include <stddef.h>

#include "boot_slots.h"

static hdc_boot_slot slot_at(uint32_t i)
{
    return (i == 0U) ? HDC_BOOT_SLOT_A : HDC_BOOT_SLOT_B;
}

static uint32_t index_of(hdc_boot_slot s)
{
    return (s == HDC_BOOT_SLOT_B) ? 1U : 0U;
}

/* The newer of the two slots that satisfy `want` (candidate, or confirmed candidate), by
 * install sequence, a tie to A; NONE if neither does. */
static hdc_boot_slot newest(const hdc_boot_slot_info slots[2], bool confirmed_only)
{
    bool ok[2];
    uint32_t i;
    hdc_boot_slot found = HDC_BOOT_SLOT_NONE;
    for (i = 0U; i < 2U; ++i) {
        ok[i] = slots[i].candidate && (!confirmed_only || slots[i].confirmed);
    }
    if (ok[0] && ok[1]) {
        found = hdc_boot_seq_newer(slots[1].sequence, slots[0].sequence) ? HDC_BOOT_SLOT_B : HDC_BOOT_SLOT_A;
    } else if (ok[0]) {
        found = HDC_BOOT_SLOT_A;
    } else if (ok[1]) {
        found = HDC_BOOT_SLOT_B;
    } else {
        found = HDC_BOOT_SLOT_NONE;
    }
    return found;
}

hdc_boot_decision hdc_boot_decide(const hdc_boot_slot_info slots[2])
{
    hdc_boot_decision d;
    hdc_boot_slot n;
    hdc_boot_slot c;
    const hdc_boot_slot_info *ni;
    d.rule = HDC_BOOT_RULE_NO_IMAGE;
    d.boot = HDC_BOOT_SLOT_NONE;
    d.write_tried = false;
    d.protected_slot = HDC_BOOT_SLOT_NONE;
    d.target = HDC_BOOT_SLOT_A;
    d.rolled_back_from = HDC_BOOT_SLOT_NONE;
    if (slots == NULL) {
        return d;
    }
    n = newest(slots, false);
    c = newest(slots, true);
    if (n == HDC_BOOT_SLOT_NONE) {
        return d;                                  /* d) */
    }
    ni = &slots[index_of(n)];
    if (ni->confirmed) {
        d.rule = HDC_BOOT_RULE_CONFIRMED;          /* a) */
        d.boot = n;
    } else if (!ni->tried) {
        d.rule = HDC_BOOT_RULE_TRIAL;              /* a) fresh */
        d.boot = n;
        d.write_tried = true;
    } else if (c != HDC_BOOT_SLOT_NONE) {
        d.rule = HDC_BOOT_RULE_ROLLBACK;           /* b) */
        d.boot = c;
        d.rolled_back_from = n;
    } else {
        d.rule = HDC_BOOT_RULE_DEGRADED;           /* c) */
        d.boot = n;
    }
    d.protected_slot = (c != HDC_BOOT_SLOT_NONE) ? c : d.boot;
    d.target = hdc_boot_map_other(d.protected_slot);
    return d;
}

int hdc_boot_power_on(const hdc_flash *flash, const hdc_boot_config *cfg,
                      hdc_boot_slot_info slots[2], hdc_boot_decision *out)
{
    uint32_t i;
    uint32_t k;
    int result = (int)HDC_FLASH_OK;
    hdc_boot_decision d;
    if ((slots == NULL) || (out == NULL)) {
        return (int)HDC_FLASH_E_RANGE;
    }
    for (i = 0U; i < 2U; ++i) {
        hdc_boot_classify(flash, cfg, slot_at(i), &slots[i]);
    }
    d = hdc_boot_decide(slots);
    if (d.write_tried) {
        k = index_of(d.boot);
        result = hdc_boot_mark_tried(flash, d.boot);
        if (result == (int)HDC_FLASH_OK) {
            slots[k].tried = true;
            slots[k].tried_mark = HDC_BOOT_MARK_SET;
        } else {
            /* Never boot a trial whose tried mark may not be in flash: if it then failed to
             * confirm, the next boot would try it again, for ever. Count it as tried (a torn
             * mark reads so too) and decide again: rollback, or degraded. */
            slots[k].tried = true;
            slots[k].tried_mark = HDC_BOOT_MARK_UNREADABLE;
            d = hdc_boot_decide(slots);
        }
    }
    *out = d;
    return result;
}
