"""Issue 14: random frames against the drive firmware, the safety properties checked after
every frame (tests/properties/safety_monitor.py), at least a million frames per run.

A new seed every run unless HDC_PROPERTY_SEED is set; the seed is printed with the figures and
in every failure, with the command that replays it. HDC_PROPERTY_FRAMES sets the count
(default 1,000,000; `make test-sanitize` runs fewer under ASan).

Stale cyclic frames (a duplicate, replay or late SYNC, JOINTn_MEAS, FORCE_MEAS or
TASK_SETPOINT) go to the streams in STALE_CYCLIC_STREAMS, all of them;
tests/properties/test_stale_cyclic_frames.py shows the two defects they used to find frame by
frame. HDC_PROPERTY_STALE_CYCLIC=SYNC,JOINT1_MEAS,... (or "all", or "" for none) sets them for
one run. Stale request frames (DRIVE_COMMAND, PARAM_REQUEST, TRACE_READ) are always on."""
from __future__ import annotations

import os
import secrets
from typing import Any

import pytest

import drivecore

from .firmware_drive import FirmwareDrive
from .random_run import FRAMES_VARIABLE, SEED_VARIABLE, RunReport, run
from .traffic import CYCLIC, Rates

STALE_CYCLIC_STREAMS: frozenset[str] = frozenset(CYCLIC)
STALE_CYCLIC_VARIABLE = "HDC_PROPERTY_STALE_CYCLIC"


def _stale_streams() -> frozenset[str]:
    given = os.environ.get(STALE_CYCLIC_VARIABLE)
    if given is None:
        return STALE_CYCLIC_STREAMS
    streams = frozenset(CYCLIC) if given == "all" else frozenset(
        n.strip() for n in given.split(",") if n.strip())
    unknown = streams - frozenset(CYCLIC)
    assert not unknown, f"{STALE_CYCLIC_VARIABLE}: not cyclic streams: {sorted(unknown)}"
    return streams

# What a million frames of Traffic's default rates cover at the least (about a third of what
# seeds give): a run that covers less did not test what it claims to.
_COVERAGE_PER_MILLION = {
    "RUNNING torques": 20_000, "torques at tau_max": 20_000, "runs started": 1000,
    "emergency stops": 150, "SYNC timeouts": 1000, "power cycles": 15,
    "corrupt frames": 6000, "noise frames": 15_000, "stale requests": 100,
    "more cautious than the twin": 500,
}


def _coverage(report: RunReport) -> dict[str, int]:
    t = report.tally
    stale_requests = sum(n for kind, n in t.twin_checks.items() if kind.startswith("request"))
    return {
        "RUNNING torques": t.torque_running, "torques at tau_max": t.torque_at_limit,
        "runs started": t.runs_started, "emergency stops": t.stops,
        "SYNC timeouts": t.timeouts, "power cycles": t.power_cycles - 1,
        "corrupt frames": t.twin_checks["corrupt"], "noise frames": t.twin_checks["noise"],
        "stale requests": stale_requests, "more cautious than the twin": t.cautious,
    }


def test_a_million_random_frames_keep_the_safety_properties(
        fw: drivecore.Firmware, paper_cfg: Any, q0: tuple[float, float],
        capsys: pytest.CaptureFixture[str]) -> None:
    seed = int(os.environ.get(SEED_VARIABLE) or secrets.randbits(32))
    frames = int(os.environ.get(FRAMES_VARIABLE) or 1_000_000)
    stale = _stale_streams()
    rates = Rates(stale_cyclic=stale)
    with capsys.disabled():
        print(f"\nrandom frames: seed {seed} ({SEED_VARIABLE}), {frames} frames "
              f"({FRAMES_VARIABLE}), stale cyclic frames on {', '.join(sorted(stale)) or 'none'}"
              f" ({STALE_CYCLIC_VARIABLE})")
    report = run(seed, frames, lambda: FirmwareDrive(fw, paper_cfg), q0, rates)
    with capsys.disabled():
        print(report.summary())
    assert report.frames == frames
    if frames >= 100_000:
        short = {what: (n, _COVERAGE_PER_MILLION[what] * frames // 1_000_000)
                 for what, n in _coverage(report).items()
                 if n < _COVERAGE_PER_MILLION[what] * frames // 1_000_000}
        assert not short, f"seed {seed}: the run covered too little (got, wanted): {short}"
    assert all(report.tally.frames_in_state[s] > 0 for s in range(5)), report.summary()
