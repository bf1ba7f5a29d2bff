"""Energy conservation of the conservative plant (no friction, no dampers).

Tolerance: the integrator is semi-implicit Euler (first order), whose energy error is O(dt) and
bounded; we require max |E(t) - E(0)| over 1 s below 2e-3 of the largest kinetic energy at
dt = 1e-4, *and* that it halves (ratio 1.7..2.3) when dt halves -- a modelling error (a wrong
Coriolis, gravity, curvature or spring term) gives an energy drift that does not vanish with dt.
"""
from __future__ import annotations

import numpy as np
import pytest

from hil.plant.arm_dynamics import ArmParams, jacobian
from hil.plant.contact_plant import (
    ContactPlant,
    FrictionParams,
    PlantState,
    SensorParams,
    initial_state_on_surface,
    plant_dynamics,
)
from hil.plant.surface import CircleSurface

NO_FRICTION = FrictionParams(coefficient=0.0)
UNDAMPED_SENSOR = SensorParams(mass=0.025, stiffness=1e4, damping=0.0)


def _energy_run(plant: ContactPlant, tau: np.ndarray, duration: float = 1.0):
    """Max |E + W - E0 - W0| (W = -tau.q, the constant torques' potential), max kinetic energy,
    and whether the contact stayed active at every millisecond."""
    s = plant.state
    e0 = plant.energy() - tau @ s.q
    worst, kmax, always_in_contact = 0.0, 0.0, True
    for _ in range(int(round(duration / 1e-3))):
        plant.step(tau, 1e-3)
        s = plant.state
        worst = max(worst, abs(plant.energy() - tau @ s.q - e0))
        m, _ = plant_dynamics(plant.arm, plant.sensor, plant.surface, s.x, s.xdot)
        kmax = max(kmax, 0.5 * s.xdot @ m @ s.xdot)
        always_in_contact &= plant.outputs().in_contact
    return worst, kmax, always_in_contact


def test_free_swing_under_gravity_conserves_energy():
    arm = ArmParams(payload_mass=2.0)
    # a circle far away: the sensor guide follows its (curved) normal field but never touches
    surface = CircleSurface((0.0, -3.0), 0.5, "outside")
    state = PlantState(0.0, (0.3, 0.5), (0.0, 0.0), 0.002, 0.0)   # spring pre-stretched: it rings
    errors = []
    for dt in (1e-4, 5e-5):
        plant = ContactPlant(arm, UNDAMPED_SENSOR, surface, state=state, friction=NO_FRICTION, dt=dt)
        worst, kmax, in_contact = _energy_run(plant, np.zeros(2))
        assert kmax > 50.0                  # the arm really swings
        assert worst < 2e-3 * kmax, (dt, worst, kmax)
        errors.append(worst)
    assert 1.7 < errors[0] / errors[1] < 2.3, errors


@pytest.mark.parametrize("side, centre, radius, point",
                         [("outside", (0.5, 0.0), 0.3, (0.5, -0.3)),   # under the paper's circle
                          ("inside", (0.5, 0.2), 0.5, (0.5, -0.3))])   # in a bowl
def test_frictionless_sliding_contact_conserves_energy(side, centre, radius, point):
    arm = ArmParams()
    surface = CircleSurface(centre, radius, side)
    rest = initial_state_on_surface(arm, UNDAMPED_SENSOR, surface, point, 20.0, "up")
    qd = np.linalg.solve(jacobian(arm, rest.q), 0.3 * surface.tangent(point))   # tangential 0.3 m/s
    state = PlantState(0.0, rest.q, qd, rest.eta, 0.0)
    errors = []
    for dt in (1e-4, 5e-5):
        plant = ContactPlant(arm, UNDAMPED_SENSOR, surface, state=state, friction=NO_FRICTION, dt=dt)
        tau = plant.holding_torque()
        worst, kmax, in_contact = _energy_run(plant, tau)
        assert in_contact                   # no impacts: the contact never opened
        assert kmax > 0.05
        assert worst < 2e-3 * kmax, (dt, worst, kmax)
        errors.append(worst)
    assert 1.7 < errors[0] / errors[1] < 2.3, errors


def test_energy_drift_at_the_default_step_is_bounded():
    """What the benchmark prints (hil.plant.energy_drift): the relative energy error at the
    default dt, friction and dampers off; a wrong term in the model or a changed integrator
    shows as a larger error (the bounds are ~1.5x the measured 1.3e-3 and 2.4e-4/2.7e-4)."""
    from hil.plant.energy_drift import energy_drift, rk4_free_swing

    cases = {c.name: c for c in energy_drift()}
    assert set(cases) == {"free swing", "sliding outside", "sliding inside"}
    swing = cases["free swing"]
    assert not swing.always_in_contact and swing.peak_kinetic > 50.0
    assert 0.0 < swing.final <= swing.worst < 2e-3
    for name in ("sliding outside", "sliding inside"):
        c = cases[name]
        assert c.always_in_contact and c.peak_kinetic > 0.05       # slid without an impact
        assert 0.0 < c.final <= c.worst < 4e-4, c
    # the comparison in hil.plant.contact_plant's docstring: in free flight RK4 at 1 ms (4
    # evaluations per ms) is more accurate than the plant's scheme at 0.1 ms (10 per ms)
    assert rk4_free_swing(1e-3).worst < 0.1 * swing.worst
