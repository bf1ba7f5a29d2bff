"""The Fig. 5 plant: 2R arm + compliant tip force sensor + rigid unilateral surface with friction.

Model
-----
Generalized coordinates ``x = (q1, q2, eta)``.  The sensor's proof mass ``m_s`` sits at

    p_s = p(q) + eta n(p(q)),

on the surface-normal line through the arm tip ``p(q)`` (``n`` is the surface's unit normal
field, pointing to the arm side, see ``hil.plant.surface``).  ``eta`` is the spring compression: the
unloaded rest position of the proof mass is the kinematic tip (rest length 0), and ``eta > 0``
when the proof mass is pressed back towards the arm.  Spring ``k_s`` and damper ``d_s`` act on
``eta`` only; the proof mass is carried by a guide that is rigid across ``n`` and frictionless
along it, whose axis follows the surface normal at the tip (an idealisation: the paper's
two-axis sensor is assumed to be kept aligned with the task frame).

With ``J_s = dp_s/dx = [K, n]``, ``K = (I + eta H) J``, ``H = k (I - n n^T)`` the Hessian of the
signed distance (``k`` its level-set curvature), Lagrange's equations are exactly

    M(x) xdd = f(x, xd, tau) + G^T lambda + W^T F_t

    M = blkdiag(B(q), 0) + m_s J_s^T J_s
      = [[B + m_s (jn jn^T + s^2 jt jt^T), m_s jn], [m_s jn^T, m_s]],   jn = J^T n, jt = J^T t,
                                                                         s = 1 + eta k
    f = [tau - diag(b) qd - c(q, qd) - g(q); -k_s eta - d_s etad] + m_s J_s^T (g_vec - a_sv)
    a_sv = (I + eta H) Jdot qd + 2 etad H pd + eta dH[pd] pd            (pd = J qd)

``a_sv`` is the velocity-product part of the proof-mass acceleration (``m_s J_s^T a_sv`` are its
centrifugal/Coriolis terms, ``g_vec = (0, -g)``).  The contact constraint is on the proof mass:
``gap = phi(p_s) = phi(p) + eta``, with Jacobian ``G = n^T J_s = [jn^T, 1]``; the friction
force ``F_t`` acts along the tangent ``t`` on the proof mass, ``W = t^T J_s = [s jt^T, 0]``.

Two exact structural facts make the contact solve closed-form: ``M^-1 G^T = (0, 0, 1/m_s)``
(a normal force on the guided proof mass moves only ``eta``) and ``G M^-1 W^T = 0`` (a
tangential force on it does not change its normal velocity).  Hence the normal contact force
does not depend on the friction force, and for a given ``lambda`` the regularised Coulomb law
``F_t = -gamma lambda sat(v_t / v_eps)`` is a scalar monotone equation solved exactly.

Contact, impact, lift-off
-------------------------
Velocity-level unilateral contact per substep: the free velocity ``v* = v + dt M^-1 f`` is
computed; the target normal velocity of the proof mass is ``b = -max(gap, 0)/dt`` (land exactly
on the surface).  If ``G v* < b`` the contact is active and the impulse ``P = m_s (b - G v*)
> 0`` is applied along ``G`` (``lambda = P/dt`` is reported); otherwise the contact is open
(``lambda = 0``; this is lift-off when the free motion separates).  A re-contact with an
approach velocity is therefore an inelastic impact: the impulse zeroes the normal approach
velocity, everything else following through ``M^-1``; the friction impulse ``|P_t| <= gamma P``
acts during it too (Coulomb friction on impact; none with ``gamma = 0``).  While active, the
position is projected exactly onto ``gap = 0`` by setting ``eta = -phi(p(q))`` (an exact,
non-iterative projection; the mass-metric one would differ by O(m_s/m_arm) in a correction that
is O(dt^2) anyway).
The kernel counts the substeps with the contact open (``ContactPlant.open_steps``): contact
lost is the constraint's state at every substep, not the spring's reading once per joint period
(issue 13: a 6 ms lift-off read 0.01-0.5 N at every 1 ms sample, the proof mass's dynamics).

Friction
--------
Implicit (backward Euler) regularised Coulomb friction: ``sat`` is evaluated at the
end-of-substep tangential velocity ``v_t+`` of the proof mass, solved exactly (linear branch
``|v_t+| <= v_eps`` or sliding branch).  This is unconditionally stable for any ``lambda``
and ``v_eps`` (an explicit treatment needs ``gamma lambda dt / (v_eps m_t) < 2``, which a
500 N.m torque transient would break at ``v_eps = 1e-3``), and sticking cannot jitter: a stuck
tip under a tangential load ``F < gamma lambda`` creeps at ``v_eps F/(gamma lambda)`` with no
sign changes.  ``v_eps`` is thus chosen for accuracy only: default 1e-3 m/s (creep below
1 mm/s, negligible next to the task's 0.2-0.4 m/s sliding).

Integration
-----------
Semi-implicit Euler (velocities first, then positions with the new velocities), ``v+ = v* +
M^-1 (G^T P + W^T P_t)``, ``x+ = x + dt v+``, then the exact projection.  First order; chosen
over RK4 because the contact/impact/lift-off decision, the implicit friction and the projection
all fit one evaluation per substep (fast, no mode freezing, no stage-level chattering), and the
stiffest free mode (proof mass on its spring, omega = 632 rad/s, zeta = 0.7) needs only
``omega dt << 2`` (0.063 at dt = 1e-4).  Torques are held constant over ``step``; the plant
is deterministic (IEEE doubles, fixed operation order).  ``dt`` must be <= 1e-4 s.

Compiled, one model: ``_tip``, ``_eval_at`` and the substep loop ``_substeps`` (with the
surface's ``surface_local``) are compiled by numba (hil.plant.jit: no fastmath, cached); the
same functions run as plain Python through ``.py_func``, and tests/hil/test_hil_compiled.py
checks both give the same bits.  The kernel returns a status code instead of raising;
``ContactPlant`` turns it into the FloatingPointError and leaves the state as it was.

Why not a higher-order integrator (measured on this model: ``python -m hil.plant.energy_drift``,
and a classical RK4 on ``plant_dynamics`` for comparison): in free flight one would be cheaper
-- on the free swing of hil.plant.energy_drift, RK4 at 1 ms (4 evaluations per ms) keeps the
energy error at 4.6e-5 of the peak kinetic energy (2.2e-6 at 0.5 ms), this scheme at 0.1 ms
(10 evaluations per ms) at 1.3e-3.  But the paper task
is in contact from its first step to its last, and there each substep is a velocity-level
(Moreau) time step: impact and lift-off are decisions per substep and friction is implicit.
A higher-order scheme would need event location at every impact and lift-off (where it drops
to first order anyway) and an implicit friction solve per stage: the sticking branch is stiff,
``gamma lambda / (m_t v_eps)`` = 133 1/s at lambda = 10 N and 1.3e4 1/s at 1000 N (m_t = 15 kg
at the paper's start point), so an explicit RK4 stage would need dt < 0.2 ms there.  This
scheme is accurate enough in contact at 0.1 ms: 1 s of frictionless sliding keeps the energy
error below 2.7e-4 of the peak kinetic energy, and on the 200 ms press-and-slide profile of
tests/hil/test_hil_integration.py (friction on) the tip is within 2.6 um and the normal force
within 0.03 N of the dt = 12.5 us solution.  Compiled, the 10 substeps of a 1 ms period cost
~1 us, less than the Python side of one ``step`` + ``measure`` call: a cheaper integrator would
not make the bench measurably faster, and a different one would break bit-identity with the
validated records.  So semi-implicit Euler stays.

Measured accuracy (tests/hil): the tip position converges at first order (error ratio 2.0 per
halving of dt); with no friction and no dampers the energy error is O(dt) and bounded: over
1 s at dt = 1e-4 it stays below 1.4e-3 of the peak kinetic energy for a free swing under
gravity and below 3e-4 for frictionless sliding on a circle (both halve with dt).

Measurement
-----------
The sensor reports ``F_m = k_s eta n + F_t t`` in the base frame (the force of the
environment on the robot): the normal axis reads its spring, the tangential axis the friction
force carried by the rigid guide.  The approximation: the guide also carries ``m_s`` times the
proof mass's tangential acceleration and weight (0.025 kg: below 0.1 N for accelerations of a
few m/s^2), which is not added to the reading.  ``lambda`` and ``F_t`` are the averages over
the last substep (an impact shows as ``P/dt``).  Before the first step they are 0, and
``in_contact`` is ``gap <= 1e-12 m``.  Off the surface the normal axis still reads the proof
mass's own weight and inertia (``k_s eta = m_s n.(g_vec - pdd_s) - d_s etad``, -0.245 N at rest
with n = +y).
The joints feel the contact as ``J^T (lambda n) + s J^T (F_t t)`` (the spring itself does no
work on ``q`` at fixed ``eta`` because ``n^T H = 0``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hil.plant.arm_dynamics import (
    ArmParams,
    Elbow,
    forward_kinematics,
    gravity_torque,
    inverse_kinematics,
    jacobian,
    jacobian_dot_qdot,
    potential_energy,
)
from hil.plant.jit import kernel
from hil.plant.sensor_imperfections import ImperfectionParams, SensorImperfections
from hil.plant.surface import Surface, SurfaceParams, normal_undefined, surface_local

if TYPE_CHECKING:  # pragma: no cover
    from hil.scenario import Scenario

Vec = NDArray[np.float64]

MAX_DT = 1e-4

__all__ = [
    "SensorParams",
    "FrictionParams",
    "PlantState",
    "PlantOutputs",
    "SensorReading",
    "ContactPlant",
    "plant_dynamics",
    "sensor_kinematics",
    "total_energy",
    "initial_state_on_surface",
]


def _check(name: str, value: float, lo: float, allow_equal: bool) -> float:
    value = float(value)
    ok = value >= lo if allow_equal else value > lo
    if not (math.isfinite(value) and ok):
        raise ValueError(f"{name} = {value!r}: must be finite and {'>=' if allow_equal else '>'} {lo}")
    return value


@dataclass(frozen=True)
class SensorParams:
    """Tip force sensor: proof mass (kg), spring stiffness (N/m), damping (N s/m)."""

    mass: float = 0.025
    stiffness: float = 1.0e4
    damping: float = 22.13

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _check("SensorParams.mass", self.mass, 0.0, False))
        object.__setattr__(self, "stiffness", _check("SensorParams.stiffness", self.stiffness, 0.0, False))
        object.__setattr__(self, "damping", _check("SensorParams.damping", self.damping, 0.0, True))

    @property
    def damping_ratio(self) -> float:
        """d_s / (2 sqrt(k_s m_s))."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.mass))


