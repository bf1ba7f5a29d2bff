"""Two-link planar arm (2R) in a vertical plane: forward/inverse kinematics and rigid-body dynamics.

Conventions
-----------
* Base at the origin, x horizontal, y vertical up; gravity ``g`` acts along -y.
* ``q1`` is the angle of link 1 from the +x axis, ``q2`` the angle of link 2 relative to link 1,
  both counter-clockwise positive.  Tip: ``p = (l1 c1 + l2 c12, l1 s1 + l2 s12)``.
* Links are uniform slender rods by default: centre of mass at mid-length, inertia ``m l^2/12``
  about the centre of mass (``com1/com2/inertia1/inertia2`` override this).
* An optional point payload sits at the tip; optional viscous joint friction ``b_i qdot_i``.

Dynamic model (the paper's eq. (1) without the contact term)::

    B(q) qddot + n(q, qdot) = tau - diag(b) qdot,      n = c(q, qdot) + g(q)

with the standard 2R coefficients ``a1 = I1 + m1 lc1^2 + (m2 + mp) l1^2``,
``a2 = I2 + m2 lc2^2 + mp l2^2``, ``a3 = (m2 lc2 + mp l2) l1``::

    B = [[a1 + a2 + 2 a3 c2, a2 + a3 c2], [a2 + a3 c2, a2]]
    c = [-a3 s2 (2 qd1 qd2 + qd2^2), a3 s2 qd1^2]
    g = [gc1 c1 + gc2 c12, gc2 c12],   gc1 = g (m1 lc1 + (m2 + mp) l1),  gc2 = g (m2 lc2 + mp l2)

The public functions take and return numpy arrays; the contact plant inlines the same formulas
on plain floats for speed (tests check that both agree).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

Elbow = Literal["up", "down"]
Vec = NDArray[np.float64]

__all__ = [
    "ArmParams",
    "ArmCoefficients",
    "Elbow",
    "forward_kinematics",
    "elbow_position",
    "jacobian",
    "jacobian_dot_qdot",
    "inertia_matrix",
    "velocity_terms",
    "gravity_torque",
    "nonlinear_terms",
    "joint_friction_torque",
    "kinetic_energy",
    "potential_energy",
    "forward_dynamics",
    "inverse_kinematics",
]


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    ok = value >= 0.0 if allow_zero else value > 0.0
    if not (math.isfinite(value) and ok):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"ArmParams.{name} = {value!r}: must be finite and {bound}")
    return value


@dataclass(frozen=True)
class ArmCoefficients:
    """Lumped dynamic coefficients of the 2R arm (see the module docstring)."""

    a1: float
    a2: float
    a3: float
    gc1: float
    gc2: float


@dataclass(frozen=True)
class ArmParams:
    """Physical parameters of the 2R arm (SI units); defaults are the paper's Fig. 5 values."""

    l1: float = 0.5
    l2: float = 0.5
    m1: float = 25.0
    m2: float = 13.6
    payload_mass: float = 0.0
    joint_viscous: tuple[float, float] = (0.0, 0.0)
    gravity: float = 9.81
    com1: float | None = None
    com2: float | None = None
    inertia1: float | None = None
    inertia2: float | None = None

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "m1", "m2"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("payload_mass", "gravity"):
            object.__setattr__(self, name, _positive(name, getattr(self, name), allow_zero=True))
        visc = tuple(float(b) for b in self.joint_viscous)
        if len(visc) != 2:
            raise ValueError(f"ArmParams.joint_viscous must have 2 entries, got {len(visc)}")
        for b in visc:
            _positive("joint_viscous", b, allow_zero=True)
        object.__setattr__(self, "joint_viscous", visc)
        for name in ("com1", "com2", "inertia1", "inertia2"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _positive(name, value, allow_zero=True))

    @property
    def lc1(self) -> float:
        """Distance from joint 1 to the centre of mass of link 1."""
        return self.l1 / 2.0 if self.com1 is None else self.com1

    @property
    def lc2(self) -> float:
        """Distance from joint 2 to the centre of mass of link 2."""
        return self.l2 / 2.0 if self.com2 is None else self.com2

    @property
    def i1(self) -> float:
        """Inertia of link 1 about its centre of mass."""
        return self.m1 * self.l1**2 / 12.0 if self.inertia1 is None else self.inertia1

    @property
    def i2(self) -> float:
        """Inertia of link 2 about its centre of mass."""
        return self.m2 * self.l2**2 / 12.0 if self.inertia2 is None else self.inertia2

    @cached_property
    def coefficients(self) -> ArmCoefficients:
        """The lumped coefficients a1, a2, a3, gc1, gc2."""
        mp, l1, l2, lc1, lc2 = self.payload_mass, self.l1, self.l2, self.lc1, self.lc2
        return ArmCoefficients(
            a1=self.i1 + self.m1 * lc1**2 + (self.m2 + mp) * l1**2,
            a2=self.i2 + self.m2 * lc2**2 + mp * l2**2,
            a3=(self.m2 * lc2 + mp * l2) * l1,
            gc1=self.gravity * (self.m1 * lc1 + (self.m2 + mp) * l1),
            gc2=self.gravity * (self.m2 * lc2 + mp * l2),
        )


