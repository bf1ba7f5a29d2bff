"""Contact behaviour: static equilibrium, lift-off and re-contact, Coulomb friction, sticking."""
from __future__ import annotations

import numpy as np
import pytest

from hil.plant.arm_dynamics import gravity_torque, jacobian
from hil.plant.contact_plant import ContactPlant, FrictionParams, initial_state_on_surface
from hil.plant.surface import CircleSurface, LineSurface


def _task_frame(plant: ContactPlant):
    o = plant.outputs()
    return jacobian(plant.arm, o.q), o.normal, o.tangent


def test_initial_condition_is_the_paper_start(plant, start_state):
    o = plant.outputs()
    np.testing.assert_allclose(o.sensor_position, [0.5, 0.3], atol=1e-15)
    np.testing.assert_allclose(o.tip_position, [0.5, 0.299], atol=1e-12)
    assert o.normal_force == pytest.approx(10.0, rel=1e-12)
    assert start_state.q[1] < 0                      # elbow up
    assert np.all(start_state.qdot == 0) and start_state.eta_dot == 0


def test_static_balance_keeps_the_arm_at_rest_reading_10N(plant, start_state):
    jac, n, _ = _task_frame(plant)
    tau = gravity_torque(plant.arm, start_state.q) - jac.T @ (10.0 * n)    # tau = g(q) - J^T F
    np.testing.assert_allclose(plant.holding_torque(), tau, rtol=1e-12)
    for _ in range(500):
        plant.step(tau, 1e-3)
        o = plant.outputs()
        assert o.in_contact
        assert o.normal_force == pytest.approx(10.0, abs=1e-9)
    np.testing.assert_allclose(o.q, start_state.q, atol=1e-12)
    np.testing.assert_allclose(o.qdot, 0.0, atol=1e-12)
    np.testing.assert_allclose(o.force, [0.0, 10.0], atol=1e-9)
    assert o.friction_force == pytest.approx(0.0, abs=1e-9)
    # the surface carries the spring force plus the proof mass's weight
    assert o.contact_force == pytest.approx(10.0 + plant.sensor.mass * plant.arm.gravity, abs=1e-9)
    assert plant.time == pytest.approx(0.5)


def test_holding_torque_is_an_equilibrium_off_the_top(arm, sensor, circle):
    # at 45 deg the proof mass's weight has a tangential component the arm must carry
    point = circle.point_at_angle(np.pi / 4)
    state = initial_state_on_surface(arm, sensor, circle, point, 15.0)
    plant = ContactPlant(arm, sensor, circle, state=state, friction=FrictionParams(0.2))
    tau = plant.holding_torque()
    plant.step(tau, 0.3)
    o = plant.outputs()
    np.testing.assert_allclose(o.q, state.q, atol=1e-11)
    assert o.normal_force == pytest.approx(15.0, abs=1e-8)
    assert abs(o.friction_force) < 1e-8


def test_lift_off_and_recontact(plant, start_state):
    jac, n, _ = _task_frame(plant)
    g = gravity_torque(plant.arm, start_state.q)
    weight_reading = -plant.sensor.mass * plant.arm.gravity * n[1]   # proof mass hanging on its spring
    history = []

    def run(tau, duration):
        for _ in range(int(round(duration / 1e-3))):
            plant.step(tau, 1e-3)
            o = plant.outputs()
            assert np.all(np.isfinite(o.q)) and np.all(np.isfinite(o.force))
            assert o.contact_force >= 0.0
            if not o.in_contact:
                assert o.contact_force == 0.0 and o.friction_force == 0.0 and o.gap > 0.0
            history.append(o)

    run(g + jac.T @ (20.0 * n), 0.03)          # pull away from the surface
    assert not history[-1].in_contact
    run(g, 0.03)                                # coast (gravity compensated): the spring relaxes
    free = history[-1]
    assert not free.in_contact and free.gap > 1e-3
    assert free.normal_force == pytest.approx(weight_reading, abs=0.02)
    run(g - jac.T @ (20.0 * n), 0.15)          # push back: impact and contact again
    contact = [o.in_contact for o in history]
    assert contact[0] and not contact[40] and any(contact[60:])
    first_recontact = 60 + contact[60:].index(True)
    assert history[first_recontact].gap == 0.0 or abs(history[first_recontact].gap) < 1e-12
    run(g - jac.T @ (10.0 * n), 0.5)
    forces = np.array([o.normal_force for o in history])
    assert np.all(np.abs(forces) < 200.0)
    assert sum(1 for a, b in zip(contact, contact[1:]) if a and not b) >= 1   # lost ...
    assert sum(1 for a, b in zip(contact, contact[1:]) if b and not a) >= 1   # ... and regained


