"""The two-rate controller: delay line of the task output, joint-rate q-dot_d, bad input."""
import math

import numpy as np
import pytest

from .conftest import paper_config

Q0 = [1.4877, -1.8965]


def make(fw, delay=10, ratio=10):
    cfg = paper_config(fw)
    cfg.task_delay_ticks = delay
    cfg.joint_ratio = ratio
    fw.lib.hdc_config_derive_gains(cfg)
    ctl = fw.ffi.new("hdc_controller *")
    meas = fw.ffi.new("hdc_measurement *")
    meas.q[0], meas.q[1] = Q0
    meas.force[1] = 10.0
    assert fw.lib.hdc_controller_init(ctl, cfg, meas) == 0
    sp = fw.ffi.new("hdc_setpoint *")
    sp.force[1] = 20.0      # a force step at t = 0
    sp.velocity[0] = 0.0
    return ctl, meas, sp


@pytest.mark.parametrize("delay", [0, 1, 5, 10])
def test_task_output_takes_effect_after_the_configured_delay(fw, delay):
    ctl, meas, sp = make(fw, delay=delay)
    cmd = fw.ffi.new("hdc_command *")
    u0 = []
    for _ in range(25):
        assert fw.lib.hdc_controller_step(ctl, meas, sp, cmd) == 0
        u0.append(ctl.u0[0])
    first = next(i for i, v in enumerate(u0) if v != 0.0)
    # the dead-beat law's first output after a step is a_1, computed at tick 0, used at `delay`
    assert first == delay


def test_task_tick_runs_every_joint_ratio_ticks(fw):
    ctl, meas, sp = make(fw)
    cmd = fw.ffi.new("hdc_command *")
    ticks = []
    for k in range(35):
        fw.lib.hdc_controller_step(ctl, meas, sp, cmd)
        if cmd.flags & fw.lib.HDC_FLAG_TASK_TICK:
            ticks.append(k)
    assert ticks == [0, 10, 20, 30] and ctl.task_ticks == 4


def test_qd_desired_integrates_the_held_acceleration(fw64):
    ctl, meas, sp = make(fw64, delay=0)
    cmd = fw64.ffi.new("hdc_command *")
    fw64.lib.hdc_controller_step(ctl, meas, sp, cmd)
    qdd = [ctl.qdd_desired[0], ctl.qdd_desired[1]]
    for _ in range(9):
        fw64.lib.hdc_controller_step(ctl, meas, sp, cmd)
    assert [ctl.qd_desired[0], ctl.qd_desired[1]] == pytest.approx([10 * 1e-3 * a for a in qdd])


@pytest.mark.parametrize("field", ["q", "qd", "force"])
def test_non_finite_measurement_gives_zero_torque_and_loses_nothing(fw, field):
    ctl, meas, sp = make(fw)
    cmd = fw.ffi.new("hdc_command *")
    for _ in range(13):
        fw.lib.hdc_controller_step(ctl, meas, sp, cmd)
    flags_before = ctl.flags_seen
    before = bytes(fw.ffi.buffer(ctl))
    getattr(meas, field)[1] = math.nan
    assert fw.lib.hdc_controller_step(ctl, meas, sp, cmd) == fw.lib.HDC_E_NOT_FINITE
    assert list(cmd.tau)[:2] == [0.0, 0.0] and cmd.flags & fw.lib.HDC_FLAG_INPUT_REJECTED
    assert ctl.flags_seen & fw.lib.HDC_FLAG_INPUT_REJECTED   # latched for the status frame
    ctl.flags_seen = flags_before
    assert bytes(fw.ffi.buffer(ctl)) == before               # nothing else changed


def test_non_finite_setpoint_is_rejected(fw):
    ctl, meas, sp = make(fw)
    cmd = fw.ffi.new("hdc_command *")
    sp.velocity[0] = math.inf
    assert fw.lib.hdc_controller_step(ctl, meas, sp, cmd) == fw.lib.HDC_E_NOT_FINITE
    assert list(cmd.tau)[:2] == [0.0, 0.0]


def test_torque_is_always_bounded_by_the_saturation(fw):
    """Whatever the task demands, |tau_i| <= tau_max_i."""
    ctl, meas, sp = make(fw)
    sp.force[1] = 300.0
    cmd = fw.ffi.new("hdc_command *")
    rng = np.random.default_rng(1)
    for _ in range(200):
        meas.qd[0], meas.qd[1] = rng.normal(0, 5, 2)
        fw.lib.hdc_controller_step(ctl, meas, sp, cmd)
        assert abs(cmd.tau[0]) <= 500.0 and abs(cmd.tau[1]) <= 500.0
    assert cmd.saturated != 0   # the demand was beyond the actuator, and it said so
