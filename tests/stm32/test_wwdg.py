"""The window watchdog (firmware/ports/stm32g474/wwdg.c) against the register-level WWDG fake:
its configuration from the joint period checked on the fake's counter (not on the formulas
that produced it), the early and late resets, and the program-sequence monitor: a complete
cycle refreshes, every checkpoint out of order resets at once, many normal cycles never do."""
from __future__ import annotations

import random

import pytest

from .g4_fake import (CAUSE_EARLY, CAUSE_LATE, CAUSE_SOFTWARE, CP_FEED, CP_JOINT_TICK,
                      CP_MEASURE, CP_TASK_TICK, CP_TIMEOUT, CP_TRANSMIT, FEED_DEFERRED,
                      FEED_REFRESHED, FEED_TRIPPED, PCLK1_MHZ, W_CFR, W_CR, G4Fake, Wwdg)

P = 1000            # the paper's joint period, us
WDGA, T6 = 1 << 7, 1 << 6
# a step at WDGTB = 1 is 8192 PCLK1 cycles; a phase anywhere in it
PHASES = (0, 1, 4096, 8191)


@pytest.fixture()
def wd(g4: G4Fake) -> Wwdg:
    w = Wwdg(g4)
    w.reset()
    return w


def joint_cycle(wd: Wwdg, task: bool = False) -> int:
    wd.passes(CP_MEASURE)
    wd.joint_tick(task)
    if task:
        wd.passes(CP_TASK_TICK)
    wd.passes(CP_TRANSMIT)
    return wd.feed()


def timeout_cycle(wd: Wwdg) -> int:
    wd.passes(CP_TIMEOUT, CP_TRANSMIT)
    return wd.feed()


def settled(wd: Wwdg, phase: int = 0) -> None:
    """Started, and one cycle a period later refreshed: out of resync, at a refresh."""
    wd.reset(phase)
    wd.start(P)
    wd.advance_us(P)
    assert joint_cycle(wd) == FEED_REFRESHED
    assert wd.mon("resync") == 0 and wd.resets == 0


# ---- configuration -------------------------------------------------------------------------

def test_1ms_configuration_is_the_documented_one(wd: Wwdg) -> None:
    c = wd.config(P)
    assert c is not None
    assert (c.wdgtb, c.t, c.w) == (1, 0x6F, 0x63)        # wwdg.h's worked example
    assert c.step_ns == 48188                              # 8192 / 170 MHz
    assert (c.early_ns // 1000, c.open_ns // 1000, c.close_ns // 1000, c.late_ns // 1000) == (
        530, 626, 2264, 2313)


def test_every_period_the_port_accepts_has_a_configuration(wd: Wwdg) -> None:
    """drive_port.c takes joint periods of 250 us .. 40 ms: each has one, within the rules."""
    for period_us in range(250, 40001):
        c = wd.config(period_us)
        assert c is not None, period_us
        d, n, s = c.t - c.w, c.t - 0x40, (4096 << c.wdgtb) / PCLK1_MHZ
        assert (d - 1) * s >= period_us / 2 and (d + 1) * s <= 0.8 * period_us, period_us
        assert (d + 1) * s + 1.6 * period_us <= n * s and (n + 1) * s <= 3 * period_us, period_us


@pytest.mark.parametrize("period_us", [250, 500, 1000, 2000, 5000, 10000, 40000])
def test_configuration_rules_hold_for_any_period(wd: Wwdg, period_us: int) -> None:
    c = wd.config(period_us)
    assert c is not None, period_us
    d, n = c.t - c.w, c.t - 0x40
    assert 0x40 < c.w < c.t <= 0x7F and 0 <= c.wdgtb <= 7
    step = (4096 << c.wdgtb) / PCLK1_MHZ                   # us, RM0440 43.3.4
    assert abs(c.step_ns / 1000 - step) < 0.001
    assert (d - 1) * step >= period_us / 2                 # twice the rate always resets
    assert (d + 1) * step <= 0.8 * period_us               # 20 % early never does
    assert n * step >= (d + 1) * step + 1.6 * period_us    # a resync, then a SYNC timeout
    assert (n + 1) * step <= 3 * period_us                 # a stalled loop within 3 periods
    if c.wdgtb > 0:                                        # the finest step that fits
        assert not rules_hold(period_us, c.wdgtb - 1)


