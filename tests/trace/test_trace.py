"""The drive's trace buffer: captures, triggers, pre-trigger history, ring wrap, validation.

Signals are built so that a recorded value names the joint tick it was taken at (signal 0 is
the tick itself), so order, decimation and trigger position are checked value by value."""
from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from .conftest import N_SIGNALS, Trace, ramp

# ---------------------------------------------------------------- immediate captures

def test_immediate_capture_of_a_ramp_is_exactly_the_ramp(trace: Trace) -> None:
    lib = trace.lib
    assert trace.configure([0], decimation=1) == lib.HDC_TRACE_OK
    assert int(trace.tr.length) == 4096
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    assert trace.state == lib.HDC_TRACE_RECORDING
    trace.run_until_done(ramp)
    assert trace.tick == 4096                       # one sample per tick, not one more
    assert int(trace.tr.trigger_sample) == 0
    assert trace.values() == [float(k) for k in range(4096)]


def test_immediate_capture_with_decimation_3_takes_every_third_tick_from_arming(trace: Trace) -> None:
    lib = trace.lib
    assert trace.configure([0, 2], decimation=3) == lib.HDC_TRACE_OK
    assert int(trace.tr.length) == 2048
    trace.run(ramp, 7)                              # ticks before arming are not recorded
    start = trace.tick
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)
    ticks = [start + 3 * i for i in range(2048)]
    assert trace.channel(0) == [float(k) for k in ticks]
    assert trace.channel(1) == [2000.0 + k for k in ticks]
    assert int(lib.hdc_trace_readable(trace.tr)) == 4096


def test_three_channels_use_capacity_floor_divided(trace: Trace) -> None:
    lib = trace.lib
    assert trace.configure([0, 1, 2]) == lib.HDC_TRACE_OK
    assert int(trace.tr.length) == 4096 // 3
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)
    assert trace.channel(2) == [2000.0 + k for k in range(1365)]


def test_four_channels_are_interleaved_in_their_configured_order(trace: Trace) -> None:
    lib = trace.lib
    order = [3, 0, 7, 1]
    assert trace.configure(order, decimation=2) == lib.HDC_TRACE_OK
    assert int(trace.tr.length) == 1024
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)
    vals = trace.values()
    assert len(vals) == 4096
    for i in range(1024):
        k = 2 * i
        assert vals[4 * i:4 * i + 4] == [ramp(k)[s] for s in order], i


def test_ticks_after_done_do_not_touch_the_capture(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0, 1, 2, 3])
    trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE)
    trace.run_until_done(ramp)
    before = trace.values()
    trace.run(ramp, 3000)
    assert trace.state == lib.HDC_TRACE_DONE
    assert trace.values() == before


# ---------------------------------------------------------------- level triggers

def test_rising_puts_the_crossing_at_pretrigger_with_history_before_it(trace: Trace) -> None:
    lib = trace.lib
    assert trace.configure([0, 5]) == lib.HDC_TRACE_OK     # length 2048
    # level exactly on a sample value: previous < level <= current fires on the value 300
    assert trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=300.0, pretrigger=40) == lib.HDC_TRACE_OK
    trace.run(ramp, 300)
    assert trace.state == lib.HDC_TRACE_WAITING
    trace.sample(ramp(trace.tick))                            # tick 300: the crossing
    assert trace.state == lib.HDC_TRACE_RECORDING
    trace.run_until_done(ramp)
    ts = int(trace.tr.trigger_sample)
    assert ts == 40
    expected = [float(k) for k in range(300 - 40, 300 - 40 + 2048)]
    assert trace.channel(0) == expected
    assert trace.channel(1) == [5000.0 + k for k in expected]
    assert trace.channel(0)[ts] == 300.0


def test_rising_does_not_fire_on_a_signal_already_above_the_level(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0])
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=5.0)
    trace.run(lambda k: [10.0 + k], 500)                      # above from the first tick
    assert trace.state == lib.HDC_TRACE_WAITING
    trace.run(lambda k: [-10.0 * (k % 2)], 2)                 # to -10 (no), back to 0 (no)
    trace.sample([5.0])                                        # 0 -> 5: level <= current fires
    assert trace.state == lib.HDC_TRACE_RECORDING


