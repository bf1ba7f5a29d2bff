"""The integrator's accuracy as energy conservation of the conservative plant.

With friction and every damper off (joint viscous friction 0, sensor damping 0, gamma = 0) the
plant conserves ``E + W`` (W = -tau.q, the potential of constant torques).  Two cases, each over
``duration`` seconds, stepped 1 ms at a time like the bench:

* ``free swing``: the arm with a 2 kg payload falls under gravity from rest, the sensor spring
  pre-stretched so that it rings; the surface (a far circle) is never touched;
* ``sliding outside`` / ``sliding inside``: the proof mass slides at 0.3 m/s along a circle
  (under the paper's circle, and inside a bowl) in permanent contact, held by constant torques
  (the contact force does no work, the projection keeps gap = 0).

``worst`` is max |E(t) - E(0)| over the run, ``final`` |E(T) - E(0)|, both relative to the
largest kinetic energy of the run.  The plant's semi-implicit Euler has an O(dt) energy error
(it halves with dt).  Measured at dt = 0.1 ms: free swing 1.3e-3, sliding 2.4e-4 (outside)
and 2.7e-4 (inside); the reasons the integrator stays are in hil.plant.contact_plant.
``rk4_free_swing`` integrates the free swing with a classical RK4 on the same model
(``plant_dynamics``) for that comparison: it is not used by the plant (it has no contact).
``python -m hil.plant.energy_drift`` prints them; tests/hil/test_hil_energy.py bounds them.
"""
from __future__ import annotations

import sys
from typing import NamedTuple

import numpy as np

from hil.plant.arm_dynamics import ArmParams, jacobian
from hil.plant.contact_plant import (
    MAX_DT,
    ContactPlant,
    FrictionParams,
    PlantState,
    SensorParams,
    initial_state_on_surface,
    plant_dynamics,
    total_energy,
)
from hil.plant.surface import CircleSurface

__all__ = ["DriftCase", "energy_drift", "conservative_plants", "rk4_free_swing"]

NO_FRICTION = FrictionParams(coefficient=0.0)
UNDAMPED_SENSOR = SensorParams(mass=0.025, stiffness=1e4, damping=0.0)
STEP = 1e-3                                             # the bench's joint period


class DriftCase(NamedTuple):
    """Energy error of one conservative run, relative to its largest kinetic energy."""

    name: str
    worst: float
    final: float
    peak_kinetic: float            # J
    always_in_contact: bool


def conservative_plants(dt: float = MAX_DT) -> list[tuple[str, ContactPlant, np.ndarray]]:
    """(name, plant, constant torques) of the cases, friction and dampers off."""
    arm = ArmParams(payload_mass=2.0)
    far = CircleSurface((0.0, -3.0), 0.5, "outside")
    swing = PlantState(0.0, (0.3, 0.5), (0.0, 0.0), 0.002, 0.0)
    cases = [("free swing", ContactPlant(arm, UNDAMPED_SENSOR, far, state=swing,
                                         friction=NO_FRICTION, dt=dt), np.zeros(2))]
    for name, surface, point in (("sliding outside", CircleSurface((0.5, 0.0), 0.3, "outside"), (0.5, -0.3)),
                                 ("sliding inside", CircleSurface((0.5, 0.2), 0.5, "inside"), (0.5, -0.3))):
        arm = ArmParams()
        rest = initial_state_on_surface(arm, UNDAMPED_SENSOR, surface, point, 20.0, "up")
        qd = np.linalg.solve(jacobian(arm, rest.q), 0.3 * surface.tangent(point))
        state = PlantState(0.0, rest.q, qd, rest.eta, 0.0)
        plant = ContactPlant(arm, UNDAMPED_SENSOR, surface, state=state, friction=NO_FRICTION, dt=dt)
        cases.append((name, plant, plant.holding_torque()))
    return cases


def _run(name: str, plant: ContactPlant, tau: np.ndarray, duration: float) -> DriftCase:
    s = plant.state
    e0 = plant.energy() - float(tau @ s.q)
    worst = kmax = 0.0
    error = 0.0
    always = True
    for _ in range(int(round(duration / STEP))):
        plant.step(tau, STEP)
        s = plant.state
        error = abs(plant.energy() - float(tau @ s.q) - e0)
        worst = max(worst, error)
        m, _ = plant_dynamics(plant.arm, plant.sensor, plant.surface, s.x, s.xdot)
        kmax = max(kmax, 0.5 * float(s.xdot @ m @ s.xdot))
        always &= plant.outputs().in_contact
    return DriftCase(name, worst / kmax, error / kmax, kmax, always)


def energy_drift(dt: float = MAX_DT, duration: float = 1.0) -> list[DriftCase]:
    """Relative energy error of each conservative case at the plant step ``dt``."""
    return [_run(name, plant, tau, duration) for name, plant, tau in conservative_plants(dt)]


def rk4_free_swing(dt: float = 1e-3, duration: float = 1.0) -> DriftCase:
    """The free-swing case integrated by classical RK4 at ``dt`` (a comparison only: RK4 has
    no contact law), same measure as energy_drift (sampled every 1 ms)."""
    name, plant, tau = conservative_plants()[0]
    arm, sensor, surface = plant.arm, plant.sensor, plant.surface
    s = plant.state
    x, v = s.x, s.xdot

    def acc(x: np.ndarray, v: np.ndarray) -> np.ndarray:
        m, f = plant_dynamics(arm, sensor, surface, x, v, tau)
        return np.linalg.solve(m, f)

    e0 = total_energy(arm, sensor, surface, x, v)
    worst = kmax = error = 0.0
    per_sample = max(1, int(round(STEP / dt)))
    for k in range(int(round(duration / dt))):
        a1 = acc(x, v)
        a2 = acc(x + 0.5 * dt * v, v + 0.5 * dt * a1)
        a3 = acc(x + 0.5 * dt * (v + 0.5 * dt * a1), v + 0.5 * dt * a2)
        a4 = acc(x + dt * (v + 0.5 * dt * a2), v + dt * a3)
        x, v = (x + dt / 6.0 * (6.0 * v + dt * (a1 + a2 + a3)),
                v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))
        if (k + 1) % per_sample == 0:
            error = abs(total_energy(arm, sensor, surface, x, v) - e0)
            worst = max(worst, error)
            m, _ = plant_dynamics(arm, sensor, surface, x, v)
            kmax = max(kmax, 0.5 * float(v @ m @ v))
    return DriftCase(f"{name} (RK4 {dt * 1e3:g} ms)", worst / kmax, error / kmax, kmax, False)


def main() -> int:
    print(f"energy error, friction and dampers off, dt = {MAX_DT * 1e3:g} ms, 1 s "
          "(relative to the peak kinetic energy)")
    for c in energy_drift():
        print(f"  {c.name:<16} max {c.worst:.2e}  at the end {c.final:.2e}  "
              f"(peak kinetic {c.peak_kinetic:.3g} J)")
    c = rk4_free_swing()
    print(f"  for comparison, {c.name}: max {c.worst:.2e} (4 evaluations per ms against 10)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
