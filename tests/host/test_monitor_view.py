"""host.monitor_view: the monitor frame shows what the tracker saw, in a fixed layout."""
from __future__ import annotations

import pytest

from hil.plant.surface import LineSurface
from host.bus_log import drive_state_names, fault_bit_names, fault_names
from host.monitor_view import (MONITOR_LINES, MONITOR_WIDTH, Telemetry, TelemetryTracker,
                               render_monitor)
from protocol.codec import Protocol

from .conftest import synthetic_frames


def _fed(n_cycles, *, corrupt=(), **kw):
    syn = synthetic_frames(n_cycles, corrupt=corrupt)
    tracker = TelemetryTracker(**kw)
    proto = Protocol()
    for m in syn.messages:
        tracker.handle(proto, m, t=m.timestamp)
    return tracker, syn


def test_layout_is_fixed():
    for tel in (Telemetry(), Telemetry(drive_state="X" * 30, fault_names=("A" * 80,),
                                       force_history=tuple(range(500)))):
        lines = render_monitor(tel)
        assert len(lines) == MONITOR_LINES
        assert all(len(ln) == MONITOR_WIDTH for ln in lines)


def test_state_faults_and_values_are_shown():
    tel = Telemetry(drive_state="RUNNING_X", fault_names=("FOO_LOST", "BAR"), cycle=4321,
                    force=19.5, force_desired=20.0, velocity=0.25, velocity_desired=0.3,
                    tau1=12.34, tau2=-5.5, drive_e2e_errors=7, host_e2e_errors=3,
                    deadline_misses=9, joint_tick_time_us=42.5, frames_per_s=3100,
                    status_age_s=0.02, force_history=(10.0, 20.0))
    text = "\n".join(render_monitor(tel))
    for part in ("RUNNING_X", "FOO_LOST, BAR", "cycle 4321", "19.500", "20.000", "+0.500",
                 "0.2500", "0.3000", "+0.0500", "+12.34", "-5.50", "drive     7",
                 "host     3", "deadline misses     9", "42.5 us", "3100 frames/s", "0.02 s"):
        assert part in text, part
    assert "STALE" not in text
    assert "STALE" in "\n".join(render_monitor(Telemetry(status_age_s=0.5)))
    assert "faults none" in "\n".join(render_monitor(Telemetry(drive_state="A", status_age_s=0.0)))
    # no DRIVE_STATUS yet: the faults are unknown, not "none"
    assert "faults --" in "\n".join(render_monitor(Telemetry(drive_state="A")))


def test_tracker_keeps_the_latest_from_the_frames():
    tracker, syn = _fed(560)
    last_t = syn.messages[-1].timestamp
    tel = tracker.snapshot(now=last_t)
    names = drive_state_names()
    assert tel.drive_state == names[3]
    assert tel.fault_names == fault_names(0x22, fault_bit_names())
    assert tel.fault_names and tel.fault_names[-1] == fault_bit_names().get(0x20, "BIT5")
    assert tel.cycle == 559
    assert tel.force == pytest.approx(20.0, abs=1e-3)           # |F|
    assert tel.force_desired == pytest.approx(20.0)
    assert tel.velocity == pytest.approx(0.3, abs=1e-4)         # |v| of the tip
    assert tel.velocity_desired == pytest.approx(0.3)
    assert tel.drive_e2e_errors == 3 and tel.deadline_misses == 2
    assert tel.host_e2e_errors == 0
    assert tel.joint_tick_time_us == pytest.approx(12.3)
    # the last DRIVE_STATUS was in cycle 550, 9 cycles before the last frame
    assert tel.status_age_s == pytest.approx(0.009, abs=1e-4)
    # one second window: all 560 cycles' frames (4 per cycle + 3 more per task cycle)
    assert tel.frames_per_s == pytest.approx(560 * 4 + 56 * 3) == len(syn.messages)
    # half a second later only the frames of the last 0.5 s are in the window
    later = tracker.snapshot(now=last_t + 0.5).frames_per_s
    assert later == pytest.approx(sum(1 for m in syn.messages if m.timestamp >= last_t - 0.5))
    assert len(tel.force_history) == 56 and max(tel.force_history) == pytest.approx(23.0, abs=1e-3)
    text = "\n".join(render_monitor(tel))
    assert names[3] in text and ", ".join(tel.fault_names) in text


def test_tracker_counts_host_rejects_and_uses_a_surface():
    surface = LineSurface((0.0, 0.6), (0.0, -1.0))
    tracker, _ = _fed(300, corrupt=[("TORQUE_CMD", 30), ("DRIVE_STATUS", 40)], surface=surface,
                      history=10)
    tel = tracker.snapshot(now=0.0)
    assert tel.host_e2e_errors == 2
    assert tel.force_label == "force_normal" and tel.force == pytest.approx(20.0, abs=1e-3)
    assert tel.velocity_label == "velocity_tangential" and tel.velocity == pytest.approx(0.2, abs=1e-4)
    assert len(tracker.history["force"]) == 10                  # the deques are bounded
    assert list(tracker.history["force_desired"])[-1] == pytest.approx(20.0)
    assert tracker.snapshot(now=1000.0 + 0.3 + 5.0).frames_per_s == 0.0   # all too old


def test_state_names_follow_the_dbc():
    renamed = {0: "OFF", 1: "READY", 2: "GO", 3: "BROKEN"}
    tracker, _ = _fed(90, state_names=renamed)
    assert tracker.snapshot().drive_state == "READY"
    assert "READY" in "\n".join(render_monitor(tracker.snapshot()))