def test_falling_fires_where_the_signal_reaches_the_level_from_above(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([1, 0])                                    # trigger source is channel 1
    assert trace.arm(lib.HDC_TRACE_TRIG_FALLING, source=1, level=1500.0, pretrigger=10) == lib.HDC_TRACE_OK
    down = lambda k: [float(k), 2000.0 - k]                    # noqa: E731 - reaches 1500 at k=500
    trace.run(down, 500)
    assert trace.state == lib.HDC_TRACE_WAITING
    trace.run_until_done(down)
    ts = int(trace.tr.trigger_sample)
    assert ts == 10
    assert trace.channel(1)[ts] == 500.0                       # tick of the crossing
    assert trace.channel(0)[ts - 1:ts + 2] == [1501.0, 1500.0, 1499.0]
    assert trace.channel(1) == [float(k) for k in range(490, 490 + 2048)]


def test_falling_ignores_a_rising_crossing(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0])
    trace.arm(lib.HDC_TRACE_TRIG_FALLING, source=0, level=100.5)
    trace.run(ramp, 1000)                                      # rises through 100.5
    assert trace.state == lib.HDC_TRACE_WAITING


def test_ring_wrap_keeps_the_newest_history_in_time_order(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0, 1, 2, 3], decimation=1)                # length 1024
    assert trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=9876.5, pretrigger=700) == lib.HDC_TRACE_OK
    trace.run(ramp, 9878)                                      # ~9.6 ring turns; fires at 9877
    assert trace.state == lib.HDC_TRACE_RECORDING
    trace.run_until_done(ramp)
    assert int(trace.tr.trigger_sample) == 700
    first = 9877 - 700
    assert trace.channel(0) == [float(k) for k in range(first, first + 1024)]
    assert trace.channel(3) == [3000.0 + k for k in range(first, first + 1024)]


def test_the_trigger_waits_for_the_pretrigger_history(trace: Trace) -> None:
    """Decision: the history is required; a crossing before it exists is not remembered."""
    lib = trace.lib
    trace.configure([0], decimation=2)
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=3.0, pretrigger=10)
    trace.run(ramp, 3000)                                      # crosses 3.0 at tick 3 only
    assert trace.state == lib.HDC_TRACE_WAITING
    # a later crossing with the history in place fires, and the capture is full length
    saw = lambda k: [float(k % 100)]                           # noqa: E731 - crosses 3.0 every 100 ticks
    trace.run_until_done(saw)
    assert int(trace.tr.trigger_sample) == 10
    assert int(lib.hdc_trace_readable(trace.tr)) == 4096


def test_a_trigger_between_decimated_samples_is_not_missed(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([1, 0], decimation=10)                     # channel 0: the tick
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=0.5, pretrigger=2)
    pulse = lambda k: [1.0 if k == 23 else 0.0, float(k)]      # noqa: E731 - one tick wide
    trace.run_until_done(pulse)
    ts = int(trace.tr.trigger_sample)
    assert ts == 2
    ticks = trace.channel(0)
    # the grid runs from arming (0, 10, 20, ...); the first grid sample after tick 23 is 30
    assert ticks[:4] == [10.0, 20.0, 30.0, 40.0]
    assert ticks == [10.0 * i for i in range(1, 1 + 2048)]
    assert all(v == 0.0 for v in trace.channel(1))            # the pulse itself fell between samples


def test_a_trigger_on_a_grid_tick_makes_that_tick_the_trigger_sample(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0], decimation=10)
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=40.0, pretrigger=3)
    trace.run_until_done(ramp)
    vals = trace.values()
    assert vals[int(trace.tr.trigger_sample)] == 40.0
    assert vals[:5] == [10.0, 20.0, 30.0, 40.0, 50.0]


# ---------------------------------------------------------------- step and fault triggers

def _setpoint(step_at: int, jump: float) -> Callable[[int], list[float]]:
    def fn(k: int) -> list[float]:
        base = 0.1 * k                                         # slow ramp: 0.1 per tick
        return [float(k), base + (jump if k >= step_at else 0.0)]
    return fn


