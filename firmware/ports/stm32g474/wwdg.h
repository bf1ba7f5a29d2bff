/* The system window watchdog (WWDG, RM0440 chapter 43) of the STM32G474 port and the
 * program-sequence monitor that decides whether it may be refreshed.
 *
 * The independent watchdog (IWDG, LSI, ~128 ms) stays as it is: it catches a hung loop and a
 * dead main clock. The WWDG runs from PCLK1 and checks the control loop's timing and its
 * order once per joint period:
 *   - too fast: a refresh before the window opens resets the part (WWDG_CR written while the
 *     counter is above W);
 *   - too slow: no refresh before the counter steps from 0x40 to 0x3F resets it;
 *   - out of sequence: the port passes checkpoints through one cycle -- measure, joint tick,
 *     task tick (task cycles only), transmit -- and the monitor refreshes the WWDG only when
 *     the cycle's checkpoints came in that order, each once. A checkpoint out of order (one
 *     missing, repeated, a task tick on a non-task cycle) resets the part at once (T6 written
 *     0, RM0440 43.3.3 note), and the refresh itself checks again: the expected next
 *     checkpoint must be "refresh" and the cycle's signature (every checkpoint folded in, in
 *     order) must be the one of a complete cycle of its kind.
 * A reset restarts the drive from its reset state: BOOT -> IDLE (or FAULT STORE), zero
 * torque, until a host arms it again.
 *
 * The other kind of cycle is the follower's SYNC timeout (no SYNC for 1.5 joint periods:
 * timeout, transmit). Whenever the phase of the next refresh is not the loop's own -- after
 * start, after a SYNC timeout (the next SYNC comes when the cycle master sends it), after a
 * flash hold -- the monitor is in resync: a cycle that completes while the window is still
 * closed is accepted but not used to refresh (the next one is). A SYNC timeout cycle waits
 * for the window the same way (it comes 1.5 periods after the last refresh, but for a timer
 * update raised just as a late SYNC was being taken). Only there is the counter read back;
 * every other refresh is written blind and the hardware judges it.
 *
 * A parameter SAVE erases and programs flash for tens of ms inside one loop pass: the flash
 * guard of drive_port.c holds the WWDG first (hdc_g4_wwdg_hold: no window, the longest
 * timeout, ~194 ms; the IWDG's 128 ms still bounds it), only while the arm is not under
 * control, and the next refresh returns to the window.
 *
 * Registers through g4_mmio.h (the host tests put a register-level fake behind them); all
 * state in the structs below, owned by the port. */
#ifndef HDC_G4_WWDG_H
#define HDC_G4_WWDG_H

#include <stdbool.h>
#include <stdint.h>

#include "g4_regs.h"

/* ---------------------------------------------------------------------------------------
 * Configuration from the joint period P (hdc_g4_wwdg_config_for). One counter step is
 * s = 4096 x 2^WDGTB / PCLK1 (RM0440 43.3.4). The prescaler's phase at a write is unknown
 * (43.3.3), so after writing T the counter leaves T somewhere within the first step. With
 * d = T - W steps of closed window and n = T[5:0] = T - 0x40 steps to the reset:
 *   a refresh sooner than (d - 1) s after the last one always resets (early),
 *   one between (d + 1) s and n s never resets (the window; +1 also covers a comparator
 *     that takes "counter = W" as closed),
 *   and without one the reset comes between n s and (n + 1) s (late).
 * The port refreshes once per joint period P (cycle master: at each timer update; follower:
 * at each SYNC, at a SYNC timeout 1.5 P after the last one). The rules, smallest WDGTB first:
 *   (1) (d - 1) s >= P / 2         a loop at twice the rate (or faster) always resets
 *   (2) (d + 1) s <= 0.8 P         a cycle up to 20 % early never does
 *   (3) n s >= (d + 1) s + 1.6 P   after a resync cycle the next may come a SYNC timeout
 *                                  (1.5 P) later, with 0.1 P to spare; covers 1.5 P itself
 *   (4) (n + 1) s <= 3 P           a stalled loop resets within three periods
 *   (5) T = 0x40 + n <= 0x7F, W = T - d > 0x40
 *
 * The paper's joint period, P = 1 ms, PCLK1 = 170 MHz:
 *   WDGTB = 0: s = 4096 / 170 MHz = 24.09 us; (1) d = 22; (3) n >= 23 + 66.4 -> 90 > 63: no.
 *   WDGTB = 1: s = 8192 / 170 MHz = 48.19 us (8192 cycles; P = 170000 cycles)
 *     (1) d - 1 >= 170000 / (2 x 8192) = 10.38  ->  d = 12
 *     (2) (12 + 1) x 48.19 = 626 us <= 800 us
 *     (3) n >= 13 + 1.6 x 170000 / 8192 = 13 + 33.2 = 46.2  ->  n = 47
 *     (4) (47 + 1) x 48.19 = 2313 us <= 3000 us
 *     (5) T = 0x40 + 47 = 0x6F, W = 0x6F - 12 = 0x63
 *   so: a refresh within 530 us of the last always resets, one 626 .. 2265 us after it never
 *   does (1000 us nominal, 1500 us SYNC timeout), none for 2313 us always resets. */
