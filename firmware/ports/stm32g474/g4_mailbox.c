/* The backup-register mailbox and hand-off between bootloader and application. See
 * g4_mailbox.h. */
#include "g4_mailbox.h"

#include <stddef.h>

#include "crc32.h"
#include "g4_mmio.h"

enum { CMD_WORD = 0, CHECK_WORD = 1, RECORD_WORDS = 8, FP_WORDS = 4 };

#define BACKUP_CLOCKS (HDC_RCC_APB1ENR1_PWREN | HDC_RCC_APB1ENR1_RTCAPBEN)

typedef struct {
    uint32_t apb1enr1; /* as found */
    uint32_t cr1;
} backup_access;

/* Bus clocks on (and read back: the write reaches RCC before TAMP is touched), DBP set. */
static backup_access open_access(const hdc_g4_backup *b)
{
    backup_access was;
    was.apb1enr1 = HDC_G4_RD(b->rcc->APB1ENR1);
    HDC_G4_WR(b->rcc->APB1ENR1, was.apb1enr1 | BACKUP_CLOCKS);
    (void)HDC_G4_RD(b->rcc->APB1ENR1);
    was.cr1 = HDC_G4_RD(b->pwr->CR1);
    HDC_G4_WR(b->pwr->CR1, was.cr1 | HDC_PWR_CR1_DBP);
    return was;
}

static void close_access(const hdc_g4_backup *b, const backup_access *was)
{
    HDC_G4_WR(b->pwr->CR1, was->cr1);
    HDC_G4_WR(b->rcc->APB1ENR1, was->apb1enr1);
}

static bool usable(const hdc_g4_backup *b)
{
    return (b != NULL) && (b->tamp != NULL) && (b->pwr != NULL) && (b->rcc != NULL);
}

hdc_g4_mailbox_command hdc_g4_mailbox_take(const hdc_g4_backup *b)
{
    backup_access was;
    uint32_t cmd;
    uint32_t check;
    hdc_g4_mailbox_command out = HDC_G4_MAILBOX_NONE;
    if (!usable(b)) {
        return HDC_G4_MAILBOX_NONE;
    }
    was = open_access(b);
    cmd = HDC_G4_RD(b->tamp->BKPR[CMD_WORD]);
    check = HDC_G4_RD(b->tamp->BKPR[CHECK_WORD]);
    if ((check == ~cmd) && ((cmd & 0xFFFFFF00UL) == (uint32_t)HDC_G4_MAILBOX_TAG)) {
        switch (cmd & 0xFFUL) {
        case (uint32_t)HDC_G4_MAILBOX_PROGRAMMING: out = HDC_G4_MAILBOX_PROGRAMMING; break;
        case (uint32_t)HDC_G4_MAILBOX_BOOT_A: out = HDC_G4_MAILBOX_BOOT_A; break;
        case (uint32_t)HDC_G4_MAILBOX_BOOT_B: out = HDC_G4_MAILBOX_BOOT_B; break;
        default: out = HDC_G4_MAILBOX_NONE; break;
        }
    }
    if ((cmd != 0U) || (check != 0U)) {
        HDC_G4_WR(b->tamp->BKPR[CMD_WORD], 0U); /* taken once: the next reset decides again */
        HDC_G4_WR(b->tamp->BKPR[CHECK_WORD], 0U);
    }
    close_access(b, &was);
    return out;
}

void hdc_g4_mailbox_put(const hdc_g4_backup *b, hdc_g4_mailbox_command cmd)
{
    backup_access was;
    uint32_t v;
    if (!usable(b)) {
        return;
    }
    v = (uint32_t)HDC_G4_MAILBOX_TAG | ((uint32_t)cmd & 0xFFU);
    was = open_access(b);
    HDC_G4_WR(b->tamp->BKPR[CMD_WORD], v);
    HDC_G4_WR(b->tamp->BKPR[CHECK_WORD], ~v);
    close_access(b, &was);
}

