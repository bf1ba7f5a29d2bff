/* System window watchdog and program-sequence monitor of the STM32G474 port. See wwdg.h. */
#include "wwdg.h"

#include "g4_mmio.h"

#include <stddef.h>

#define COUNTER_BASE 0x40UL /* T6: the counter's lowest value before the reset */

/* ---- configuration --------------------------------------------------------------------- */

/* 32-bit arithmetic (no libgcc 64-bit division): periods are bounded so that every term
 * below, at most ~11 periods plus ~10 steps in PCLK1 cycles, stays far inside 2^32. */
#define MAX_PERIOD_CYCLES 0x08000000UL /* 134 M cycles: 790 ms at 170 MHz */

static uint32_t ceil_div(uint32_t a, uint32_t b)
{
    return (a / b) + (((a % b) != 0U) ? 1U : 0U);
}

static uint32_t cycles_to_ns(uint32_t cycles, uint32_t pclk_mhz)
{
    return ((cycles / pclk_mhz) * 1000U) + (((cycles % pclk_mhz) * 1000U) / pclk_mhz);
}

bool hdc_g4_wwdg_config_for(uint32_t pclk_hz, uint32_t period_us, hdc_g4_wwdg_config *cfg)
{
    uint32_t wdgtb;
    uint32_t mhz;
    uint32_t p;
    if ((cfg == NULL) || (pclk_hz < 1000000UL) || ((pclk_hz % 1000000UL) != 0U) ||
        (period_us == 0U)) {
        return false;
    }
    mhz = (uint32_t)(pclk_hz / 1000000UL);
    if (period_us > (MAX_PERIOD_CYCLES / mhz)) {
        return false;
    }
    p = period_us * mhz; /* the period in PCLK1 cycles */
    for (wdgtb = 0U; wdgtb <= HDC_WWDG_WDGTB_MAX; ++wdgtb) {
        const uint32_t s = (uint32_t)(HDC_WWDG_PRESCALER_BASE << wdgtb);
        const uint32_t d = ceil_div(p, 2U * s) + 1U;                            /* (1) */
        const uint32_t n = ceil_div((5U * (d + 1U) * s) + (8U * p), 5U * s);    /* (3) */
        if ((5U * (d + 1U) * s) > (4U * p)) {                                   /* (2) */
            return false; /* a coarser step only makes it worse */
        }
        if ((n > (HDC_WWDG_CR_T_MASK - COUNTER_BASE)) || ((d + 1U) > n)) {      /* (5) */
            continue;     /* too fine: the counter is too short; try the next prescaler */
        }
        if (((n + 1U) * s) > (3U * p)) {                                        /* (4) */
            return false;
        }
        cfg->wdgtb = (uint8_t)wdgtb;
        cfg->t = (uint8_t)(COUNTER_BASE + n);
        cfg->w = (uint8_t)(COUNTER_BASE + n - d);
        cfg->step_ns = cycles_to_ns(s, mhz);
        cfg->early_ns = cycles_to_ns((d - 1U) * s, mhz);
        cfg->open_ns = cycles_to_ns((d + 1U) * s, mhz);
        cfg->close_ns = cycles_to_ns(n * s, mhz);
        cfg->late_ns = cycles_to_ns((n + 1U) * s, mhz);
        return true;
    }
    return false;
}

/* ---- the watchdog ---------------------------------------------------------------------- */

static uint32_t cfr_value(uint32_t wdgtb, uint32_t w)
{
    /* EWI stays 0: the early-wakeup interrupt is not used */
    return ((wdgtb << HDC_WWDG_CFR_WDGTB_POS) & HDC_WWDG_CFR_WDGTB_MASK) | (w & HDC_WWDG_CFR_W_MASK);
}

void hdc_g4_wwdg_start(hdc_g4_wwdg *wd, hdc_g4_wwdg_regs *regs, const hdc_g4_wwdg_config *cfg)
{
    if ((wd == NULL) || (regs == NULL) || (cfg == NULL)) {
        return;
    }
    wd->cfg = *cfg;
    wd->held = false;
    wd->holds = 0U;
    /* RM0440 43.3.2/43.3.4: prescaler and window first, then WDGA with T6 set */
    HDC_G4_WR(regs->CFR, cfr_value(cfg->wdgtb, cfg->w));
    HDC_G4_WR(regs->CR, HDC_WWDG_CR_WDGA | ((uint32_t)cfg->t & HDC_WWDG_CR_T_MASK));
    wd->regs = regs;
}

bool hdc_g4_wwdg_window_open(const hdc_g4_wwdg *wd)
{
    uint32_t counter;
    if ((wd == NULL) || (wd->regs == NULL)) {
        return false;
    }
    if (wd->held) {
        return true; /* W = 0x7F: never early */
    }
    counter = HDC_G4_RD(wd->regs->CR) & HDC_WWDG_CR_T_MASK;
    return (counter < (uint32_t)wd->cfg.w) && (counter >= COUNTER_BASE);
}

