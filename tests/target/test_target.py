"""The HIL tests a drive must pass, whichever it is (--target loopback | vcan | can)."""
from __future__ import annotations

import math

import pytest

from host.bus_log import decode_messages, on_drive_clock
from host.drive_client import DriveError, ParamRefused
from protocol.parameter_table import f32
from host.parameters import all_params
from host.run_summary import summarize
from host.task_runner import TaskRunner

from .conftest import SCENARIO, Target


def _inside(p) -> float:
    """A value inside the range that differs from the default, of the right type."""
    if p.type in ("bool", "enum"):
        return p.max if p.default != p.max else p.min
    mid = f32(p.min + 0.37 * (p.max - p.min))
    return float(math.floor(mid)) if p.is_integer else mid


@pytest.mark.parametrize("p", [p for p in all_params() if not p.read_only], ids=lambda p: p.name)
def test_every_parameter_has_a_get_set_path_with_range_checks_on_both_ends(target: Target, p
                                                                            ) -> None:
    c = target.client
    c.wait_state("IDLE", 5 * target.slow)
    before = c.read(p)
    assert p.min <= before <= p.max
    # out of range: the host refuses before sending ...
    with pytest.raises(ParamRefused, match="out of range"):
        c.write(p, p.max + max(1.0, abs(p.max)))
    # ... and the drive refuses on its own (a host that skips the check)
    rx = c._request("WRITE", p.id, f32(p.max + max(1.0, abs(p.max))))
    assert rx.signals["status"] == 3, "OUT_OF_RANGE"
    if p.is_integer and p.type != "bool":
        rx = c._request("WRITE", p.id, p.min + 0.5)
        assert rx.signals["status"] in (3, 7), "a fraction for an integer is refused"
    assert c.read(p) == before, "a refused write changes nothing"
    # in range: taken, read back, or refused as a whole configuration with its reason
    value = _inside(p)
    try:
        assert c.write(p, value) == value
        assert c.read(p) == value
    except ParamRefused as e:
        assert e.status == "INVALID_CONFIG", e
        assert c.read(p) == before
    c.write(p, before)
    assert c.read(p) == before


def test_paper_task_meets_the_dead_beat_figures(target: Target) -> None:
    c = target.client
    runner = TaskRunner(c, SCENARIO)
    runner.configure(gains=True)
    run = runner.run()
    assert run.completed, run.stop_reason
    # on the drive's clock: the loopback and vcan benches run in a paused world, where the
    # recorded wall-clock times only say how this machine scheduled the threads
    messages = run.messages if target.name == "can" else on_drive_clock(
        run.messages, runner.scenario.controller.joint_period)
    s = summarize(decode_messages(messages), surface=runner.scenario.surface)
    force_step, velocity_step = s.segments[1], s.segments[2]
    assert force_step.force_settle_samples == 3, "the force loop is dead-beat in 3 samples"
    assert velocity_step.velocity_settle_samples == 2, "the velocity loop in 2"
    assert s.host_e2e_total == 0 and not s.faults_seen, s.host_e2e_rejects


def test_locked_parameters_refused_while_armed_and_estop_latches_zero_torque(target: Target
                                                                             ) -> None:
    from host.parameters import by_name
    c = target.client
    c.wait_state("IDLE", 5 * target.slow)
    c.command("ARM")
    c.wait_state("ARMED", 5 * target.slow)
    with pytest.raises(ParamRefused, match="locked while armed"):
        c.write(by_name("joint_ratio"), 5.0)
    assert c.write(by_name("rho1"), 90.0) == 90.0      # live
    with pytest.raises(ParamRefused, match="disarm first"):
        c.save()
    c.estop()
    assert c.wait_state("ESTOP", 5 * target.slow) == "ESTOP"
    c.wait_status(5 * target.slow)
    assert c.last_torque is not None and c.last_torque["tau1"] == 0.0
    with pytest.raises(DriveError):
        c.command("ARM")
        c.wait_state("ARMED", 1.0)       # latched: no arming out of ESTOP
    c.command("CLEAR_FAULT")
    assert c.wait_state("IDLE", 5 * target.slow) == "IDLE"
    c.write(by_name("rho1"), 100.0)