def _q2(q: ArrayLike) -> tuple[float, float]:
    arr = np.asarray(q, dtype=float).reshape(-1)
    if arr.shape != (2,):
        raise ValueError(f"expected 2 joint values, got shape {np.shape(q)}")
    return float(arr[0]), float(arr[1])


def forward_kinematics(arm: ArmParams, q: ArrayLike) -> Vec:
    """Tip position p(q) in the base frame."""
    q1, q2 = _q2(q)
    return np.array(
        [arm.l1 * math.cos(q1) + arm.l2 * math.cos(q1 + q2),
         arm.l1 * math.sin(q1) + arm.l2 * math.sin(q1 + q2)]
    )


def elbow_position(arm: ArmParams, q: ArrayLike) -> Vec:
    """Position of joint 2 (the elbow)."""
    q1, _ = _q2(q)
    return np.array([arm.l1 * math.cos(q1), arm.l1 * math.sin(q1)])


def jacobian(arm: ArmParams, q: ArrayLike) -> Vec:
    """Tip Jacobian J(q) = dp/dq (2x2)."""
    q1, q2 = _q2(q)
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    return np.array(
        [[-arm.l1 * s1 - arm.l2 * s12, -arm.l2 * s12],
         [arm.l1 * c1 + arm.l2 * c12, arm.l2 * c12]]
    )


def jacobian_dot_qdot(arm: ArmParams, q: ArrayLike, qdot: ArrayLike) -> Vec:
    """The velocity-product part of the tip acceleration, Jdot(q, qdot) qdot."""
    q1, q2 = _q2(q)
    w1, w2 = _q2(qdot)
    w12 = w1 + w2
    c1, s1 = math.cos(q1), math.sin(q1)
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    return np.array(
        [-arm.l1 * c1 * w1 * w1 - arm.l2 * c12 * w12 * w12,
         -arm.l1 * s1 * w1 * w1 - arm.l2 * s12 * w12 * w12]
    )


def inertia_matrix(arm: ArmParams, q: ArrayLike) -> Vec:
    """Joint-space inertia matrix B(q) (2x2, symmetric positive definite)."""
    _, q2 = _q2(q)
    k = arm.coefficients
    c2 = math.cos(q2)
    b12 = k.a2 + k.a3 * c2
    return np.array([[k.a1 + k.a2 + 2.0 * k.a3 * c2, b12], [b12, k.a2]])


def velocity_terms(arm: ArmParams, q: ArrayLike, qdot: ArrayLike) -> Vec:
    """Centrifugal and Coriolis torques c(q, qdot)."""
    _, q2 = _q2(q)
    w1, w2 = _q2(qdot)
    k = arm.coefficients
    s2 = math.sin(q2)
    return np.array([-k.a3 * s2 * (2.0 * w1 * w2 + w2 * w2), k.a3 * s2 * w1 * w1])