static void pack(const hdc_g4_handoff *h, uint32_t w[HDC_G4_HANDOFF_WORDS])
{
    const hdc_boot_state_record *r = &h->state;
    uint32_t i;
    w[0] = (uint32_t)r->running_slot | ((uint32_t)r->run_state << 8) |
           ((uint32_t)r->target_slot << 16) | ((uint32_t)r->last_refusal << 24);
    w[1] = r->target_base;
    for (i = 0U; i < 2U; ++i) {
        const hdc_boot_state_slot *s = &r->slot[i];
        w[2U + (3U * i)] = (uint32_t)s->cls | ((uint32_t)s->reason << 8) | ((uint32_t)s->marks << 16);
        w[3U + (3U * i)] = s->version_code;
        w[4U + (3U * i)] = s->sequence;
    }
    for (i = 0U; i < (uint32_t)FP_WORDS; ++i) {
        const uint8_t *f = &h->key_fingerprints[4U * i];
        w[RECORD_WORDS + i] = (uint32_t)f[0] | ((uint32_t)f[1] << 8) | ((uint32_t)f[2] << 16) |
                              ((uint32_t)f[3] << 24);
    }
    w[HDC_G4_HANDOFF_WORDS - 1] = 0U;
}

static void unpack(const uint32_t w[HDC_G4_HANDOFF_WORDS], hdc_g4_handoff *h)
{
    hdc_boot_state_record *r = &h->state;
    uint32_t i;
    r->running_slot = (uint8_t)w[0];
    r->run_state = (uint8_t)(w[0] >> 8);
    r->target_slot = (uint8_t)(w[0] >> 16);
    r->last_refusal = (uint8_t)(w[0] >> 24);
    r->target_base = w[1];
    for (i = 0U; i < 2U; ++i) {
        hdc_boot_state_slot *s = &r->slot[i];
        s->cls = (uint8_t)w[2U + (3U * i)];
        s->reason = (uint8_t)(w[2U + (3U * i)] >> 8);
        s->marks = (uint8_t)(w[2U + (3U * i)] >> 16);
        s->version_code = w[3U + (3U * i)];
        s->sequence = w[4U + (3U * i)];
    }
    for (i = 0U; i < (uint32_t)HDC_G4_FINGERPRINT_BYTES; ++i) {
        h->key_fingerprints[i] = (uint8_t)(w[RECORD_WORDS + (i / 4U)] >> (8U * (i % 4U)));
    }
}

static uint32_t words_crc(const uint32_t *w, uint32_t n)
{
    uint32_t crc = 0xFFFFFFFFU;
    uint32_t i;
    for (i = 0U; i < n; ++i) {
        const uint8_t b[4] = {(uint8_t)w[i], (uint8_t)(w[i] >> 8), (uint8_t)(w[i] >> 16),
                              (uint8_t)(w[i] >> 24)};
        crc = hdc_crc32_update(crc, b, 4U);
    }
    return ~crc;
}

void hdc_g4_handoff_put(const hdc_g4_backup *b, const hdc_g4_handoff *h)
{
    uint32_t w[HDC_G4_HANDOFF_WORDS];
    backup_access was;
    uint32_t i;
    if (!usable(b) || (h == NULL)) {
        return;
    }
    pack(h, w);
    w[HDC_G4_HANDOFF_WORDS - 1] = words_crc(w, (uint32_t)HDC_G4_HANDOFF_WORDS - 1U);
    was = open_access(b);
    for (i = 0U; i < (uint32_t)HDC_G4_HANDOFF_WORDS; ++i) {
        HDC_G4_WR(b->tamp->BKPR[(uint32_t)HDC_G4_HANDOFF_FIRST + i], w[i]);
    }
    close_access(b, &was);
}

bool hdc_g4_handoff_get(const hdc_g4_backup *b, hdc_g4_handoff *h)
{
    uint32_t w[HDC_G4_HANDOFF_WORDS];
    backup_access was;
    uint32_t i;
    if (!usable(b) || (h == NULL)) {
        return false;
    }
    was = open_access(b);
    for (i = 0U; i < (uint32_t)HDC_G4_HANDOFF_WORDS; ++i) {
        w[i] = HDC_G4_RD(b->tamp->BKPR[(uint32_t)HDC_G4_HANDOFF_FIRST + i]);
    }
    close_access(b, &was);
    if (words_crc(w, (uint32_t)HDC_G4_HANDOFF_WORDS - 1U) != w[HDC_G4_HANDOFF_WORDS - 1]) {
        return false;
    }
    unpack(w, h);
    return true;
}
