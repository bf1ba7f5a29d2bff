"""Issue 12, item 3: a START is for now. ARMED + START with no set-point, then silence: the
request expires after start_timeout joint cycles (a parameter) with START_EXPIRED in
DRIVE_STATUS, and a set-point arriving later does not start the drive."""
from __future__ import annotations

from typing import Any

from protocol.parameter_table import load_faults, load_parameters

from .requests import command, cycle as _quiet_cycle, param

START_EXPIRED = next(f.mask for f in load_faults() if f.name == "START_EXPIRED")


def _armed_and_started(h: Any) -> None:
    for _ in range(25):
        _quiet_cycle(h)
    command(h, "ARM")
    assert h.state == h.lib.HDC_DRIVE_ARMED
    command(h, "START")


def _write(h: Any, name: str, value: float) -> int:
    pid = next(p.id for p in load_parameters() if p.name == name)
    return int(param(h, "WRITE", pid, value)["status"])


def test_a_start_without_set_points_expires_and_a_late_set_point_does_not_start(harness):
    lib = harness.lib
    assert _write(harness, "start_timeout", 200) == 0            # OK: a live limit
    _armed_and_started(harness)
    seen = []
    for _ in range(199):                                          # the timeout, less one
        _quiet_cycle(harness)
    assert harness.state == lib.HDC_DRIVE_ARMED                   # still waiting
    _quiet_cycle(harness)                                         # the 200th cycle: expired
    assert harness.state == lib.HDC_DRIVE_FAULT
    while not seen:                                               # the next DRIVE_STATUS
        seen = [r for r in _quiet_cycle(harness) if r.name == "DRIVE_STATUS"]
    assert seen[-1].signals["fault_bits"] & START_EXPIRED        # refused, with its reason
    assert seen[-1].signals["drive_state"] == lib.HDC_DRIVE_FAULT
    for _ in range(30):                                           # the set-points come, late
        t = [r for r in _quiet_cycle(harness, setpoint=True) if r.name == "TORQUE_CMD"][0]
        assert harness.state != lib.HDC_DRIVE_RUNNING
        assert (t.signals["tau1"], t.signals["tau2"]) == (0.0, 0.0)


def test_the_default_timeout_is_the_tables_and_a_start_inside_it_runs(harness):
    lib = harness.lib
    default = int(next(p.default for p in load_parameters() if p.name == "start_timeout"))
    assert 0 < default <= 10_000                                  # seconds, not minutes, at 1 kHz
    assert int(harness.drive.drive.limits.start_timeout) == default
    _armed_and_started(harness)
    for _ in range(default - 20):                                 # waits, but not too long
        _quiet_cycle(harness)
    assert harness.state == lib.HDC_DRIVE_ARMED
    for _ in range(20):
        _quiet_cycle(harness, setpoint=True)
        if harness.state == lib.HDC_DRIVE_RUNNING:
            break
    assert harness.state == lib.HDC_DRIVE_RUNNING


def test_ten_seconds_of_silence_then_a_set_point_does_not_start(harness):
    """The review's case, shortened from ten minutes to ten seconds at 1 kHz (no parameter
    touched: the default must expire well inside that)."""
    lib = harness.lib
    _armed_and_started(harness)
    for _ in range(10_000):
        _quiet_cycle(harness)
    for _ in range(2 * int(harness.drive.drive.cfg.joint_ratio)):
        _quiet_cycle(harness, setpoint=True)
        assert harness.state != lib.HDC_DRIVE_RUNNING
    assert harness.state == lib.HDC_DRIVE_FAULT
    assert harness.drive.drive.fault_bits == START_EXPIRED