def rules_hold(period_us: int, wdgtb: int) -> bool:
    """wwdg.h's rules (1)-(5) for one prescaler, written out again here."""
    s, p = 4096 << wdgtb, period_us * PCLK1_MHZ           # PCLK1 cycles
    d = -(-p // (2 * s)) + 1
    n = -(-(5 * (d + 1) * s + 8 * p) // (5 * s))
    return 5 * (d + 1) * s <= 4 * p and (n + 1) * s <= 3 * p and d < n <= 63


def test_too_short_a_period_is_refused(wd: Wwdg) -> None:
    assert wd.config(100) is None      # a step of 24 us cannot bracket 100 us with margins
    assert wd.config(200) is None      # nor 200 us (drive_port.c accepts 250 us and up)
    assert wd.config(0) is None
    assert wd.config(1000, pclk_hz=170_500_000) is None   # not a whole number of MHz


@pytest.mark.parametrize("phase", PHASES)
def test_the_window_is_where_the_configuration_says(wd: Wwdg, phase: int) -> None:
    """On the fake's counter, for any prescaler phase, with refreshes the hardware alone
    judges: one at open_ns passes, one at close_ns passes, one before early_ns resets
    (early); without one the reset comes between close_ns and late_ns (late)."""
    c = wd.config(P)
    assert c is not None
    for at_us, resets in ((c.open_ns / 1000, 0), (c.close_ns / 1000, 0),
                          (c.early_ns / 1000 - 1, 1)):
        wd.reset(phase)
        wd.start(P)
        wd.advance_us(at_us)
        wd.lib.h_wd_raw_refresh()
        assert wd.resets == resets, (phase, at_us)
        if resets:
            assert wd.cause == CAUSE_EARLY
    wd.reset(phase)
    wd.start(P)
    wd.advance_us(c.close_ns / 1000 - 1)
    assert wd.resets == 0
    wd.advance_us((c.late_ns - c.close_ns) / 1000 + 2)
    assert wd.resets == 1 and wd.cause == CAUSE_LATE       # T6 cleared: 0x40 -> 0x3F


def test_start_writes_the_window_then_enables(wd: Wwdg) -> None:
    wd.start(P)
    assert wd.log() == [(W_CFR, (1 << 11) | 0x63), (W_CR, WDGA | 0x6F)]   # EWI = 0
    assert wd.reg(W_CR) == WDGA | 0x6F and wd.reg(W_CFR) == (1 << 11) | 0x63
    assert wd.stat("enables") == 1 and wd.stat("bad_writes") == 0


# ---- early and late ------------------------------------------------------------------------

@pytest.mark.parametrize("phase", PHASES)
def test_a_cycle_that_comes_too_soon_resets(wd: Wwdg, phase: int) -> None:
    settled(wd, phase)
    wd.advance_us(P * 0.45)                                 # a loop at twice the rate
    assert joint_cycle(wd) == FEED_REFRESHED                # in order: the monitor writes ...
    assert wd.resets == 1 and wd.cause == CAUSE_EARLY       # ... and the hardware resets


@pytest.mark.parametrize("phase", PHASES)
def test_a_cycle_that_comes_too_late_resets(wd: Wwdg, phase: int) -> None:
    settled(wd, phase)
    wd.advance_us(2.4 * P)                                  # a stalled loop
    assert wd.resets == 1 and wd.cause == CAUSE_LATE
    joint_cycle(wd)                                         # too late: the part is in reset
    assert wd.stat("writes_in_reset") == 1 and wd.resets == 1


@pytest.mark.parametrize("late", [0.8, 1.0, 1.2, 1.5, 2.2])
def test_cycles_within_the_window_never_reset(wd: Wwdg, late: float) -> None:
    settled(wd, 4096)
    for _ in range(20):
        wd.advance_us(late * P)
        assert joint_cycle(wd) == FEED_REFRESHED
    assert wd.resets == 0 and wd.stat("refreshes") == 21


# ---- the sequence ----------------------------------------------------------------------------

def missing_joint_tick(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE, CP_TRANSMIT)


def task_tick_on_a_joint_cycle(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE)
    wd.joint_tick(False)
    wd.passes(CP_TASK_TICK)


def missing_task_tick(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE)
    wd.joint_tick(True)
    wd.passes(CP_TRANSMIT)


def transmit_before_measure(wd: Wwdg) -> None:
    wd.passes(CP_TRANSMIT)


def repeated_measure(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE, CP_MEASURE)


def repeated_joint_tick(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE)
    wd.joint_tick(False)
    wd.joint_tick(False)


def repeated_transmit(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE)
    wd.joint_tick(False)
    wd.passes(CP_TRANSMIT, CP_TRANSMIT)


def joint_tick_before_measure(wd: Wwdg) -> None:
    wd.joint_tick(False)


def timeout_inside_a_cycle(wd: Wwdg) -> None:
    wd.passes(CP_MEASURE, CP_TIMEOUT)


ORDER_FAULTS = {
    missing_joint_tick: (CP_TRANSMIT, CP_JOINT_TICK),
    task_tick_on_a_joint_cycle: (CP_TASK_TICK, CP_TRANSMIT),
    missing_task_tick: (CP_TRANSMIT, CP_TASK_TICK),
    transmit_before_measure: (CP_TRANSMIT, 7),       # 7: BEGIN (measure or timeout)
    repeated_measure: (CP_MEASURE, CP_JOINT_TICK),
    repeated_joint_tick: (CP_JOINT_TICK, CP_TRANSMIT),
    repeated_transmit: (CP_TRANSMIT, CP_FEED),
    joint_tick_before_measure: (CP_JOINT_TICK, 7),
    timeout_inside_a_cycle: (CP_TIMEOUT, CP_JOINT_TICK),
}


@pytest.mark.parametrize("fault", list(ORDER_FAULTS), ids=lambda f: f.__name__)
def test_a_checkpoint_out_of_order_resets_at_once(wd: Wwdg, fault) -> None:  # type: ignore[no-untyped-def]
    settled(wd)
    wd.advance_us(P)                                        # the window is open: not timing
    fault(wd)
    assert wd.resets == 1 and wd.cause == CAUSE_SOFTWARE    # T6 written 0, at the checkpoint
    assert (wd.mon("bad_checkpoint"), wd.mon("bad_expected")) == ORDER_FAULTS[fault]
    assert wd.mon("failed") == 1
    assert wd.feed() == FEED_TRIPPED                        # latched: no refresh after it
    assert wd.stat("refreshes") == 1                        # only the settling cycle's


def test_an_incomplete_cycle_is_not_a_refresh(wd: Wwdg) -> None:
    settled(wd)
    wd.advance_us(P)
    wd.passes(CP_MEASURE)
    wd.joint_tick(False)                                    # no transmit
    assert wd.feed() == FEED_TRIPPED
    assert wd.resets == 1 and wd.cause == CAUSE_SOFTWARE
    assert wd.mon("bad_checkpoint") == CP_FEED


def test_two_refreshes_for_one_cycle_reset(wd: Wwdg) -> None:
    settled(wd)
    wd.advance_us(P)
    assert joint_cycle(wd) == FEED_REFRESHED
    wd.advance_us(P)
    assert wd.feed() == FEED_TRIPPED                        # no checkpoints since
    assert wd.resets == 1 and wd.cause == CAUSE_SOFTWARE


def test_the_signature_catches_a_skipped_checkpoint(wd: Wwdg) -> None:
    """`expected` corrupted to "complete" after measure (a jump over the joint tick): the state
    machine is satisfied, the signature is not."""
    settled(wd)
    wd.advance_us(P)
    wd.passes(CP_MEASURE)
    wd.lib.h_wd_poke(CP_FEED, 0)
    assert wd.feed() == FEED_TRIPPED and wd.resets == 1


def test_the_signature_catches_a_flipped_bit(wd: Wwdg) -> None:
    settled(wd)
    wd.advance_us(P)
    wd.passes(CP_MEASURE)
    wd.joint_tick(False)
    wd.passes(CP_TRANSMIT)
    wd.lib.h_wd_poke(0xFFFFFFFF, 1 << 13)
    assert wd.feed() == FEED_TRIPPED and wd.resets == 1


def test_the_signature_tells_a_task_cycle_from_a_joint_cycle(wd: Wwdg) -> None:
    """A task cycle's checkpoints with the joint tick claiming a plain cycle (state forced
    along): the fold differs."""
    settled(wd)
    wd.advance_us(P)
    wd.passes(CP_MEASURE)
    wd.joint_tick(True)
    wd.passes(CP_TASK_TICK, CP_TRANSMIT)
    wd.lib.h_wd_poke(0xFFFFFFFF, 0)
    assert wd.feed() == FEED_REFRESHED                     # the genuine task cycle passes
    wd.advance_us(P)
    wd.passes(CP_MEASURE)
    wd.joint_tick(False)
    wd.lib.h_wd_poke(CP_TASK_TICK, 0)                      # a task tick forced in
    wd.passes(CP_TASK_TICK, CP_TRANSMIT)
    assert wd.feed() == FEED_TRIPPED


def test_a_refused_cycle_is_abandoned_without_a_refresh(wd: Wwdg) -> None:
    settled(wd)
    wd.advance_us(P)
    wd.passes(CP_MEASURE)
    wd.lib.h_wd_abandon()                                  # the drive did not take the SYNC
    assert wd.mon("abandoned") == 1 and wd.resets == 0 and wd.stat("refreshes") == 1
    wd.advance_us(0.5 * P)                                 # the SYNC timeout, 1.5 P on
    assert timeout_cycle(wd) == FEED_REFRESHED and wd.resets == 0
    wd.lib.h_wd_abandon()                                  # with no cycle begun: out of order
    assert wd.resets == 1 and wd.cause == CAUSE_SOFTWARE


# ---- resync, hold ---------------------------------------------------------------------------

def test_after_a_sync_timeout_an_early_sync_is_deferred_not_a_reset(wd: Wwdg) -> None:
    settled(wd)
    wd.advance_us(1.5 * P)
    assert timeout_cycle(wd) == FEED_REFRESHED and wd.mon("resync") == 1
    writes = len(wd.log())
    wd.advance_us(0.2 * P)                                 # SYNC back, in the master's phase
    assert joint_cycle(wd) == FEED_DEFERRED                # window closed: no write at all
    assert len(wd.log()) == writes and wd.resets == 0
    wd.advance_us(P)
    assert joint_cycle(wd) == FEED_REFRESHED and wd.mon("resync") == 0
    wd.advance_us(0.4 * P)                                 # back in step: too soon resets
    joint_cycle(wd)
    assert wd.resets == 1 and wd.cause == CAUSE_EARLY


@pytest.mark.parametrize("phase", PHASES)
def test_a_deferred_cycle_then_a_sync_timeout_is_still_in_the_window(wd: Wwdg,
                                                                     phase: int) -> None:
    """The worst case rule (3) is for: after a SYNC timeout, SYNC cycles deferred up to the
    moment the window opens, then no SYNC for 1.5 periods: the timeout cycle still refreshes."""
    settled(wd, phase)
    wd.advance_us(1.5 * P)
    assert timeout_cycle(wd) == FEED_REFRESHED
    deferred = 0
    while not wd.lib.h_wd_window_open():
        assert joint_cycle(wd) == FEED_DEFERRED
        deferred += 1
        wd.advance_us(10)
    assert deferred > 50                                   # the window was closed ~600 us
    wd.advance_us(1.5 * P)
    assert timeout_cycle(wd) == FEED_REFRESHED
    assert wd.resets == 0


def test_a_hold_lets_a_flash_operation_pass_and_the_window_returns(wd: Wwdg) -> None:
    settled(wd)
    wd.advance_us(0.7 * P)
    wd.lib.h_wd_hold()                                     # before an erase
    assert wd.mon("held") == 1 and wd.lib.h_wd_window_open() == 1
    assert wd.reg(W_CFR) == (7 << 11) | 0x7F and wd.counter == 0x7F
    wd.advance_us(60_000)                                  # two page erases and more
    assert wd.resets == 0
    wd.lib.h_wd_hold()                                     # the next operation
    wd.advance_us(60_000)
    assert wd.resets == 0
    assert joint_cycle(wd) == FEED_REFRESHED               # any time: no window while held
    assert wd.mon("held") == 0 and wd.mon("resync") == 1
    assert wd.log()[-2:] == [(W_CR, WDGA | 0x6F), (W_CFR, (1 << 11) | 0x63)]   # T, then W
    wd.advance_us(0.3 * P)
    assert joint_cycle(wd) == FEED_DEFERRED                # resync after the hold
    wd.advance_us(P)
    assert joint_cycle(wd) == FEED_REFRESHED
    wd.advance_us(0.3 * P)
    joint_cycle(wd)
    assert wd.resets == 1 and wd.cause == CAUSE_EARLY      # the window is back


def test_a_hold_is_bounded(wd: Wwdg) -> None:
    settled(wd)
    wd.lib.h_wd_hold()
    wd.advance_us(64 * 4096 * 128 / PCLK1_MHZ + 10)        # 64 steps of 3.08 ms
    assert wd.resets == 1 and wd.cause == CAUSE_LATE


# ---- many cycles -----------------------------------------------------------------------------

def test_many_normal_cycles_never_reset(wd: Wwdg) -> None:
    """5000 joint cycles (every tenth a task cycle) with +-15 % jitter, lost SYNCs bridged by
    SYNC timeouts, SYNCs that come back at any phase after one: not one reset."""
    rng = random.Random(14)
    for phase in PHASES:
        wd.reset(phase)
        wd.start(P)
        refreshed = deferred = 0
        for k in range(1250):
            if rng.random() < 0.03:                        # SYNC lost: the timeout 1.5 P on
                wd.advance_us(1.5 * P)
                assert timeout_cycle(wd) == FEED_REFRESHED
                wd.advance_us(rng.uniform(0.05, 1.4) * P)  # the master's next SYNC
            else:
                wd.advance_us(rng.uniform(0.85, 1.15) * P)
            r = joint_cycle(wd, task=k % 10 == 0)
            assert r in (FEED_REFRESHED, FEED_DEFERRED)
            refreshed += r == FEED_REFRESHED
            deferred += r == FEED_DEFERRED
        assert wd.resets == 0, phase
        assert wd.mon("failed") == 0
        assert refreshed > 1150 and deferred < 60