@pytest.mark.parametrize("jump", [2.0, -2.0])
def test_step_fires_on_a_setpoint_step_not_on_a_slow_ramp(trace: Trace, jump: float) -> None:
    lib = trace.lib
    # decimation 10: the ramp moves 1.0 between recorded samples, above the 0.5 level, so a
    # trigger evaluated on decimated samples only would fire on the ramp
    trace.configure([0, 1], decimation=10)
    assert trace.arm(lib.HDC_TRACE_TRIG_STEP, source=1, level=0.5, pretrigger=5) == lib.HDC_TRACE_OK
    fn = _setpoint(1005, jump)
    trace.run(fn, 1005)
    assert trace.state == lib.HDC_TRACE_WAITING
    trace.run_until_done(fn)
    ts = int(trace.tr.trigger_sample)
    assert ts == 5
    ticks = trace.channel(0)
    assert ticks[ts] == 1010.0                                 # first grid tick at/after the step
    assert ticks[:ts] == [960.0, 970.0, 980.0, 990.0, 1000.0]
    sig = trace.channel(1)
    assert sig[ts] == pytest.approx(101.0 + jump, abs=1e-3)
    assert sig[ts - 1] == pytest.approx(100.0, abs=1e-3)


def test_step_does_not_fire_on_a_ramp_below_the_level_even_over_many_ticks(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([1], decimation=1000)
    trace.arm(lib.HDC_TRACE_TRIG_STEP, source=1, level=0.5)
    trace.run(_setpoint(10**9, 0.0), 20_000)
    assert trace.state == lib.HDC_TRACE_WAITING


def test_fault_trigger_fires_when_the_fault_flag_goes_true(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0])
    assert trace.arm(lib.HDC_TRACE_TRIG_FAULT, source=0, level=0.0, pretrigger=100) == lib.HDC_TRACE_OK
    fault = lambda k: k >= 777                                 # noqa: E731
    trace.run(ramp, 777, fault)
    assert trace.state == lib.HDC_TRACE_WAITING
    trace.run_until_done(ramp, fault=fault)
    ts = int(trace.tr.trigger_sample)
    assert ts == 100
    assert trace.values()[ts] == 777.0
    assert trace.values()[0] == 677.0


def test_a_fault_standing_at_arming_does_not_fire_until_it_recurs(trace: Trace) -> None:
    """Decision: FAULT is edge-triggered; the first tick after arming only sets the previous flag."""
    lib = trace.lib
    trace.configure([0])
    trace.arm(lib.HDC_TRACE_TRIG_FAULT)
    trace.run(ramp, 50, lambda k: True)
    assert trace.state == lib.HDC_TRACE_WAITING
    fault = lambda k: not (60 <= k < 70)                       # noqa: E731 - cleared, then again
    trace.run(ramp, 20, fault)                                 # ticks 50..69
    assert trace.state == lib.HDC_TRACE_WAITING
    trace.run(ramp, 1, fault)                                  # tick 70: false -> true
    assert trace.state == lib.HDC_TRACE_RECORDING
    trace.run_until_done(ramp, fault=fault)
    assert trace.values()[int(trace.tr.trigger_sample)] == 70.0


# ---------------------------------------------------------------- unavailable signals

def test_a_channel_beyond_the_signal_vector_records_nan_and_a_source_beyond_never_fires(trace: Trace) -> None:
    lib = trace.lib
    assert trace.configure([0, 40]) == lib.HDC_TRACE_OK        # 40 < HDC_TRACE_MAX_SIGNALS
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)                                 # the vector has 8 signals
    assert trace.channel(0) == [float(k) for k in range(2048)]
    assert all(math.isnan(v) for v in trace.channel(1))

    assert trace.arm(lib.HDC_TRACE_TRIG_STEP, source=40, level=0.5) == lib.HDC_TRACE_OK
    trace.run(lambda k: [1e6 * (k % 2)] * N_SIGNALS, 500)      # huge steps, but not on signal 40
    assert trace.state == lib.HDC_TRACE_WAITING


# ---------------------------------------------------------------- validation and states

def _bad_configs(trace: Trace) -> list[tuple[str, int]]:
    lib = trace.lib
    sig = trace.ffi.new("uint8_t[4]", [0, 1, 2, 3])
    return [
        ("channels 0", int(lib.hdc_trace_configure(trace.tr, 0, sig, 1))),
        ("channels 5", int(lib.hdc_trace_configure(trace.tr, 5, sig, 1))),
        ("signal 64", trace.configure([1, 64])),
        ("signal 255", trace.configure([255])),
        ("decimation 0", trace.configure([0], decimation=0)),
        ("decimation 1001", trace.configure([0], decimation=1001)),
        ("NULL signals", int(lib.hdc_trace_configure(trace.tr, 1, trace.ffi.NULL, 1))),
    ]


