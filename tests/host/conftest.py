"""Fixtures of the host tool tests: a synthetic run with known answers, encoded frame by frame
with protocol.codec and written by python-can's own loggers, and a short real bench run.

The synthetic run (cycle k = 0 .. 599, 1 ms each, task cycles every 10th) has, in task
samples i = k / 10:
  f_d 10 N until i = 20, then 20 N; the measured force (fy = -F, fx = 0: normal (0, -1))
  10 ... 10 at i = 20, then 15, 23, 21.5, 20.5, 20 ... -> overshoot 30 %, settles in 4 samples;
  v_d 0.2 m/s until k = 400, then 0.3; the tip speed 0.2, then 0.33 for k 410..419, then 0.3
  -> overshoot 30 %, settles in 2 samples;
  tau1 = 123.46 N m at k = 300 only, tau2 = -77.7 N m at k = 450 only;
  drive state value 0 for k < 50, 1 for k < 100, 2 for k < 500, then 3, with fault bits 0x2
  from k = 500 and 0x22 from k = 550; e2e_errors 3 and deadline_misses 2 from k = 300;
  joint_tick_time 12.3 us except 15.5 us at k = 300.
"""
from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import can
import pytest

from protocol.codec import Protocol

TJ = 1e-3
RATIO = 10
N_CYCLES = 600
T_ABS0 = 1000.0          # absolute timestamp of cycle 0 (the logs keep it or make it relative)
SLOT = 20e-6             # frame j of a cycle is stamped k TJ + j SLOT
ORDER = ("FORCE_MEAS", "TASK_SETPOINT", "JOINT1_MEAS", "JOINT2_MEAS", "SYNC", "TORQUE_CMD",
         "DRIVE_STATUS")
Q = (math.pi / 2, -math.pi / 2)   # tip at (0.5, 0.5); dq = (-2 v, 2 v) moves it along +x at v


def force_at(i: int) -> float:
    return {21: 15.0, 22: 23.0, 23: 21.5, 24: 20.5}.get(i, 10.0 if i <= 20 else 20.0)


def speed_at(k: int) -> float:
    return 0.2 if k < 410 else (0.33 if k < 420 else 0.3)


def state_at(k: int) -> int:
    return 0 if k < 50 else 1 if k < 100 else 2 if k < 500 else 3


def faults_at(k: int) -> int:
    return 0 if k < 500 else 0x2 if k < 550 else 0x22


def signals(name: str, k: int) -> dict[str, float]:
    i = k // RATIO
    if name == "FORCE_MEAS":
        return {"fx": 0.0, "fy": -force_at(i)}
    if name == "TASK_SETPOINT":
        return {"force_axes": 2, "f_d": 10.0 if i < 20 else 20.0,
                "v_d": 0.2 if k < 400 else 0.3}
    if name == "JOINT1_MEAS":
        return {"position": Q[0], "velocity": -2.0 * speed_at(k)}
    if name == "JOINT2_MEAS":
        return {"position": Q[1], "velocity": 2.0 * speed_at(k)}
    if name == "SYNC":
        return {"cycle": k}
    if name == "TORQUE_CMD":
        return {"drive_state": state_at(k), "cycle": k, "tau1": 123.46 if k == 300 else 0.0,
                "tau2": -77.7 if k == 450 else 0.0}
    if name == "DRIVE_STATUS":
        late = k >= 300
        return {"drive_state": state_at(k), "fault_bits": faults_at(k),
                "e2e_errors": 3 if late else 0, "deadline_misses": 2 if late else 0,
                "joint_tick_time": 15.5 if k == 300 else 12.3}
    raise KeyError(name)


@dataclass
class Synthetic:
    messages: list[can.Message]
    written: dict[str, int]       # frames written per message name


def synthetic_frames(n_cycles: int = N_CYCLES, *, corrupt: Iterable[tuple[str, int]] = (),
                     protocol: Protocol | None = None) -> Synthetic:
    """The synthetic run's frames; (name, k) in `corrupt` get their CRC byte inverted."""
    proto = protocol or Protocol()
    bad = set(corrupt)
    out: list[can.Message] = []
    written: dict[str, int] = {}
    for k in range(n_cycles):
        task = k % RATIO == 0
        for j, name in enumerate(ORDER, start=1):
            if name in ("FORCE_MEAS", "TASK_SETPOINT", "DRIVE_STATUS") and not task:
                continue
            msg = proto.encode(name, signals(name, k))
            data = bytearray(msg.data)
            if (name, k) in bad:
                data[0] ^= 0xFF
            out.append(can.Message(timestamp=T_ABS0 + k * TJ + j * SLOT,
                                   arbitration_id=msg.arbitration_id, is_extended_id=False,
                                   dlc=msg.dlc, data=bytes(data), channel=0,
                                   is_rx=name in ("TORQUE_CMD", "DRIVE_STATUS")))
            written[name] = written.get(name, 0) + 1
    return Synthetic(out, written)


def write_log(path: Path, messages: Iterable[can.Message]) -> Path:
    """Write frames with python-can's logger for the path's suffix."""
    with can.Logger(str(path)) as logger:
        for m in messages:
            logger.on_message_received(m)
    return path


def t_rel(k: int, name: str) -> float:
    """Log time (since the first frame, FORCE_MEAS of cycle 0) of `name` in cycle k."""
    return k * TJ + (ORDER.index(name) + 1) * SLOT - SLOT


@pytest.fixture(scope="session")
def synthetic() -> Synthetic:
    return synthetic_frames()


@pytest.fixture(scope="session", params=[".asc", ".blf"])
def synthetic_log(request: pytest.FixtureRequest, synthetic: Synthetic,
                  tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("logs") / f"synthetic{request.param}"
    return write_log(path, synthetic.messages)


@dataclass
class BenchRun:
    scenario: object
    record: object
    log_path: Path


@pytest.fixture(scope="session")
def bench_run(tmp_path_factory: pytest.TempPathFactory) -> BenchRun:
    """A 0.6 s run of the paper scenario (force step at 0.2 s, speed step at 0.4 s) with the
    firmware in-process on the loopback bench (about half a second), saved as candump .log."""
    from hil.experiments.paper import VARIANTS, run_loopback
    from hil.experiments.records import save_bus_log
    from hil.scenario import DEFAULT_SCENARIO, parse_scenario

    doc = tomllib.loads(DEFAULT_SCENARIO.read_text())
    doc["task"]["duration"] = 0.6
    doc["task"]["force_desired_steps"] = [[0.0, 10.0], [0.2, 20.0]]
    doc["task"]["velocity_desired_steps"] = [[0.0, 0.2], [0.4, 0.3]]
    scenario = parse_scenario(doc, "paper-short")
    rec = run_loopback(scenario, VARIANTS[0])
    assert rec.stop_reason == "completed", rec.stop_reason
    path = tmp_path_factory.mktemp("bench") / "bench.log"
    save_bus_log(rec, path)
    return BenchRun(scenario, rec, path)
