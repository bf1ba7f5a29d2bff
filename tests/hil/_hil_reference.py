"""Independent reference mechanics for the HIL tests: energies from point positions only.

Velocities come from the complex-step derivative of the positions (exact to rounding), the
equations of motion from finite differences of the Lagrangian, so nothing here shares code
with the plant's analytic formulas.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hil.plant.arm_dynamics import ArmParams
from hil.plant.contact_plant import SensorParams
from hil.plant.surface import CircleSurface, LineSurface

EPS_CS = 1e-30


def _trig(q):
    q1, q2 = q[0], q[1]
    return np.cos(q1), np.sin(q1), np.cos(q1 + q2), np.sin(q1 + q2)


def arm_points(arm: ArmParams, q):
    """Positions of COM1, COM2 and the tip (complex-capable)."""
    c1, s1, c12, s12 = _trig(q)
    elbow = np.array([arm.l1 * c1, arm.l1 * s1])
    com1 = np.array([arm.lc1 * c1, arm.lc1 * s1])
    com2 = elbow + np.array([arm.lc2 * c12, arm.lc2 * s12])
    tip = elbow + np.array([arm.l2 * c12, arm.l2 * s12])
    return com1, com2, tip


def surface_normal(surface, p):
    """Unit normal field (complex-capable), written from the geometry, not hil.plant.surface."""
    if isinstance(surface, CircleSurface):
        d = p - np.array(surface.centre)
        r = np.sqrt(d[0] * d[0] + d[1] * d[1])
        return d / r if surface.side == "outside" else -d / r
    if isinstance(surface, LineSurface):
        return np.array(surface.normal_vector, dtype=float) + 0 * p
    raise TypeError(surface)


def sensor_point(arm: ArmParams, surface, x):
    tip = arm_points(arm, x[:2])[2]
    return tip + x[2] * surface_normal(surface, tip)


def velocity(fun: Callable, x, xd):
    """d/dt fun(x(t)) for xdot = xd, by complex step."""
    return np.imag(fun(np.asarray(x, dtype=complex) + 1j * EPS_CS * np.asarray(xd))) / EPS_CS


def arm_kinetic(arm: ArmParams, q, qd) -> float:
    v1 = velocity(lambda z: arm_points(arm, z)[0], q, qd)
    v2 = velocity(lambda z: arm_points(arm, z)[1], q, qd)
    vt = velocity(lambda z: arm_points(arm, z)[2], q, qd)
    w1, w12 = qd[0], qd[0] + qd[1]
    return float(0.5 * arm.m1 * v1 @ v1 + 0.5 * arm.m2 * v2 @ v2 + 0.5 * arm.payload_mass * vt @ vt
                 + 0.5 * arm.i1 * w1 * w1 + 0.5 * arm.i2 * w12 * w12)


def arm_potential(arm: ArmParams, q) -> float:
    com1, com2, tip = arm_points(arm, q)
    return float(arm.gravity * (arm.m1 * com1[1] + arm.m2 * com2[1] + arm.payload_mass * tip[1]))


def plant_kinetic(arm: ArmParams, sensor: SensorParams, surface, x, xd) -> float:
    vs = velocity(lambda z: sensor_point(arm, surface, z), x, xd)
    return arm_kinetic(arm, x[:2], xd[:2]) + float(0.5 * sensor.mass * vs @ vs)


def plant_potential(arm: ArmParams, sensor: SensorParams, surface, x) -> float:
    ps = sensor_point(arm, surface, np.asarray(x, dtype=float))
    return (arm_potential(arm, x[:2]) + float(sensor.mass * arm.gravity * ps[1])
            + 0.5 * sensor.stiffness * float(x[2]) ** 2)


def lagrange(kinetic: Callable, potential: Callable, x, xd, h: float = 1e-5):
    """(M, h) with M xdd + h = Q from T(x, xd) and V(x): h = d/dt(dT/dxd)|_{xdd=0} - dT/dx + dV/dx."""
    x = np.asarray(x, dtype=float)
    xd = np.asarray(xd, dtype=float)
    n = x.size
    eye = np.eye(n)

    def mass(xx):
        m = np.empty((n, n))
        for i in range(n):
            for j in range(n):
                m[i, j] = (kinetic(xx, eye[i] + eye[j]) - kinetic(xx, eye[i]) - kinetic(xx, eye[j]))
        return m

    m0 = mass(x)
    dpdt = (mass(x + h * xd) - mass(x - h * xd)) / (2 * h) @ xd
    dtdx = np.array([(kinetic(x + h * eye[i], xd) - kinetic(x - h * eye[i], xd)) / (2 * h) for i in range(n)])
    dvdx = np.array([(potential(x + h * eye[i]) - potential(x - h * eye[i])) / (2 * h) for i in range(n)])
    return m0, dpdt - dtdx + dvdx