bool hdc_g4_wwdg_refresh(hdc_g4_wwdg *wd)
{
    const bool was_held = (wd != NULL) && wd->held;
    if ((wd == NULL) || (wd->regs == NULL)) {
        return false;
    }
    HDC_G4_WR(wd->regs->CR, HDC_WWDG_CR_WDGA | ((uint32_t)wd->cfg.t & HDC_WWDG_CR_T_MASK));
    if (was_held) {
        /* the counter is at T now; the window closes behind it */
        HDC_G4_WR(wd->regs->CFR, cfr_value(wd->cfg.wdgtb, wd->cfg.w));
        wd->held = false;
    }
    return was_held;
}

void hdc_g4_wwdg_trip(hdc_g4_wwdg *wd)
{
    if ((wd != NULL) && (wd->regs != NULL)) {
        HDC_G4_WR(wd->regs->CR, HDC_WWDG_CR_WDGA); /* T6 = 0 */
    }
}

void hdc_g4_wwdg_hold(hdc_g4_wwdg *wd)
{
    if ((wd == NULL) || (wd->regs == NULL)) {
        return;
    }
    HDC_G4_WR(wd->regs->CFR, cfr_value(HDC_G4_WWDG_HOLD_WDGTB, HDC_WWDG_CFR_W_MASK));
    HDC_G4_WR(wd->regs->CR, HDC_WWDG_CR_WDGA | HDC_G4_WWDG_HOLD_T);
    wd->held = true;
    wd->holds = (wd->holds == 0xFFFFFFFFUL) ? wd->holds : (wd->holds + 1U);
}

/* ---- the program-sequence monitor ------------------------------------------------------ */

/* One constant per checkpoint (odd, well mixed); the joint tick of a task cycle has its own,
 * so that the signature also records which kind of cycle ran. */
#define SIG_SEED 0xC3A5C85CUL
#define SIG_MEASURE 0x6D2B79F5UL
#define SIG_JOINT 0x1B873593UL
#define SIG_JOINT_TASK 0xCC9E2D51UL
#define SIG_TASK 0x85EBCA6BUL
#define SIG_TRANSMIT 0xC2B2AE35UL
#define SIG_TIMEOUT 0x27D4EB2FUL
#define SIG_START 0x165667B1UL

/* Order matters: a rotation before each step (a plain XOR would not see a swap). */
static uint32_t fold(uint32_t sig, uint32_t code)
{
    return ((sig << 7) | (sig >> 25)) ^ code;
}

static uint32_t code_of(hdc_g4_checkpoint cp)
{
    switch (cp) {
    case HDC_G4_CP_MEASURE: return SIG_MEASURE;
    case HDC_G4_CP_JOINT_TICK: return SIG_JOINT;
    case HDC_G4_CP_TASK_TICK: return SIG_TASK;
    case HDC_G4_CP_TRANSMIT: return SIG_TRANSMIT;
    case HDC_G4_CP_TIMEOUT: return SIG_TIMEOUT;
    default: return 0U;
    }
}

/* The signature of a complete cycle of each kind. */
static uint32_t complete_signature(uint8_t kind, bool task_cycle)
{
    switch (kind) {
    case HDC_G4_CYCLE_JOINT:
        return task_cycle
                   ? fold(fold(fold(fold(SIG_SEED, SIG_MEASURE), SIG_JOINT_TASK), SIG_TASK), SIG_TRANSMIT)
                   : fold(fold(fold(SIG_SEED, SIG_MEASURE), SIG_JOINT), SIG_TRANSMIT);
    case HDC_G4_CYCLE_TIMEOUT:
        return fold(fold(SIG_SEED, SIG_TIMEOUT), SIG_TRANSMIT);
    case HDC_G4_CYCLE_START:
        return fold(SIG_SEED, SIG_START);
    default:
        return ~fold(SIG_SEED, SIG_SEED); /* matches no cycle's signature */
    }
}

static void begin_cycle(hdc_g4_seqmon *m)
{
    m->expected = (uint8_t)HDC_G4_CP_BEGIN;
    m->kind = (uint8_t)HDC_G4_CYCLE_NONE;
    m->task_cycle = false;
    m->signature = SIG_SEED;
}

void hdc_g4_seqmon_init(hdc_g4_seqmon *m, hdc_g4_wwdg *wd, bool primed)
{
    if (m == NULL) {
        return;
    }
    m->wd = wd;
    begin_cycle(m);
    if (primed) {
        m->expected = (uint8_t)HDC_G4_CP_FEED;
        m->kind = (uint8_t)HDC_G4_CYCLE_START;
        m->signature = fold(SIG_SEED, SIG_START);
    }
    m->resync = true; /* the first refresh's phase is the start's, not the loop's */
    m->failed = false;
    m->bad_checkpoint = (uint8_t)HDC_G4_CP_NONE;
    m->bad_expected = (uint8_t)HDC_G4_CP_NONE;
    m->refreshed = 0U;
    m->deferred = 0U;
    m->abandoned = 0U;
}

static void out_of_order(hdc_g4_seqmon *m, hdc_g4_checkpoint cp)
{
    if (!m->failed) {
        m->failed = true;
        m->bad_checkpoint = (uint8_t)cp;
        m->bad_expected = m->expected;
    }
    hdc_g4_wwdg_trip(m->wd);
}