@dataclass(frozen=True)
class FrictionParams:
    """Coulomb friction on the proof mass: coefficient gamma, regularisation velocity (m/s)."""

    coefficient: float = 0.2
    v_eps: float = 1.0e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "coefficient", _check("FrictionParams.coefficient", self.coefficient, 0.0, True))
        object.__setattr__(self, "v_eps", _check("FrictionParams.v_eps", self.v_eps, 0.0, False))


def _ro(values: ArrayLike, n: int, name: str) -> Vec:
    arr = np.array(values, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {n} finite numbers, got {values!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class PlantState:
    """Exact plant state: time (s), joint angles/rates, sensor compression (m) and its rate."""

    t: float
    q: Vec
    qdot: Vec
    eta: float
    eta_dot: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "t", float(self.t))
        object.__setattr__(self, "q", _ro(self.q, 2, "PlantState.q"))
        object.__setattr__(self, "qdot", _ro(self.qdot, 2, "PlantState.qdot"))
        object.__setattr__(self, "eta", float(self.eta))
        object.__setattr__(self, "eta_dot", float(self.eta_dot))

    @property
    def x(self) -> Vec:
        """Generalized coordinates (q1, q2, eta)."""
        return np.array([self.q[0], self.q[1], self.eta])

    @property
    def xdot(self) -> Vec:
        """Generalized velocities (qd1, qd2, etad)."""
        return np.array([self.qdot[0], self.qdot[1], self.eta_dot])


@dataclass(frozen=True)
class PlantOutputs:
    """Exact (noise-free) plant quantities after the last step."""

    t: float
    q: Vec
    qdot: Vec
    eta: float
    eta_dot: float
    tip_position: Vec
    tip_velocity: Vec
    sensor_position: Vec
    sensor_velocity: Vec
    normal: Vec             # unit surface normal n at the tip (towards the arm)
    tangent: Vec            # unit tangent t = (-n_y, n_x)
    gap: float              # signed distance of the proof mass (0 in contact)
    in_contact: bool        # contact active in the last substep
    contact_force: float    # lambda >= 0 (N), average over the last substep
    friction_force: float   # F_t along t (N), average over the last substep
    normal_force: float     # k_s eta (N): what the sensor's normal axis reads
    force: Vec              # F_m = k_s eta n + F_t t (N), base frame


@dataclass(frozen=True)
class SensorReading:
    """What the controller sees (imperfections applied)."""

    t: float
    q: Vec
    qdot: Vec
    force: Vec              # F_m in the base frame (N)
    normal_force: float     # along n (N)
    tangential_force: float  # along t (N)


_R = TypeVar("_R", "PlantOutputs", "SensorReading")


def _frozen(cls: type[_R], fields: dict[str, Any]) -> _R:
    """An instance of the frozen dataclass ``cls`` (PlantOutputs, SensorReading: no
    __post_init__) from all its fields, without the generated __init__'s per-field
    object.__setattr__ (1-3 us; the bench builds both every joint period)."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


class _Consts(NamedTuple):
    l1: float
    l2: float
    a1: float
    a2: float
    a3: float
    gc1: float
    gc2: float
    b1: float
    b2: float
    g: float
    ms: float
    ks: float
    ds: float


def _consts(arm: ArmParams, sensor: SensorParams) -> _Consts:
    k = arm.coefficients
    return _Consts(arm.l1, arm.l2, k.a1, k.a2, k.a3, k.gc1, k.gc2, arm.joint_viscous[0],
                   arm.joint_viscous[1], arm.gravity, sensor.mass, sensor.stiffness, sensor.damping)


class _Terms(NamedTuple):
    phi: float
    nx: float
    ny: float
    k: float
    sig: float
    jn1: float
    jn2: float
    jt1: float
    jt2: float
    s11: float
    s12: float
    s22: float
    f1: float
    f2: float
    fe: float


class _Tip(NamedTuple):
    c1: float
    s1: float
    c12: float
    s12: float
    px: float
    py: float
    phi: float
    nx: float
    ny: float
    k: float


@kernel
def _tip(c: _Consts, q1: float, q2: float, kind: int, sp: SurfaceParams) -> _Tip:
    """Tip position p(q) (= forward_kinematics), its trigonometry and the surface's local
    geometry there (NaN phi where the normal is undefined).  It depends on q only: the substep
    loop computes it once per substep, for the projection and the next substep's ``_eval_at``."""
    l1, l2 = c.l1, c.l2
    c1, s1 = math.cos(q1), math.sin(q1)
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    px = l1 * c1 + l2 * c12
    py = l1 * s1 + l2 * s12
    phi, nx, ny, k = surface_local(kind, sp, px, py)
    return _Tip(c1, s1, c12, s12, px, py, phi, nx, ny, k)


@kernel
def _eval_at(c: _Consts, tip: _Tip, q2: float, qd1: float, qd2: float, eta: float, etad: float,
             tau1: float, tau2: float) -> _Terms:
    """Everything of M(x) and f(x, xd, tau) the integrator needs, on plain floats, given the
    tip geometry ``_tip(c, q1, q2, ...)``."""
    l1, l2 = c.l1, c.l2
    c1, s1, c12, s12, px, py, phi, nx, ny, k = tip
    c2, s2 = math.cos(q2), math.sin(q2)
    j11 = -py
    j12 = -l2 * s12
    j21 = px
    j22 = l2 * c12
    w12 = qd1 + qd2
    jdx = -l1 * c1 * qd1 * qd1 - l2 * c12 * w12 * w12
    jdy = -l1 * s1 * qd1 * qd1 - l2 * s12 * w12 * w12
    tx, ty = -ny, nx
    sig = 1.0 + eta * k
    jn1 = j11 * nx + j21 * ny
    jn2 = j12 * nx + j22 * ny
    jt1 = j11 * tx + j21 * ty
    jt2 = j12 * tx + j22 * ty
    vn = jn1 * qd1 + jn2 * qd2
    vt = jt1 * qd1 + jt2 * qd2
    # velocity-product acceleration of the proof mass, in (n, t) components
    an = nx * jdx + ny * jdy - eta * k * k * vt * vt
    at = sig * (tx * jdx + ty * jdy) + 2.0 * k * vt * (etad - eta * k * vn)
    en = -c.g * ny - an          # n . (g_vec - a_sv)
    et = -c.g * ty - at          # t . (g_vec - a_sv)
    a3c2 = c.a3 * c2
    a3s2 = c.a3 * s2
    b11 = c.a1 + c.a2 + 2.0 * a3c2
    b12 = c.a2 + a3c2
    b22 = c.a2
    h1 = -a3s2 * (2.0 * qd1 * qd2 + qd2 * qd2)
    h2 = a3s2 * qd1 * qd1
    g2 = c.gc2 * c12
    g1 = c.gc1 * c1 + g2
    msen = c.ms * en
    mset = c.ms * sig * et
    f1 = tau1 - c.b1 * qd1 - h1 - g1 + jn1 * msen + jt1 * mset
    f2 = tau2 - c.b2 * qd2 - h2 - g2 + jn2 * msen + jt2 * mset
    fe = -c.ks * eta - c.ds * etad + msen
    ms2 = c.ms * sig * sig
    return _Terms(phi, nx, ny, k, sig, jn1, jn2, jt1, jt2,
                  b11 + ms2 * jt1 * jt1, b12 + ms2 * jt1 * jt2, b22 + ms2 * jt2 * jt2, f1, f2, fe)


@kernel
def _eval(c: _Consts, q1: float, q2: float, qd1: float, qd2: float, eta: float, etad: float,
          tau1: float, tau2: float, kind: int, sp: SurfaceParams) -> _Terms:
    """Everything of M(x) and f(x, xd, tau) the integrator needs (NaN phi where the surface
    normal is undefined)."""
    return _eval_at(c, _tip(c, q1, q2, kind, sp), q2, qd1, qd2, eta, etad, tau1, tau2)


def _x6(x: ArrayLike, xdot: ArrayLike) -> tuple[float, float, float, float, float, float]:
    xa = np.asarray(x, dtype=float).reshape(3)
    va = np.asarray(xdot, dtype=float).reshape(3)
    return float(xa[0]), float(xa[1]), float(va[0]), float(va[1]), float(xa[2]), float(va[2])


def plant_dynamics(arm: ArmParams, sensor: SensorParams, surface: Surface, x: ArrayLike,
                   xdot: ArrayLike, tau: ArrayLike = (0.0, 0.0)) -> tuple[Vec, Vec]:
    """Mass matrix M(x) (3x3) and generalized forces f(x, xdot, tau) (3,) without contact:
    ``M xdd = f + G^T lambda + W^T F_t``."""
    q1, q2, qd1, qd2, eta, etad = _x6(x, xdot)
    t1, t2 = (float(v) for v in np.asarray(tau, dtype=float).reshape(2))
    if not isinstance(surface, Surface):
        raise TypeError(_NOT_A_SURFACE)
    r = _eval(_consts(arm, sensor), q1, q2, qd1, qd2, eta, etad, t1, t2, surface.kind, surface.params)
    if r.phi != r.phi:
        surface.local(*forward_kinematics(arm, (q1, q2)))       # raises: the normal is undefined
    ms = sensor.mass
    m = np.array(
        [[r.s11 + ms * r.jn1 * r.jn1, r.s12 + ms * r.jn1 * r.jn2, ms * r.jn1],
         [r.s12 + ms * r.jn1 * r.jn2, r.s22 + ms * r.jn2 * r.jn2, ms * r.jn2],
         [ms * r.jn1, ms * r.jn2, ms]]
    )
    return m, np.array([r.f1, r.f2, r.fe])


def sensor_kinematics(arm: ArmParams, surface: Surface, x: ArrayLike, xdot: ArrayLike
                      ) -> tuple[Vec, Vec, Vec]:
    """Proof-mass position p_s, its Jacobian J_s = dp_s/dx (2x3) and the velocity-product part
    of its acceleration a_sv (so that pdd_s = J_s xdd + a_sv)."""
    q1, q2, qd1, qd2, eta, etad = _x6(x, xdot)
    q, qd = (q1, q2), (qd1, qd2)
    p = forward_kinematics(arm, q)
    jac = jacobian(arm, q)
    _, nx, ny, k = surface.local(float(p[0]), float(p[1]))
    n = np.array([nx, ny])
    t = np.array([-ny, nx])
    hess = k * np.outer(t, t)                    # = k (I - n n^T)
    pd = jac @ np.array(qd)
    vn, vt = float(n @ pd), float(t @ pd)
    dh_vv = -k * k * (2.0 * vn * vt * t + vt * vt * n)
    lift = np.eye(2) + eta * hess
    js = np.column_stack([lift @ jac, n])
    a_sv = lift @ jacobian_dot_qdot(arm, q, qd) + 2.0 * etad * (hess @ pd) + eta * dh_vv
    return p + eta * n, js, a_sv


def total_energy(arm: ArmParams, sensor: SensorParams, surface: Surface, x: ArrayLike,
                 xdot: ArrayLike) -> float:
    """Kinetic + gravitational (arm, payload, proof mass) + spring energy (J)."""
    xa = np.asarray(x, dtype=float).reshape(3)
    va = np.asarray(xdot, dtype=float).reshape(3)
    m, _ = plant_dynamics(arm, sensor, surface, xa, va)
    p = forward_kinematics(arm, xa[:2])
    _, nx, ny, _ = surface.local(float(p[0]), float(p[1]))
    y_s = float(p[1]) + float(xa[2]) * ny
    return (0.5 * float(va @ m @ va) + potential_energy(arm, xa[:2])
            + sensor.mass * arm.gravity * y_s + 0.5 * sensor.stiffness * float(xa[2]) ** 2)


def initial_state_on_surface(arm: ArmParams, sensor: SensorParams, surface: Surface,
                             contact_point: ArrayLike, normal_force: float = 10.0,
                             elbow: Elbow = "up", t: float = 0.0) -> PlantState:
    """At-rest state with the proof mass on the surface at ``contact_point`` and the spring
    pre-compressed to ``normal_force`` (N): the tip is ``normal_force/k_s`` further along -n."""
    cp = np.asarray(contact_point, dtype=float).reshape(2)
    phi, nx, ny, _ = surface.local(float(cp[0]), float(cp[1]))
    if abs(phi) > 1e-6:
        raise ValueError(
            f"contact point ({cp[0]:.6g}, {cp[1]:.6g}) is {phi:.3g} m off the surface; "
            "give a point on the surface (distance below 1e-6 m)"
        )
    if not (math.isfinite(normal_force) and normal_force >= 0.0):
        raise ValueError(f"normal_force = {normal_force!r}: must be finite and >= 0 N")
    foot = cp - phi * np.array([nx, ny])
    eta0 = normal_force / sensor.stiffness
    tip = foot - eta0 * np.array([nx, ny])
    q = inverse_kinematics(arm, tip, elbow)
    p = forward_kinematics(arm, q)
    eta = -surface.local(float(p[0]), float(p[1]))[0]   # exactly gap = 0 for the IK's q
    return PlantState(t=t, q=q, qdot=(0.0, 0.0), eta=eta, eta_dot=0.0)


# ------------------------------------------------------------------ the compiled substep loop
# Layout of the parameter vector the kernels read (ContactPlant._p).
_N_CONSTS = len(_Consts._fields)
_P_GAMMA, _P_VEPS, _P_DT, _P_SURFACE = _N_CONSTS, _N_CONSTS + 1, _N_CONSTS + 2, _N_CONSTS + 3
_N_P = _P_SURFACE + 4

# kernel status codes (numba cannot raise formatted errors: ContactPlant turns them into errors)
STEP_OK = 0
STEP_SIG_NONPOSITIVE = 1     # eta reaches the normal field's centre of curvature
STEP_NORMAL_UNDEFINED = 2    # the tip reaches a point without a surface normal (circle centre)
STEP_NOT_FINITE = 3          # the state overflowed (huge torques or parameters)

_NOT_A_SURFACE = ("surface must provide kind and params for hil.plant.surface.surface_local and "
                  "local(px, py) -> (phi, nx, ny, k), e.g. CircleSurface or LineSurface")


@kernel
def _unpack(p: Vec) -> tuple[_Consts, float, float, float, SurfaceParams]:
    """(consts, gamma, v_eps, dt, surface params) from the parameter vector."""
    c = _Consts(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12])
    return (c, p[_P_GAMMA], p[_P_VEPS], p[_P_DT],
            (p[_P_SURFACE], p[_P_SURFACE + 1], p[_P_SURFACE + 2], p[_P_SURFACE + 3]))