#define HDC_G4_WWDG_1MS_PCLK_HZ 170000000UL
#define HDC_G4_WWDG_1MS_PERIOD_US 1000UL
#define HDC_G4_WWDG_1MS_WDGTB 1UL
#define HDC_G4_WWDG_1MS_T 0x6FUL
#define HDC_G4_WWDG_1MS_W 0x63UL

/* The static check of the numbers above, in PCLK1 cycles (step s, period p). */
#define HDC_G4_WWDG_S_ ((unsigned long long)HDC_WWDG_PRESCALER_BASE << HDC_G4_WWDG_1MS_WDGTB)
#define HDC_G4_WWDG_P_ ((unsigned long long)HDC_G4_WWDG_1MS_PERIOD_US * (HDC_G4_WWDG_1MS_PCLK_HZ / 1000000UL))
#define HDC_G4_WWDG_D_ ((unsigned long long)(HDC_G4_WWDG_1MS_T - HDC_G4_WWDG_1MS_W))
#define HDC_G4_WWDG_N_ ((unsigned long long)(HDC_G4_WWDG_1MS_T - 0x40UL))
typedef char hdc_g4_wwdg_1ms_fits[(
    2ULL * (HDC_G4_WWDG_D_ - 1ULL) * HDC_G4_WWDG_S_ >= HDC_G4_WWDG_P_ &&                 /* (1) */
    5ULL * (HDC_G4_WWDG_D_ + 1ULL) * HDC_G4_WWDG_S_ <= 4ULL * HDC_G4_WWDG_P_ &&          /* (2) */
    5ULL * HDC_G4_WWDG_N_ * HDC_G4_WWDG_S_ >=
        5ULL * (HDC_G4_WWDG_D_ + 1ULL) * HDC_G4_WWDG_S_ + 8ULL * HDC_G4_WWDG_P_ &&       /* (3) */
    (HDC_G4_WWDG_N_ + 1ULL) * HDC_G4_WWDG_S_ <= 3ULL * HDC_G4_WWDG_P_ &&                 /* (4) */
    HDC_G4_WWDG_1MS_T <= 0x7FUL && HDC_G4_WWDG_1MS_W > 0x40UL &&                       /* (5) */
    HDC_G4_WWDG_1MS_WDGTB <= HDC_WWDG_WDGTB_MAX) ? 1 : -1];

typedef struct {
    uint8_t wdgtb;      /* prescaler exponent, 0..7 */
    uint8_t t;          /* T[6:0] written at each refresh (T6 set) */
    uint8_t w;          /* W[6:0], the window */
    uint32_t step_ns;   /* one counter step */
    uint32_t early_ns;  /* (d - 1) s: a refresh sooner than this after the last always resets */
    uint32_t open_ns;   /* (d + 1) s: from here ... */
    uint32_t close_ns;  /* n s: ... to here a refresh never resets */
    uint32_t late_ns;   /* (n + 1) s: without a refresh the part has reset by then */
} hdc_g4_wwdg_config;

/* Rules (1)-(5) for this period; false when no WDGTB satisfies them (at 170 MHz every
 * period below 181 us and a few up to 210 us: a counter step is too coarse for the margins;
 * every one from 211 us up to ~88 ms has one), or when pclk_hz is not a whole number of MHz. */
bool hdc_g4_wwdg_config_for(uint32_t pclk_hz, uint32_t period_us, hdc_g4_wwdg_config *cfg);

/* ---------------------------------------------------------------------------------------
 * The WWDG itself. */
typedef struct {
    hdc_g4_wwdg_regs *regs;     /* NULL until hdc_g4_wwdg_start */
    hdc_g4_wwdg_config cfg;
    bool held;                  /* a flash operation: no window, longest timeout */
    uint32_t holds;             /* diagnostics: holds taken */
} hdc_g4_wwdg;

/* Hold: WDGTB = 7, W = 0x7F (a refresh is never early), T = 0x7F: 64 steps of 3.08 ms. */
#define HDC_G4_WWDG_HOLD_WDGTB 7UL
#define HDC_G4_WWDG_HOLD_T 0x7FUL

/* Before this, the bus clock (RCC_APB1ENR1.WWDGEN) and the debug freeze (board.c). Writes
 * WWDG_CFR (WDGTB, W, EWI = 0) and then WWDG_CR = WDGA | T (RM0440 43.3.2): from here only a
 * reset stops it. */
void hdc_g4_wwdg_start(hdc_g4_wwdg *wd, hdc_g4_wwdg_regs *regs, const hdc_g4_wwdg_config *cfg);

/* The counter is below W (strictly: whichever way the comparator takes equality, a refresh
 * now is in the window). Always true while held, false before start. */
