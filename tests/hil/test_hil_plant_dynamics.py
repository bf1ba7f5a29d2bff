"""The 3-DOF plant equations (arm + sensor proof mass) against an independent Lagrangian."""
from __future__ import annotations

import numpy as np
import pytest

from hil.plant.arm_dynamics import ArmParams, forward_kinematics, gravity_torque, jacobian
from hil.plant.contact_plant import (
    ContactPlant,
    FrictionParams,
    PlantState,
    SensorParams,
    plant_dynamics,
    sensor_kinematics,
    total_energy,
)
from hil.plant.surface import CircleSurface, LineSurface

from ._hil_reference import lagrange, plant_kinetic, plant_potential, sensor_point

SURFACES = [
    CircleSurface((0.5, 0.0), 0.3, "outside"),
    CircleSurface((0.3, 0.2), 2.0, "inside"),
    LineSurface((0.0, -0.2), (0.3, 1.0)),
]
ARM = ArmParams(payload_mass=2.0, joint_viscous=(0.7, 0.3))
SENSOR = SensorParams(mass=0.05, stiffness=1e4, damping=22.13)


def _states(rng, n=6):
    for _ in range(n):
        q = np.array([rng.uniform(0.2, 1.4), rng.uniform(-2.2, -0.4)])
        yield (np.array([q[0], q[1], rng.uniform(-0.02, 0.02)]),
               np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.5, 0.5)]))


@pytest.mark.parametrize("surface", SURFACES)
def test_mass_matrix_and_forces_match_numerical_lagrangian(surface, rng):
    tau = np.array([12.0, -7.0])
    for x, xd in _states(rng):
        m_ref, h_ref = lagrange(lambda a, b: plant_kinetic(ARM, SENSOR, surface, a, b),
                                lambda a: plant_potential(ARM, SENSOR, surface, a), x, xd)
        m, f = plant_dynamics(ARM, SENSOR, surface, x, xd, tau)
        np.testing.assert_allclose(m, m_ref, rtol=1e-10, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0
        q_nc = np.array([tau[0] - 0.7 * xd[0], tau[1] - 0.3 * xd[1], -SENSOR.damping * xd[2]])
        np.testing.assert_allclose(f, q_nc - h_ref, rtol=1e-7, atol=1e-7 * np.abs(h_ref).max())


@pytest.mark.parametrize("surface", SURFACES)
def test_sensor_kinematics_match_finite_differences(surface, rng):
    h = 1e-4
    for x, xd in _states(rng):
        ps, js, a_sv = sensor_kinematics(ARM, surface, x, xd)
        np.testing.assert_allclose(ps, sensor_point(ARM, surface, x), atol=1e-14)
        fd_j = np.column_stack([(sensor_point(ARM, surface, x + 1e-6 * e) - sensor_point(ARM, surface, x - 1e-6 * e))
                                / 2e-6 for e in np.eye(3)])
        np.testing.assert_allclose(js, fd_j, atol=1e-8)
        fd_a = (sensor_point(ARM, surface, x + h * xd) - 2 * ps + sensor_point(ARM, surface, x - h * xd)) / h**2
        np.testing.assert_allclose(a_sv, fd_a, atol=1e-5 * (1 + np.abs(fd_a).max()))


def test_free_substep_is_semi_implicit_euler_of_the_model(rng):
    # far from the surface: v+ = v + dt M^-1 f, x+ = x + dt v+ exactly (up to rounding)
    surface = LineSurface((0.0, -3.0), (0.0, 1.0))
    x, xd = next(_states(rng))
    state = PlantState(0.0, x[:2], xd[:2], x[2], xd[2])
    plant = ContactPlant(ARM, SENSOR, surface, state=state, dt=1e-4)
    tau = np.array([5.0, -2.0])
    plant.step(tau, 1e-4)
    m, f = plant_dynamics(ARM, SENSOR, surface, x, xd, tau)
    v1 = xd + 1e-4 * np.linalg.solve(m, f)
    s = plant.state
    np.testing.assert_allclose(s.xdot, v1, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(s.x, x + 1e-4 * v1, rtol=1e-14, atol=1e-15)
    assert not plant.outputs().in_contact


def test_energy_function_is_kinetic_plus_potential(rng):
    surface = SURFACES[0]
    x, xd = next(_states(rng))
    ref = plant_kinetic(ARM, SENSOR, surface, x, xd) + plant_potential(ARM, SENSOR, surface, x)
    assert total_energy(ARM, SENSOR, surface, x, xd) == pytest.approx(ref, rel=1e-12)


def test_outputs_are_consistent_with_the_kinematics(start_state, circle, arm, sensor):
    plant = ContactPlant(arm, sensor, circle, state=start_state, friction=FrictionParams())
    o = plant.outputs()
    np.testing.assert_allclose(o.tip_position, forward_kinematics(arm, start_state.q))
    np.testing.assert_allclose(o.sensor_position, [0.5, 0.3], atol=1e-15)
    assert o.gap == pytest.approx(0.0, abs=1e-15) and o.in_contact
    assert o.normal_force == pytest.approx(10.0, rel=1e-12)
    np.testing.assert_allclose(o.force, [0.0, 10.0], atol=1e-12)


@pytest.mark.parametrize("push_t", [8.0, 0.5])       # sliding branch and linear (stick) branch
def test_contact_substep_solves_the_impulse_problem(arm, sensor, circle, start_state, push_t):
    """One contact substep against a generic numpy solve: v+ = v* + M^-1 (G^T P + W^T P_t) with
    G v+ = 0 and P_t = -gamma P sat(W v+ / v_eps), G = n^T J_s, W = t^T J_s."""
    plant = ContactPlant(arm, sensor, circle, state=start_state, friction=FrictionParams(0.2, 1e-3))
    o = plant.outputs()
    tau = gravity_torque(arm, o.q) - jacobian(arm, o.q).T @ (10.0 * o.normal - push_t * o.tangent)
    plant.step(tau, 0.02)                                   # get moving
    s0 = plant.state
    dt = plant.dt
    plant.step(tau, dt)
    s1, o1 = plant.state, plant.outputs()
    assert o1.in_contact
    m, f = plant_dynamics(arm, sensor, circle, s0.x, s0.xdot, tau)
    ps, js, _ = sensor_kinematics(arm, circle, s0.x, s0.xdot)
    n, t = circle.normal(forward_kinematics(arm, s0.q)), circle.tangent(forward_kinematics(arm, s0.q))
    g_row, w_row = n @ js, t @ js
    v_free = s0.xdot + dt * np.linalg.solve(m, f)
    p_n, p_t = o1.contact_force * dt, o1.friction_force * dt
    expected = v_free + np.linalg.solve(m, g_row * p_n + w_row * p_t)
    np.testing.assert_allclose(s1.xdot, expected, rtol=1e-9, atol=1e-12)
    assert g_row @ s1.xdot == pytest.approx(-max(circle.gap(ps), 0.0) / dt, abs=1e-12)
    vt = w_row @ s1.xdot
    sat = max(-1.0, min(1.0, vt / 1e-3))
    assert p_t == pytest.approx(-0.2 * p_n * sat, rel=1e-9, abs=1e-15)
    assert (abs(vt) > 1e-3) == (push_t == 8.0)