# the kernel's state vector: (q1, q2, qd1, qd2, eta, etad) then the output terms at that state
_N_STATE = 6
_OUT_TERMS = ("px", "py", "vx", "vy", "nx", "ny", "gap", "vsx", "vsy")
_N_X = _N_STATE + len(_OUT_TERMS)


@kernel
def _substeps(p: Vec, kind: int, tau1: float, tau2: float, nsub: int, x: Vec, out: Vec,
              active: bool) -> tuple[int, int, bool, float, float, int]:
    """``nsub`` substeps of the model (see the module docstring) from the state ``x[:6]`` =
    (q1, q2, qd1, qd2, eta, etad) with the contact flag ``active``.  Writes the end state into
    ``out[:6]`` and the output terms at it into ``out[6:]`` (_OUT_TERMS: tip position and
    velocity, normal, gap, proof-mass velocity; NaN normal where it is undefined) and returns
    (status, substeps done, active, normal impulse, friction impulse of the last substep,
    substeps with the contact open).  On a status other than STEP_OK, ``out[:6]`` holds the
    state where it stopped."""
    c, gamma, veps, dt, sp = _unpack(p)
    ms = c.ms
    inv_ms = 1.0 / ms
    isfinite = math.isfinite
    q1, q2, qd1, qd2, eta, etad = x[0], x[1], x[2], x[3], x[4], x[5]
    imp = fimp = 0.0
    status = STEP_OK
    nopen = 0            # substeps with lambda = 0: contact is judged at every one, not sampled
    tip = _tip(c, q1, q2, kind, sp)
    i = 0
    while i < nsub:
        if tip.phi != tip.phi:
            status = STEP_NORMAL_UNDEFINED
            break
        (phi, _nx, _ny, _k, sig, jn1, jn2, jt1, jt2, s11, s12, s22, f1, f2, fe) = _eval_at(
            c, tip, q2, qd1, qd2, eta, etad, tau1, tau2)
        if sig <= 0.0:
            status = STEP_SIG_NONPOSITIVE
            break
        det = s11 * s22 - s12 * s12
        i11 = s22 / det
        i12 = -s12 / det
        i22 = s11 / det
        r1 = f1 - jn1 * fe
        r2 = f2 - jn2 * fe
        y1 = i11 * r1 + i12 * r2
        y2 = i12 * r1 + i22 * r2
        qd1 += dt * y1
        qd2 += dt * y2
        etad += dt * (fe * inv_ms - (jn1 * y1 + jn2 * y2))
        gap0 = phi + eta
        un = jn1 * qd1 + jn2 * qd2 + etad           # free normal velocity of the proof mass
        target = -gap0 / dt if gap0 > 0.0 else 0.0
        if un < target:
            active = True
            dv = target - un
            imp = ms * dv
            etad += dv                              # M^-1 G^T P = (0, 0, P/m_s)
            if gamma > 0.0:
                z1 = sig * (i11 * jt1 + i12 * jt2)  # top of M^-1 W^T
                z2 = sig * (i12 * jt1 + i22 * jt2)
                aww = sig * (jt1 * z1 + jt2 * z2)   # W M^-1 W^T
                ut = sig * (jt1 * qd1 + jt2 * qd2)  # tangential velocity before friction
                cap = gamma * imp
                lim = veps + aww * cap
                if ut > lim:
                    fimp = -cap
                elif ut < -lim:
                    fimp = cap
                else:
                    fimp = -cap * ut / lim
                qd1 += z1 * fimp
                qd2 += z2 * fimp
                etad -= (jn1 * z1 + jn2 * z2) * fimp
            else:
                fimp = 0.0
        else:
            active = False
            imp = fimp = 0.0
            nopen += 1
        q1 += dt * qd1
        q2 += dt * qd2
        eta += dt * etad
        tip = _tip(c, q1, q2, kind, sp)             # at the new q: projection and next substep
        if active:
            if tip.phi != tip.phi:
                status = STEP_NORMAL_UNDEFINED
                break
            eta = -tip.phi                          # exact projection onto gap = 0
        if not (isfinite(q1) and isfinite(q2) and isfinite(qd1) and isfinite(qd2)
                and isfinite(eta) and isfinite(etad)):
            status = STEP_NOT_FINITE
            break
        i += 1
    out[0] = q1
    out[1] = q2
    out[2] = qd1
    out[3] = qd2
    out[4] = eta
    out[5] = etad
    if status == STEP_OK:
        r = _eval_at(c, tip, q2, qd1, qd2, eta, etad, 0.0, 0.0)
        vn = r.jn1 * qd1 + r.jn2 * qd2
        vt = r.jt1 * qd1 + r.jt2 * qd2
        un = vn + etad                              # v_s = (vn + etad) n + s vt t
        ut = r.sig * vt
        out[6] = tip.px
        out[7] = tip.py
        out[8] = -tip.py * qd1 - c.l2 * tip.s12 * qd2
        out[9] = tip.px * qd1 + c.l2 * tip.c12 * qd2
        out[10] = r.nx
        out[11] = r.ny
        out[12] = r.phi + eta
        out[13] = un * r.nx + ut * -r.ny
        out[14] = un * r.ny + ut * r.nx
    return status, i, active, imp, fimp, nopen


