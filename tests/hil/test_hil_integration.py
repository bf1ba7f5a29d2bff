"""Integrator order, step bookkeeping and bit-identical determinism."""
from __future__ import annotations

import numpy as np
import pytest

from hil.plant.arm_dynamics import forward_kinematics, gravity_torque, jacobian
from hil.plant.contact_plant import ContactPlant
from hil.scenario import load_scenario
from hil.plant.sensor_imperfections import ImperfectionParams


def _profile(plant: ContactPlant):
    """A fixed torque profile (held 1 ms each) that presses and slides the tip along the circle."""
    s = plant.state
    jac, g = jacobian(plant.arm, s.q), gravity_torque(plant.arm, s.q)
    o = plant.outputs()
    for k in range(200):
        tk = k * 1e-3
        force = (15.0 + 3.0 * np.sin(2 * np.pi * 10 * tk)) * o.normal - (8.0 + 4.0 * np.cos(2 * np.pi * 7 * tk)) * o.tangent
        yield g - jac.T @ force


def _final_tip(dt: float, arm, sensor, circle, start_state) -> tuple[np.ndarray, bool]:
    plant = ContactPlant(arm, sensor, circle, state=start_state, dt=dt)
    always = True
    for tau in list(_profile(plant)):
        plant.step(tau, 1e-3)
        always &= plant.outputs().in_contact
    return plant.outputs().tip_position, always


def test_first_order_convergence_of_the_tip_position(arm, sensor, circle, start_state):
    tips = []
    for dt in (1e-4, 5e-5, 2.5e-5):
        tip, always = _final_tip(dt, arm, sensor, circle, start_state)
        assert always                               # smooth run: sliding contact throughout
        tips.append(tip)
    assert np.linalg.norm(tips[0] - forward_kinematics(arm, start_state.q)) > 0.005   # it really slid
    e1 = np.linalg.norm(tips[0] - tips[1])
    e2 = np.linalg.norm(tips[1] - tips[2])
    assert e2 < 1e-5
    assert 1.7 < e1 / e2 < 2.4, (e1, e2)            # semi-implicit Euler: first order


def _scenario_run(seed_noise: bool) -> dict[str, np.ndarray]:
    scenario = load_scenario()
    imp = ImperfectionParams(encoder_counts_per_rev=4096, velocity_measurement="encoder_difference",
                             force_noise_std=0.1, force_offset=(0.2, -0.1), seed=7) if seed_noise else None
    plant = ContactPlant(scenario.arm, scenario.sensor, scenario.surface,
                         state=ContactPlant.from_scenario(scenario).state, friction=scenario.friction,
                         dt=scenario.simulation.dt, imperfections=imp)
    taus = list(_profile(plant))
    rec: dict[str, list] = {"x": [], "xd": [], "force": [], "lam": [], "q_m": [], "qd_m": [], "f_m": []}
    for tau in taus:
        plant.step(tau, 1e-3)
        s, o, m = plant.state, plant.outputs(), plant.measure()
        rec["x"].append(s.x)
        rec["xd"].append(s.xdot)
        rec["force"].append(o.force)
        rec["lam"].append(o.contact_force)
        rec["q_m"].append(m.q)
        rec["qd_m"].append(m.qdot)
        rec["f_m"].append(m.force)
    return {k: np.array(v) for k, v in rec.items()}


@pytest.mark.parametrize("imperfect", [False, True])
def test_repeated_runs_are_bit_identical(imperfect):
    a, b = _scenario_run(imperfect), _scenario_run(imperfect)
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    if imperfect:
        assert not np.array_equal(a["f_m"], a["force"])     # the imperfections were active


def test_step_duration_must_be_a_multiple_of_dt(plant):
    with pytest.raises(ValueError, match="integer multiple"):
        plant.step((0.0, 0.0), 1.5e-4)
    with pytest.raises(ValueError, match="tau"):
        plant.step((0.0, np.nan), 1e-4)
    with pytest.raises(ValueError, match="tau"):
        plant.step((0.0, 0.0, 1.0), 1e-4)
    plant.step(plant.holding_torque(), 3e-3)
    assert plant.time == pytest.approx(3e-3, abs=1e-15)
    plant.step(plant.holding_torque(), 0.0)                 # a zero duration is a no-op
    assert plant.time == pytest.approx(3e-3, abs=1e-15)


def test_plant_step_size_is_limited(arm, sensor, circle, start_state):
    with pytest.raises(ValueError, match="dt"):
        ContactPlant(arm, sensor, circle, state=start_state, dt=2e-4)


def test_one_long_step_equals_many_short_ones(arm, sensor, circle, start_state):
    a = ContactPlant(arm, sensor, circle, state=start_state)
    b = ContactPlant(arm, sensor, circle, state=start_state)
    tau = a.holding_torque() + np.array([3.0, -2.0])
    a.step(tau, 0.05)
    for _ in range(50):
        b.step(tau, 1e-3)
    assert np.array_equal(a.state.x, b.state.x) and np.array_equal(a.state.xdot, b.state.xdot)


def test_blow_up_is_reported_not_hidden(arm, sensor, circle, start_state):
    for tau in ((1e300, -1e300), (1e6, -1e6)):
        plant = ContactPlant(arm, sensor, circle, state=start_state)
        with pytest.raises(FloatingPointError, match="check the torques"):
            plant.step(tau, 0.1)
        assert np.array_equal(plant.state.x, start_state.x)    # the failed call changed nothing