def _bad_arms(trace: Trace) -> list[tuple[str, int]]:
    lib = trace.lib
    length = int(trace.tr.length)
    return [
        ("mode 5", trace.arm(5)),
        ("source 64", trace.arm(lib.HDC_TRACE_TRIG_RISING, source=64)),
        ("level NaN", trace.arm(lib.HDC_TRACE_TRIG_RISING, level=math.nan)),
        ("level inf", trace.arm(lib.HDC_TRACE_TRIG_FALLING, level=math.inf)),
        ("level -inf on FAULT", trace.arm(lib.HDC_TRACE_TRIG_FAULT, level=-math.inf)),
        ("STEP level 0", trace.arm(lib.HDC_TRACE_TRIG_STEP, level=0.0)),
        ("STEP level < 0", trace.arm(lib.HDC_TRACE_TRIG_STEP, level=-1.0)),
        ("STEP level NaN", trace.arm(lib.HDC_TRACE_TRIG_STEP, level=math.nan)),
        ("IMMEDIATE with pretrigger", trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE, pretrigger=1)),
        ("pretrigger = length", trace.arm(lib.HDC_TRACE_TRIG_RISING, pretrigger=length)),
    ]


def test_refused_settings_return_e_arg_and_change_nothing(trace: Trace) -> None:
    lib = trace.lib
    # a finished capture to protect as well as the settings
    assert trace.configure([2, 1], decimation=3) == lib.HDC_TRACE_OK
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)
    before = trace.settings()
    data = trace.values()
    for name, rc in _bad_configs(trace) + _bad_arms(trace):
        assert rc == lib.HDC_TRACE_E_ARG, name
        assert trace.settings() == before, name
    assert trace.values() == data
    # the limits themselves are accepted
    assert trace.configure([63, 0, 0, 0], decimation=1000) == lib.HDC_TRACE_OK
    assert trace.arm(lib.HDC_TRACE_TRIG_RISING, source=63, level=-1e30, pretrigger=1023) == lib.HDC_TRACE_OK


def test_null_arguments_are_refused(trace: Trace) -> None:
    lib, ffi = trace.lib, trace.ffi
    sig = ffi.new("uint8_t[1]", [0])
    out = ffi.new("float *")
    assert lib.hdc_trace_configure(ffi.NULL, 1, sig, 1) == lib.HDC_TRACE_E_ARG
    assert lib.hdc_trace_arm(ffi.NULL, lib.HDC_TRACE_TRIG_IMMEDIATE, 0, 0.0, 0) == lib.HDC_TRACE_E_ARG
    assert lib.hdc_trace_read(ffi.NULL, 0, out) == lib.HDC_TRACE_E_ARG
    assert lib.hdc_trace_readable(ffi.NULL) == 0
    lib.hdc_trace_sample(ffi.NULL, ffi.new("float[1]"), 1, False)   # must not crash
    lib.hdc_trace_abort(ffi.NULL)
    lib.hdc_trace_init(ffi.NULL)
    trace.configure([0])
    trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE)
    trace.run_until_done(ramp)
    assert lib.hdc_trace_read(trace.tr, 0, ffi.NULL) == lib.HDC_TRACE_E_ARG
    lib.hdc_trace_init(trace.tr)
    trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE)
    for _ in range(4096):
        lib.hdc_trace_sample(trace.tr, ffi.NULL, 8, False)        # NULL vector: NaN, no crash
    assert trace.state == lib.HDC_TRACE_DONE
    assert math.isnan(trace.read(0)[1])