static void step(hdc_g4_seqmon *m, hdc_g4_checkpoint cp, uint32_t code)
{
    const uint8_t expected = m->expected;
    m->signature = fold(m->signature, code);
    if (m->failed) {
        hdc_g4_wwdg_trip(m->wd);
        return;
    }
    if ((expected == (uint8_t)HDC_G4_CP_BEGIN) && (cp == HDC_G4_CP_MEASURE)) {
        m->kind = (uint8_t)HDC_G4_CYCLE_JOINT;
        m->expected = (uint8_t)HDC_G4_CP_JOINT_TICK;
    } else if ((expected == (uint8_t)HDC_G4_CP_BEGIN) && (cp == HDC_G4_CP_TIMEOUT)) {
        m->kind = (uint8_t)HDC_G4_CYCLE_TIMEOUT;
        m->expected = (uint8_t)HDC_G4_CP_TRANSMIT;
    } else if ((expected == (uint8_t)HDC_G4_CP_JOINT_TICK) && (cp == HDC_G4_CP_JOINT_TICK)) {
        m->expected = m->task_cycle ? (uint8_t)HDC_G4_CP_TASK_TICK : (uint8_t)HDC_G4_CP_TRANSMIT;
    } else if ((expected == (uint8_t)HDC_G4_CP_TASK_TICK) && (cp == HDC_G4_CP_TASK_TICK)) {
        m->expected = (uint8_t)HDC_G4_CP_TRANSMIT;
    } else if ((expected == (uint8_t)HDC_G4_CP_TRANSMIT) && (cp == HDC_G4_CP_TRANSMIT)) {
        m->expected = (uint8_t)HDC_G4_CP_FEED;
    } else {
        out_of_order(m, cp); /* missing, repeated, a task tick not due, a second kind */
    }
}

void hdc_g4_seqmon_pass(hdc_g4_seqmon *m, hdc_g4_checkpoint cp)
{
    if (m == NULL) {
        return;
    }
    if (cp == HDC_G4_CP_JOINT_TICK) {
        hdc_g4_seqmon_joint_tick(m, false);
        return;
    }
    step(m, cp, code_of(cp));
}

void hdc_g4_seqmon_joint_tick(hdc_g4_seqmon *m, bool task_cycle)
{
    if (m == NULL) {
        return;
    }
    if (m->expected == (uint8_t)HDC_G4_CP_JOINT_TICK) {
        m->task_cycle = task_cycle; /* known once the drive has the cycle's number */
    }
    step(m, HDC_G4_CP_JOINT_TICK, task_cycle ? SIG_JOINT_TASK : SIG_JOINT);
}

void hdc_g4_seqmon_abandon(hdc_g4_seqmon *m)
{
    if (m == NULL) {
        return;
    }
    if (m->failed || (m->expected != (uint8_t)HDC_G4_CP_JOINT_TICK)) {
        out_of_order(m, HDC_G4_CP_NONE);
        return;
    }
    m->abandoned = (m->abandoned == 0xFFFFFFFFUL) ? m->abandoned : (m->abandoned + 1U);
    begin_cycle(m);
}

void hdc_g4_seqmon_fail(hdc_g4_seqmon *m)
{
    if (m != NULL) {
        out_of_order(m, HDC_G4_CP_NONE);
    }
}

hdc_g4_feed_result hdc_g4_seqmon_feed(hdc_g4_seqmon *m)
{
    uint8_t kind;
    bool ended_hold;
    if (m == NULL) {
        return HDC_G4_FEED_TRIPPED;
    }
    /* twice over: the state machine says the cycle is complete, and the path it took folds
     * to a complete cycle's signature (a corrupted `expected`, a jump past a check) */
    if (m->failed || (m->expected != (uint8_t)HDC_G4_CP_FEED) ||
        (m->signature != complete_signature(m->kind, m->task_cycle))) {
        out_of_order(m, HDC_G4_CP_FEED);
        return HDC_G4_FEED_TRIPPED;
    }
    kind = m->kind;
    begin_cycle(m);
    /* a SYNC timeout is the port's own timer: it comes 1.5 periods after the last refresh,
     * but for a timer update raised just as a late SYNC was being taken (a race the port
     * cannot close): that one waits for the window too */
    if ((m->resync || (kind == (uint8_t)HDC_G4_CYCLE_TIMEOUT)) &&
        !hdc_g4_wwdg_window_open(m->wd)) {
        m->deferred = (m->deferred == 0xFFFFFFFFUL) ? m->deferred : (m->deferred + 1U);
        return HDC_G4_FEED_DEFERRED;
    }
    ended_hold = hdc_g4_wwdg_refresh(m->wd);
    /* after a SYNC timeout the next SYNC comes in the cycle master's phase, not ours */
    m->resync = ended_hold || (kind == (uint8_t)HDC_G4_CYCLE_TIMEOUT);
    m->refreshed = (m->refreshed == 0xFFFFFFFFUL) ? m->refreshed : (m->refreshed + 1U);
    return HDC_G4_FEED_REFRESHED;
}
