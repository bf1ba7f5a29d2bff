"""Issue 13: every joint_ratio the drive accepts starts and completes on the bench (the pre-roll
budget is in task cycles), and every other one is refused, naming what is accepted, before a
frame is sent.

What the drive accepts is hdc_params_validate's rule: its parameter table's range (1-100,
protocol/parameters.toml) and a divisor of the SYNC cycle wrap (60000). The core alone
(hdc_config_validate) would take up to 1000, but hdc_drive_init refuses more than 100, so
the firmware's maximum on the bench, as on a board, is the table's."""
from __future__ import annotations

import dataclasses
import math
import tomllib
from typing import Any

import can
import numpy as np
import pytest

import drivecore
from hil.bench.firmware_config import BenchConfigError, firmware_config
from hil.bench.lockstep import RUNNING, Bench, BenchError
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.plant.contact_plant import MAX_DT
from hil.scenario import (DEFAULT_SCENARIO, ScenarioError, drive_joint_ratios, load_scenario,
                          parse_scenario)

MAX_RATIO = drive_joint_ratios()[-1]


@pytest.fixture(scope="module")
def fw32() -> drivecore.Firmware:
    return drivecore.load("f32")


def test_the_accepted_ratios_are_the_firmwares(fw32):
    """The bench's rule (hil.scenario.drive_joint_ratios) against the drive's own verdict on
    every ratio the 16-bit field and the core could take."""
    lib, ffi = fw32.lib, fw32.ffi
    cfg = firmware_config(fw32, load_scenario(), VARIANTS[0])
    limits = ffi.new("hdc_drive_limits *")
    accepted = set(drive_joint_ratios())
    assert accepted and 100 in accepted and 7 not in accepted
    for ratio in range(1, 1101):
        cfg.joint_ratio = ratio
        cfg.task_delay_ticks = 0                 # valid for every ratio
        lib.hdc_config_derive_gains(cfg)
        lib.hdc_drive_default_limits(cfg, limits)
        st = lib.hdc_params_validate(cfg, limits)
        assert st in (lib.HDC_OK, lib.HDC_E_JOINT_RATIO), (ratio, st)
        assert (st == lib.HDC_OK) == (ratio in accepted), ratio


def _short_task(ratio: int) -> dict[str, Any]:
    """The paper scenario at `ratio`, 0.3 s long with the force step at 0.15 s. The joint
    period Ts/ratio must be a whole number of plant steps of at most 1e-4 s (the scenario
    checks it): at Ts = 10 ms, ratio 100 is exactly 1e-4 s; other ratios get the largest plant
    step that divides their joint period."""
    doc = tomllib.loads(DEFAULT_SCENARIO.read_text())
    doc["controller"]["joint_ratio"] = ratio
    tj = doc["controller"]["ts"] / ratio
    doc.setdefault("simulation", {})["dt"] = tj / math.ceil(tj / MAX_DT - 1e-9)
    doc["task"].update(duration=0.3, force_desired_steps=[[0.0, 10.0], [0.15, 20.0]],
                       velocity_desired_steps=[[0.0, 0.2]])
    return doc


@pytest.mark.parametrize("ratio", sorted({100, MAX_RATIO}))
def test_a_bench_run_at_a_high_ratio_starts_and_completes(ratio):
    sc = parse_scenario(_short_task(ratio))
    rec = run_loopback(sc, VARIANTS[0])
    m = run_metrics(rec)
    assert m["stop_reason"] == "completed"
    n = round(sc.task.duration / sc.controller.joint_period)
    assert len(rec.t) == n and np.all(rec.drive_state == RUNNING)
    assert m["contact_lost_s"] == 0
    # the task really ran at that ratio: the force step is followed (task cycles every
    # `ratio` joint cycles) and the force is held at 20 N at the end
    idx = np.arange(0, n, ratio)
    f = rec.force_normal[idx]
    t = rec.t[idx]
    assert np.all(np.abs(f[t >= 0.25] - 20.0) < 1.0), f[t >= 0.25]


class RecordingBus(can.BusABC):
    """A bus that keeps what is sent and never answers."""

    def __init__(self) -> None:
        self.sent: list[can.Message] = []
        super().__init__(channel="recording")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.sent.append(msg)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return None, False


@pytest.mark.parametrize("ratio", [0, 7, 101, 120, 1000, 70000])
def test_a_ratio_the_drive_refuses_is_refused_before_any_frame(ratio):
    sc = load_scenario()
    built = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller,
                                                                   joint_ratio=ratio))
    bus = RecordingBus()
    try:
        with pytest.raises(BenchError, match=rf"joint_ratio = {ratio} is refused by the drive: "
                                             rf"it accepts 1 <= joint_ratio <= {MAX_RATIO}"):
            Bench(built, bus).run()
        assert bus.sent == []
    finally:
        bus.shutdown()
    # a scenario file says it at load time, naming the section
    doc = tomllib.loads(DEFAULT_SCENARIO.read_text())
    doc["controller"]["joint_ratio"] = ratio
    with pytest.raises(ScenarioError, match=r"\[controller\] joint_ratio"):
        parse_scenario(doc)


def test_a_ratio_past_the_firmwares_field_is_a_config_error_not_an_overflow(fw32):
    sc = load_scenario()
    built = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller,
                                                                   joint_ratio=70000))
    with pytest.raises(BenchConfigError, match=f"1 <= joint_ratio <= {MAX_RATIO}"):
        firmware_config(fw32, built, VARIANTS[0])


def test_the_preroll_budget_counts_task_cycles():
    """A drive that never starts is given up on after the same number of task cycles at any
    ratio (at ratio 100 the old 200 joint cycles ended the pre-roll at the enable)."""
    from hil.bench.lockstep import BenchTiming
    for ratio in (10, 100):
        sc = parse_scenario(_short_task(ratio))
        bus = RecordingBus()
        try:
            with pytest.raises(BenchError, match=r"within 3 task cycles"):
                Bench(sc, bus, timing=BenchTiming(reply_timeout_s=0.0,
                                                  max_preroll_task_cycles=3)).run()
            syncs = [m for m in bus.sent if m.arbitration_id == 0x080]
            assert len(syncs) == 3 * ratio
        finally:
            bus.shutdown()