@pytest.mark.parametrize("running", ["waiting", "recording", "pending"])
def test_configure_and_arm_are_busy_while_a_capture_runs(trace: Trace, running: str) -> None:
    lib = trace.lib
    trace.configure([0, 1], decimation=5)
    if running == "waiting":
        trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=1e9)
        trace.run(ramp, 10)
        assert trace.state == lib.HDC_TRACE_WAITING
    elif running == "recording":
        trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE)
        trace.run(ramp, 10)
        assert trace.state == lib.HDC_TRACE_RECORDING
    else:                                                      # triggered between grid ticks
        trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=6.5)
        trace.run(ramp, 8)                                     # fires at tick 7; grid 0, 5, 10
        assert trace.state == lib.HDC_TRACE_RECORDING
    before = trace.settings()
    assert trace.configure([0], decimation=1) == lib.HDC_TRACE_E_BUSY
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_E_BUSY
    assert trace.arm(5) == lib.HDC_TRACE_E_BUSY                # busy wins over a bad argument
    assert trace.settings() == before
    assert int(lib.hdc_trace_readable(trace.tr)) == 0
    rc, v = trace.read(0)
    assert rc == lib.HDC_TRACE_E_BUSY and v == -12345.0


def test_abort_while_waiting_keeps_the_history_readable_and_allows_rearming(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0, 1, 2, 3])                              # length 1024
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=1e9, pretrigger=10)
    trace.run(ramp, 3000)
    lib.hdc_trace_abort(trace.tr)
    assert trace.state == lib.HDC_TRACE_IDLE
    assert int(trace.tr.trigger_sample) == int(trace.tr.recorded) == 1024   # no trigger in it
    assert trace.channel(0) == [float(k) for k in range(3000 - 1024, 3000)]
    data = trace.values()
    trace.run(ramp, 100)                                       # idle: ticks record nothing
    assert trace.values() == data
    lib.hdc_trace_abort(trace.tr)                              # abort is always fine
    assert trace.state == lib.HDC_TRACE_IDLE
    start = trace.tick
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)
    assert trace.channel(0) == [float(k) for k in range(start, start + 1024)]


def test_abort_while_recording_keeps_the_partial_capture_with_its_trigger(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0])
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=50.0, pretrigger=20)
    trace.run(ramp, 60)                                        # trigger at tick 50, 10 after it
    lib.hdc_trace_abort(trace.tr)
    vals = trace.values()
    assert vals == [float(k) for k in range(60)]
    assert vals[int(trace.tr.trigger_sample)] == 50.0


def test_read_outside_the_capture_is_no_data(trace: Trace) -> None:
    lib = trace.lib
    rc, v = trace.read(0)
    assert rc == lib.HDC_TRACE_E_NO_DATA and v == -12345.0     # nothing captured yet
    assert int(lib.hdc_trace_readable(trace.tr)) == 0
    trace.configure([0, 1])
    trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=1e9)
    trace.run(ramp, 5)
    lib.hdc_trace_abort(trace.tr)
    assert int(lib.hdc_trace_readable(trace.tr)) == 10
    assert trace.read(9) == (lib.HDC_TRACE_OK, 1004.0)
    for index in (10, 11, 4095, 4096, 65535):
        rc, v = trace.read(index)
        assert rc == lib.HDC_TRACE_E_NO_DATA and v == -12345.0, index


def test_configure_and_arm_discard_the_previous_capture(trace: Trace) -> None:
    lib = trace.lib
    trace.configure([0])
    trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE)
    trace.run_until_done(ramp)
    assert trace.configure([0, 1]) == lib.HDC_TRACE_OK         # layout changes: old data is gone
    assert int(lib.hdc_trace_readable(trace.tr)) == 0
    assert trace.read(0)[0] == lib.HDC_TRACE_E_NO_DATA
    trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE)
    trace.run_until_done(ramp)
    assert trace.arm(lib.HDC_TRACE_TRIG_RISING, source=0, level=1e9) == lib.HDC_TRACE_OK
    trace.run(ramp, 3)
    lib.hdc_trace_abort(trace.tr)
    assert int(lib.hdc_trace_readable(trace.tr)) == 6          # only the new capture's samples


def test_init_leaves_a_usable_default_configuration(trace: Trace) -> None:
    lib = trace.lib
    assert (int(trace.tr.channels), int(trace.tr.decimation), int(trace.tr.length)) == (1, 1, 4096)
    assert trace.state == lib.HDC_TRACE_IDLE
    assert trace.arm(lib.HDC_TRACE_TRIG_IMMEDIATE) == lib.HDC_TRACE_OK
    trace.run_until_done(ramp)
    assert trace.values()[:3] == [0.0, 1.0, 2.0]
