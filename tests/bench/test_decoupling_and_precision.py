"""Closed-loop properties of the core that need a plant: decoupling of force and velocity
(Section 3's claim) and how closely the float32 firmware tracks the double build."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hil.experiments.paper import VARIANTS, run_loopback
from hil.scenario import load_scenario

# Stated bounds (README, "Decoupling"): a 10 N force step moves the tangential velocity by
# less than 0.003 m/s (1.5 % of v), a 0.2 m/s velocity step moves the force by less than
# 0.15 N (1.5 % of the force step).
DV_BOUND = 0.003
DF_BOUND = 0.15


def cross_talk(rec):
    t = rec.t
    w_force_step = (t >= 0.4) & (t < 0.6)
    w_velocity_step = (t >= 1.0) & (t < 1.2)
    dv = np.abs(rec.velocity_tangential[w_force_step] - 0.2).max()
    df = np.abs(rec.force_normal[w_velocity_step] - 20.0).max()
    return dv, df


def undisturbed(scenario, **controller):
    """The full nominal model equal to the plant, curvature known, no friction."""
    return dataclasses.replace(
        scenario, friction=dataclasses.replace(scenario.friction, coefficient=0.0),
        controller=dataclasses.replace(scenario.controller, nominal_model="full",
                                       curvature_compensation=True, **controller))


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


def test_force_and_velocity_are_decoupled_with_the_full_model(scenario):
    rec = run_loopback(undisturbed(scenario, joint_rate_mapping=True), VARIANTS[0])
    dv, df = cross_talk(rec)
    assert dv < DV_BOUND
    assert df < DF_BOUND


def test_holding_the_joint_acceleration_over_a_task_period_couples(scenario):
    """With eq. (9) evaluated only at the task rate, the same velocity step disturbs the
    force by about 1 N: the held joint acceleration is not the held task acceleration the
    dead-beat designs assume. This is why joint_rate_mapping exists."""
    rec = run_loopback(undisturbed(scenario, joint_rate_mapping=False), VARIANTS[0])
    _, df = cross_talk(rec)
    assert df > 5 * DF_BOUND


def test_float32_firmware_tracks_the_double_build(scenario):
    """Same frames in, so any difference is the core's arithmetic: measured 0.002 N,
    2e-5 m/s and 0.1 N m (five wire LSBs of torque) at most over the paper task."""
    f32 = run_loopback(scenario, VARIANTS[0], precision="f32")
    f64 = run_loopback(scenario, VARIANTS[0], precision="f64")
    assert np.abs(f32.force_normal - f64.force_normal).max() < 0.02
    assert np.abs(f32.velocity_tangential - f64.velocity_tangential).max() < 2e-4
    assert np.abs(f32.tau_cmd - f64.tau_cmd).max() < 1.0
    assert not np.array_equal(f32.tau_cmd, f64.tau_cmd)   # two builds really ran