bool hdc_g4_wwdg_window_open(const hdc_g4_wwdg *wd);

/* WWDG_CR = WDGA | T. From a hold: T first (W = 0x7F still: never early), then the window
 * back in WWDG_CFR. True when it ended a hold (the next refresh's phase is then new). */
bool hdc_g4_wwdg_refresh(hdc_g4_wwdg *wd);

/* WWDG_CR = WDGA with T6 = 0: the part resets now (RM0440 43.3.3 note). */
void hdc_g4_wwdg_trip(hdc_g4_wwdg *wd);

/* Before a flash erase or program: WWDG_CFR to the hold (W = 0x7F first, so the refresh that
 * follows is never early), then WWDG_CR = WDGA | 0x7F. Nothing before start. */
void hdc_g4_wwdg_hold(hdc_g4_wwdg *wd);

/* ---------------------------------------------------------------------------------------
 * The program-sequence monitor. */
typedef enum {
    HDC_G4_CP_NONE = 0,       /* (diagnostics: an inconsistency reported by the port) */
    HDC_G4_CP_MEASURE = 1,    /* the cycle's measurements are with the drive */
    HDC_G4_CP_JOINT_TICK = 2, /* the drive ran its joint tick (hdc_g4_seqmon_joint_tick) */
    HDC_G4_CP_TASK_TICK = 3,  /* the drive ran its task tick: task cycles only */
    HDC_G4_CP_TRANSMIT = 4,   /* the cycle's frames went to the FDCAN */
    HDC_G4_CP_TIMEOUT = 5,    /* follower: the SYNC timeout was handled (instead of 1-3) */
    HDC_G4_CP_FEED = 6,       /* (expected next: the cycle is complete) */
    HDC_G4_CP_BEGIN = 7       /* (expected next: MEASURE or TIMEOUT) */
} hdc_g4_checkpoint;

typedef enum {
    HDC_G4_CYCLE_NONE = 0,
    HDC_G4_CYCLE_JOINT = 1,   /* measure, joint tick, [task tick], transmit */
    HDC_G4_CYCLE_TIMEOUT = 2, /* timeout, transmit */
    HDC_G4_CYCLE_START = 3    /* cycle master: the start counts as the cycle before the first */
} hdc_g4_cycle_kind;

typedef enum {
    HDC_G4_FEED_REFRESHED = 0, /* the cycle was complete, the WWDG refreshed */
    HDC_G4_FEED_DEFERRED = 1,  /* complete, but a resync cycle in the closed window: no write */
    HDC_G4_FEED_TRIPPED = 2    /* incomplete or out of order: the WWDG was tripped */
} hdc_g4_feed_result;

typedef struct {
    hdc_g4_wwdg *wd;
    uint8_t expected;      /* the next checkpoint allowed (hdc_g4_checkpoint) */
    uint8_t kind;          /* hdc_g4_cycle_kind of the cycle in progress */
    bool task_cycle;       /* this cycle is a task cycle: a task tick is due */
    bool resync;           /* the next refresh waits for the window (see above) */
    bool failed;           /* a checkpoint came out of order: latched, the WWDG tripped */
    uint32_t signature;    /* the checkpoints of this cycle folded in order */
    /* diagnostics for a debugger and the tests */
    uint8_t bad_checkpoint;   /* the first checkpoint out of order */
    uint8_t bad_expected;     /* what was expected instead */
    uint32_t refreshed;       /* cycles that refreshed the WWDG */
    uint32_t deferred;        /* complete cycles in a resync's closed window */
    uint32_t abandoned;       /* cycles begun and dropped without a tick (a SYNC not taken) */
} hdc_g4_seqmon;

/* primed: the first refresh needs no cycle (the cycle master refreshes at its first timer
 * update, before it opens a cycle); otherwise the first cycle is awaited. */
void hdc_g4_seqmon_init(hdc_g4_seqmon *m, hdc_g4_wwdg *wd, bool primed);

/* MEASURE, TASK_TICK, TRANSMIT or TIMEOUT (JOINT_TICK: a non-task cycle's). Out of order:
 * the WWDG is tripped at once. */
void hdc_g4_seqmon_pass(hdc_g4_seqmon *m, hdc_g4_checkpoint cp);
void hdc_g4_seqmon_joint_tick(hdc_g4_seqmon *m, bool task_cycle);

/* After MEASURE, the drive did not take the cycle (a SYNC it refused: no tick, nothing
 * refreshed; the follower's SYNC timeout follows). Anywhere else: out of order. */
void hdc_g4_seqmon_abandon(hdc_g4_seqmon *m);

/* The port saw the drive contradict itself (a tick without a new cycle): trips. */
void hdc_g4_seqmon_fail(hdc_g4_seqmon *m);

/* The end of a cycle: refresh if complete and in order (or defer, resync), trip otherwise.
 * Either way the next cycle begins. */
hdc_g4_feed_result hdc_g4_seqmon_feed(hdc_g4_seqmon *m);

#endif