def _slide(plant: ContactPlant, push_t: float, push_n: float = 10.0, duration: float = 0.3):
    jac, n, t = _task_frame(plant)
    tau = gravity_torque(plant.arm, plant.state.q) - jac.T @ (push_n * n - push_t * t)
    out = []
    for _ in range(int(round(duration / 1e-4))):
        plant.step(tau, 1e-4)
        out.append(plant.outputs())
    return out


@pytest.mark.parametrize("push", [8.0, -8.0])
def test_friction_opposes_sliding_with_magnitude_gamma_lambda(plant, push):
    gamma, veps = plant.friction.coefficient, plant.friction.v_eps
    sliding = 0
    for o in _slide(plant, push):
        assert o.in_contact
        vt = o.sensor_velocity @ o.tangent
        np.testing.assert_allclose(o.force, o.normal_force * o.normal + o.friction_force * o.tangent)
        if abs(vt) > 2 * veps:
            sliding += 1
            assert np.sign(o.friction_force) == -np.sign(vt)
            assert abs(o.friction_force) == pytest.approx(gamma * o.contact_force, rel=1e-12)
        assert abs(o.friction_force) <= gamma * o.contact_force * (1 + 1e-12)
    assert sliding > 2000


def test_sticking_under_a_small_tangential_load_does_not_jitter(plant):
    gamma, veps = plant.friction.coefficient, plant.friction.v_eps
    trace = _slide(plant, 1.0, duration=0.5)       # 1 N < gamma * lambda ~ 2 N
    ft = np.array([o.friction_force for o in trace])
    vt = np.array([o.sensor_velocity @ o.tangent for o in trace])
    assert np.all(np.abs(vt) < veps)                # never breaks away
    assert np.all(ft < 0)                           # one sign: no chattering
    settled = ft[len(ft) // 2:]
    assert np.max(np.abs(np.diff(settled))) < 1e-3  # smooth, no step-to-step jitter
    # carries the 1 N push (+-0.2 N: the lightly damped arm-on-spring mode rings after the step)
    assert np.mean(settled) == pytest.approx(-1.0, abs=0.2)
    # regularised-Coulomb creep, v_eps * F / (gamma lambda) ~ 0.5 mm/s: slow, steady, one direction
    assert np.all(vt[len(vt) // 2:] > 0) and np.all(vt < 0.8 * veps)
    assert np.all(np.abs(settled) < gamma * np.array([o.contact_force for o in trace[len(ft) // 2:]]))


def test_flat_surface_contact_and_friction(arm, sensor):
    line = LineSurface((0.0, 0.2), (0.0, 1.0))     # horizontal table at y = 0.2, arm above
    state = initial_state_on_surface(arm, sensor, line, (0.6, 0.2), 12.0)
    plant = ContactPlant(arm, sensor, line, state=state)
    trace = _slide(plant, 6.0, push_n=12.0, duration=0.2)
    assert all(o.in_contact for o in trace)
    assert all(abs(o.sensor_position[1] - 0.2) < 1e-12 for o in trace)
    assert trace[-1].sensor_velocity @ trace[-1].tangent > 0.01
    assert trace[-1].friction_force == pytest.approx(-0.2 * trace[-1].contact_force, rel=1e-12)


def test_inside_circle_contact_pushes_outwards(arm, sensor):
    bowl = CircleSurface((0.5, 0.2), 0.5, "inside")
    state = initial_state_on_surface(arm, sensor, bowl, (0.5, -0.3), 10.0)
    plant = ContactPlant(arm, sensor, bowl, state=state)
    plant.step(plant.holding_torque(), 0.1)
    o = plant.outputs()
    np.testing.assert_allclose(o.normal, [0.0, 1.0], atol=1e-12)
    assert o.in_contact and o.normal_force == pytest.approx(10.0, abs=1e-8)
    np.testing.assert_allclose(o.q, state.q, atol=1e-11)