def gravity_torque(arm: ArmParams, q: ArrayLike) -> Vec:
    """Gravity torques g(q) = dU/dq (payload included)."""
    q1, q2 = _q2(q)
    k = arm.coefficients
    c1, c12 = math.cos(q1), math.cos(q1 + q2)
    return np.array([k.gc1 * c1 + k.gc2 * c12, k.gc2 * c12])


def nonlinear_terms(arm: ArmParams, q: ArrayLike, qdot: ArrayLike) -> Vec:
    """The paper's n(q, qdot): centrifugal, Coriolis and gravity torques (no friction)."""
    return velocity_terms(arm, q, qdot) + gravity_torque(arm, q)


def joint_friction_torque(arm: ArmParams, qdot: ArrayLike) -> Vec:
    """Viscous joint friction torque -diag(b) qdot (acts on the arm)."""
    w1, w2 = _q2(qdot)
    return np.array([-arm.joint_viscous[0] * w1, -arm.joint_viscous[1] * w2])


def kinetic_energy(arm: ArmParams, q: ArrayLike, qdot: ArrayLike) -> float:
    """Kinetic energy 1/2 qdot^T B(q) qdot of the arm (payload included)."""
    w = np.asarray(qdot, dtype=float).reshape(2)
    return 0.5 * float(w @ inertia_matrix(arm, q) @ w)


def potential_energy(arm: ArmParams, q: ArrayLike) -> float:
    """Gravitational potential energy of the arm (zero when all masses are at y = 0)."""
    q1, q2 = _q2(q)
    k = arm.coefficients
    return k.gc1 * math.sin(q1) + k.gc2 * math.sin(q1 + q2)


def forward_dynamics(
    arm: ArmParams, q: ArrayLike, qdot: ArrayLike, tau: ArrayLike, tip_force: ArrayLike | None = None
) -> Vec:
    """Joint accelerations of the free arm: B^-1 (tau + J^T F - n - diag(b) qdot)."""
    rhs = np.asarray(tau, dtype=float).reshape(2) - nonlinear_terms(arm, q, qdot)
    rhs = rhs + joint_friction_torque(arm, qdot)
    if tip_force is not None:
        rhs = rhs + jacobian(arm, q).T @ np.asarray(tip_force, dtype=float).reshape(2)
    return np.linalg.solve(inertia_matrix(arm, q), rhs)


def inverse_kinematics(arm: ArmParams, p: ArrayLike, elbow: Elbow = "up") -> Vec:
    """Analytic inverse kinematics of the tip position.

    ``elbow="up"`` puts the elbow on the counter-clockwise side of the base->tip ray (q2 < 0),
    which for tips with x > 0 is above the base-tip line; ``"down"`` is the mirror (q2 > 0).
    q1 is returned in (-pi, pi].
    """
    x, y = _q2(p)
    if elbow not in ("up", "down"):
        raise ValueError(f"elbow must be 'up' or 'down', got {elbow!r}")
    l1, l2 = arm.l1, arm.l2
    r2 = x * x + y * y
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if c2 > 1.0 + 1e-12 or c2 < -1.0 - 1e-12:
        raise ValueError(
            f"tip position ({x:.6g}, {y:.6g}) is out of reach: its distance {math.sqrt(r2):.6g} m "
            f"must lie in [{abs(l1 - l2):.6g}, {l1 + l2:.6g}] m"
        )
    c2 = min(1.0, max(-1.0, c2))
    s2 = math.sqrt(1.0 - c2 * c2)
    if elbow == "up":
        s2 = -s2
    q2 = math.atan2(s2, c2)
    q1 = math.atan2(y, x) - math.atan2(l2 * s2, l1 + l2 * c2)
    q1 = math.atan2(math.sin(q1), math.cos(q1))
    return np.array([q1, q2])
