"""2R arm kinematics and dynamics against finite differences and an independent Lagrangian."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.plant.arm_dynamics import (
    ArmParams,
    elbow_position,
    forward_dynamics,
    forward_kinematics,
    gravity_torque,
    inertia_matrix,
    inverse_kinematics,
    jacobian,
    jacobian_dot_qdot,
    kinetic_energy,
    nonlinear_terms,
    potential_energy,
    velocity_terms,
)

from ._hil_reference import arm_kinetic, arm_potential, lagrange

ARMS = [
    ArmParams(),
    ArmParams(payload_mass=2.0),
    ArmParams(l1=0.7, l2=0.4, m1=9.0, m2=4.0, payload_mass=1.5, com1=0.2, com2=0.3, inertia1=0.5,
              inertia2=0.07),
]


def _states(rng, n=8):
    for _ in range(n):
        yield rng.uniform(-math.pi, math.pi, 2), rng.uniform(-3.0, 3.0, 2)


@pytest.mark.parametrize("arm", ARMS)
def test_inertia_matrix_symmetric_positive_definite(arm, rng):
    for q, _ in _states(rng, 50):
        b = inertia_matrix(arm, q)
        assert np.array_equal(b, b.T)
        assert np.linalg.eigvalsh(b).min() > 1e-3


@pytest.mark.parametrize("arm", ARMS)
def test_jacobian_matches_finite_differences(arm, rng):
    h = 1e-6
    for q, _ in _states(rng):
        fd = np.column_stack([(forward_kinematics(arm, q + h * e) - forward_kinematics(arm, q - h * e)) / (2 * h)
                              for e in np.eye(2)])
        np.testing.assert_allclose(jacobian(arm, q), fd, atol=1e-9)


@pytest.mark.parametrize("arm", ARMS)
def test_jdot_qdot_matches_second_difference(arm, rng):
    # along q(t) = q + t qd (qdd = 0) the tip acceleration is Jdot qd
    h = 1e-4
    for q, qd in _states(rng):
        fd = (forward_kinematics(arm, q + h * qd) - 2 * forward_kinematics(arm, q)
              + forward_kinematics(arm, q - h * qd)) / h**2
        np.testing.assert_allclose(jacobian_dot_qdot(arm, q, qd), fd, atol=1e-5 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("arm", ARMS)
def test_dynamics_match_numerical_lagrangian(arm, rng):
    for q, qd in _states(rng):
        m_ref, h_ref = lagrange(lambda x, v: arm_kinetic(arm, x, v), lambda x: arm_potential(arm, x), q, qd)
        np.testing.assert_allclose(inertia_matrix(arm, q), m_ref, rtol=1e-12, atol=1e-12)
        n = nonlinear_terms(arm, q, qd)
        np.testing.assert_allclose(n, h_ref, rtol=1e-7, atol=1e-7 * np.abs(h_ref).max())
        # the split into velocity and gravity terms is right too
        _, g_ref = lagrange(lambda x, v: arm_kinetic(arm, x, v), lambda x: arm_potential(arm, x), q, 0 * qd)
        np.testing.assert_allclose(gravity_torque(arm, q), g_ref, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(velocity_terms(arm, q, qd), h_ref - g_ref, atol=1e-6 * (1 + np.abs(h_ref).max()))
        assert kinetic_energy(arm, q, qd) == pytest.approx(arm_kinetic(arm, q, qd), rel=1e-12)
        assert potential_energy(arm, q) == pytest.approx(arm_potential(arm, q), rel=1e-12, abs=1e-12)


def test_forward_dynamics_solves_the_model(rng):
    arm = ArmParams(joint_viscous=(0.5, 0.2))
    q, qd = rng.normal(size=2), rng.normal(size=2)
    tau, f = np.array([3.0, -1.0]), np.array([2.0, 5.0])
    qdd = forward_dynamics(arm, q, qd, tau, f)
    lhs = inertia_matrix(arm, q) @ qdd + nonlinear_terms(arm, q, qd)
    np.testing.assert_allclose(lhs, tau + jacobian(arm, q).T @ f - np.array([0.5, 0.2]) * qd, atol=1e-12)


@pytest.mark.parametrize("arm", ARMS)
def test_inverse_kinematics_round_trip_and_elbow_side(arm, rng):
    reach = arm.l1 + arm.l2
    for _ in range(50):
        r = rng.uniform(abs(arm.l1 - arm.l2) + 0.05, reach - 0.05)
        ang = rng.uniform(-math.pi, math.pi)
        p = r * np.array([math.cos(ang), math.sin(ang)])
        for elbow in ("up", "down"):
            q = inverse_kinematics(arm, p, elbow)
            np.testing.assert_allclose(forward_kinematics(arm, q), p, atol=1e-12)
            e = elbow_position(arm, q)
            cross = p[0] * e[1] - p[1] * e[0]      # > 0: elbow counter-clockwise of base->tip
            assert (cross > 0) == (elbow == "up")
            assert (q[1] < 0) == (elbow == "up")


def test_elbow_up_is_above_the_line_for_the_paper_start():
    arm = ArmParams()
    q = inverse_kinematics(arm, (0.5, 0.299), "up")
    e = elbow_position(arm, q)
    assert e[1] > 0.299 / 0.5 * e[0]


def test_inverse_kinematics_out_of_reach_is_explained():
    with pytest.raises(ValueError, match="out of reach"):
        inverse_kinematics(ArmParams(), (1.2, 0.0))


def test_invalid_parameters_are_refused():
    with pytest.raises(ValueError, match="m1"):
        ArmParams(m1=0.0)
    with pytest.raises(ValueError, match="joint_viscous"):
        ArmParams(joint_viscous=(0.1, -1.0))