class ContactPlant:
    """Fixed-step emulation of the arm + sensor + surface (see the module docstring).

    ``step(tau, duration)`` holds the joint torques constant for ``duration`` (an integer
    multiple of ``dt``); ``outputs()`` gives the exact quantities, ``measure()`` what the
    sensors report (with the optional imperfections).  The substeps run in the compiled
    kernel ``_substeps``.
    """

    def __init__(self, arm: ArmParams, sensor: SensorParams, surface: Surface, *,
                 state: PlantState, friction: FrictionParams | None = None, dt: float = MAX_DT,
                 imperfections: ImperfectionParams | None = None) -> None:
        dt = float(dt)
        if not (math.isfinite(dt) and 0.0 < dt <= MAX_DT * (1.0 + 1e-12)):
            raise ValueError(f"dt = {dt!r} s: the plant step must be in (0, {MAX_DT}] s")
        if not isinstance(surface, Surface):
            raise TypeError(_NOT_A_SURFACE)
        self.arm = arm
        self.sensor = sensor
        self.surface = surface
        self.friction = friction if friction is not None else FrictionParams()
        self.imperfections = SensorImperfections(imperfections)
        self._dt = dt
        self._c = _consts(arm, sensor)
        self._kind = int(surface.kind)
        p = np.empty(_N_P)
        p[:_N_CONSTS] = self._c
        p[_P_GAMMA] = self.friction.coefficient
        p[_P_VEPS] = self.friction.v_eps
        p[_P_DT] = dt
        p[_P_SURFACE:] = [float(v) for v in surface.params]
        self._p = p
        self.reset(state)           # runs the kernel: compiled or loaded now, not in a timed step

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> ContactPlant:
        """Plant configured from a loaded scenario, at its initial condition."""
        state = initial_state_on_surface(scenario.arm, scenario.sensor, scenario.surface,
                                         scenario.task.start_point, scenario.task.initial_force_normal,
                                         scenario.task.elbow)
        return cls(scenario.arm, scenario.sensor, scenario.surface, state=state,
                   friction=scenario.friction, dt=scenario.simulation.dt,
                   imperfections=scenario.imperfections)

    # ----------------------------------------------------------------- state
    @property
    def dt(self) -> float:
        """Integration step (s)."""
        return self._dt

    @property
    def time(self) -> float:
        """Plant time (s): substeps taken times dt, plus the initial time."""
        return self._t0 + self._nsteps * self._dt

    @property
    def state(self) -> PlantState:
        """Exact current state."""
        q1, q2, qd1, qd2, eta, etad = self._xa[:_N_STATE].tolist()
        return PlantState(self.time, (q1, q2), (qd1, qd2), eta, etad)

    def reset(self, state: PlantState) -> None:
        """Set the state (time included), clear the contact history and the imperfections."""
        self._t0 = state.t
        self._nsteps = 0
        p = forward_kinematics(self.arm, state.q)
        active = bool(self.surface.local(float(p[0]), float(p[1]))[0] + state.eta <= 1e-12)
        # the state and its output terms live in _xa; the kernel writes into _xb, which is
        # swapped in on success (a failed call leaves _xa as it was)
        x = np.empty(_N_X)
        x[:_N_STATE] = (state.q[0], state.q[1], state.qdot[0], state.qdot[1], state.eta,
                        state.eta_dot)
        self._xb = np.empty(_N_X)
        _substeps(self._p, self._kind, 0.0, 0.0, 0, x, self._xb, active)     # output terms
        self._xa = self._xb
        self._xb = x
        self._active = active
        self._impulse = 0.0
        self._friction_impulse = 0.0
        self._open_steps = 0
        self._last_duration = math.nan           # no duration validated yet (NaN equals nothing)
        self._last_nsub = 0
        self.imperfections.reset()

    # ------------------------------------------------------------ integration
    def step(self, tau: ArrayLike, duration: float) -> None:
        """Integrate ``duration`` seconds (an integer multiple of dt) with constant torques."""
        # called every joint period: the common argument types take a short path
        tau_type = type(tau)
        if tau_type is np.ndarray and tau.shape == (2,) and tau.dtype == np.float64:  # type: ignore[union-attr]
            t1, t2 = tau.tolist()                                                  # type: ignore[union-attr]
        elif (tau_type is tuple or tau_type is list) and len(tau) == 2:                    # type: ignore[arg-type]
            t1, t2 = float(tau[0]), float(tau[1])                                  # type: ignore[index]
        else:
            t = np.asarray(tau, dtype=float).reshape(-1)
            if t.shape != (2,):
                raise ValueError(f"tau must be 2 finite joint torques (N m), got {tau!r}")
            t1, t2 = float(t[0]), float(t[1])
        if not (math.isfinite(t1) and math.isfinite(t2)):
            raise ValueError(f"tau must be 2 finite joint torques (N m), got {tau!r}")
        if duration == self._last_duration:
            n = self._last_nsub
        else:
            ratio = float(duration) / self._dt
            n = int(round(ratio))
            if n < 0 or abs(ratio - n) > 1e-6:
                raise ValueError(
                    f"duration = {duration!r} s is not a non-negative integer multiple of dt = {self._dt} s"
                )
            self._last_duration, self._last_nsub = float(duration), n
        if n:
            self._advance(t1, t2, n)

    def _advance(self, tau1: float, tau2: float, nsub: int) -> None:
        status, done, active, imp, fimp, nopen = _substeps(self._p, self._kind, tau1, tau2,
                                                           nsub, self._xa, self._xb,
                                                           self._active)
        if status != STEP_OK:
            self._fail(status, done)            # the state is left as it was before this call
        self._xa, self._xb = self._xb, self._xa
        self._active = active
        self._impulse = imp
        self._friction_impulse = fimp
        self._open_steps += nopen
        self._nsteps += nsub

    @property
    def open_steps(self) -> int:
        """Integration steps since the last reset on which the contact was open (lambda = 0:
        the proof mass off the surface or leaving it); a ``step`` call's are the difference.
        Judged at every step, so a lift-off between two joint samples counts even when the
        spring reads > 0 at both of them.  A running count, so a period integrated in several
        ``step`` calls still adds up."""
        return self._open_steps

    def _fail(self, status: int, done: int) -> None:
        t = self.time + done * self._dt
        q1, q2, _, _, eta, _ = self._xb[:_N_STATE].tolist()      # where the kernel stopped
        if status == STEP_NOT_FINITE:
            raise FloatingPointError(
                f"plant state became non-finite near t = {t + self._dt:.6g} s; "
                "check the torques and the parameters"
            )
        if status == STEP_SIG_NONPOSITIVE:
            cause = ValueError(f"sensor deflection eta = {eta:.3g} m reaches the normal field's "
                               "centre of curvature")
        else:   # STEP_NORMAL_UNDEFINED
            cause = normal_undefined(*forward_kinematics(self.arm, (q1, q2)).tolist())
        raise FloatingPointError(
            f"plant integration failed at t = {t:.6g} s ({cause}); the state is "
            "outside the model's range (huge torques or a sensor deflected past the centre of "
            "curvature); check the torques and the parameters"
        ) from cause

    # ------------------------------------------------------------- outputs
    def _values(self) -> list[float]:
        """State then output terms (_OUT_TERMS) as floats; raises where the normal is undefined."""
        v = self._xa.tolist()
        if v[10] != v[10]:                                  # NaN normal
            raise normal_undefined(v[6], v[7])
        return v

    def outputs(self) -> PlantOutputs:
        """Exact plant quantities (see PlantOutputs)."""
        q1, q2, qd1, qd2, eta, etad, px, py, vx, vy, nx, ny, gap, vsx, vsy = self._values()
        lam = self._impulse / self._dt
        ft = self._friction_impulse / self._dt
        fn = self._c.ks * eta
        return _frozen(PlantOutputs, {
            "t": self.time, "q": np.array([q1, q2]), "qdot": np.array([qd1, qd2]), "eta": eta,
            "eta_dot": etad, "tip_position": np.array([px, py]), "tip_velocity": np.array([vx, vy]),
            "sensor_position": np.array([px + eta * nx, py + eta * ny]),
            "sensor_velocity": np.array([vsx, vsy]), "normal": np.array([nx, ny]),
            "tangent": np.array([-ny, nx]), "gap": gap, "in_contact": self._active,
            "contact_force": lam, "friction_force": ft, "normal_force": fn,
            "force": np.array([fn * nx + ft * -ny, fn * ny + ft * nx])})

    def record_values(self) -> tuple[float, float, float, float, float, float, float, float, bool]:
        """What the bench records per joint cycle, without building PlantOutputs: q1, q2,
        qd1, qd2, tip x, tip y, the tip velocity along the tangent, the contact force, in
        contact. The same numbers as outputs() (the tangential velocity by the same numpy
        product, so the same bits)."""
        q1, q2, qd1, qd2, _, _, px, py, vx, vy, nx, ny, _, _, _ = self._values()
        v_t = float(np.array([-ny, nx]) @ np.array([vx, vy]))
        return q1, q2, qd1, qd2, px, py, v_t, self._impulse / self._dt, self._active

    def measure(self) -> SensorReading:
        """Sensor readings at the current time (encoders and force sensor, imperfections applied)."""
        q1, q2, qd1, qd2, eta, _, _, _, _, _, nx, ny, _, _, _ = self._values()
        t = self._t0 + self._nsteps * self._dt
        qm, qdm = self.imperfections.joints(t, (q1, q2), (qd1, qd2))
        fn, ft = self.imperfections.forces(self._c.ks * eta, self._friction_impulse / self._dt)
        return _frozen(SensorReading, {
            "t": t, "q": np.array(qm), "qdot": np.array(qdm),
            "force": np.array([fn * nx + ft * -ny, fn * ny + ft * nx]),
            "normal_force": fn, "tangential_force": ft})

    def energy(self) -> float:
        """Total mechanical energy (kinetic + gravity + spring), J."""
        s = self.state
        return total_energy(self.arm, self.sensor, self.surface, s.x, s.xdot)

    def holding_torque(self) -> Vec:
        """Joint torques that keep the current configuration at rest with the current spring
        compression and no friction: g(q) - J^T (k_s eta n + m_s (1 + eta k) (g_vec.t) t).
        The second term carries the proof mass's tangential weight (zero at the top of a circle)."""
        q1, q2, _, _, eta, _ = self._xa[:_N_STATE].tolist()
        q = (q1, q2)
        p = forward_kinematics(self.arm, q)
        _, nx, ny, k = self.surface.local(float(p[0]), float(p[1]))
        n = np.array([nx, ny])
        t = np.array([-ny, nx])
        g_t = -self.arm.gravity * float(t[1])
        force = self.sensor.stiffness * eta * n + self.sensor.mass * (1.0 + eta * k) * g_t * t
        return gravity_torque(self.arm, q) - jacobian(self.arm, q).T @ force
