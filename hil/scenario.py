"""Scenario files (TOML) -> validated, frozen dataclasses.

A scenario has the sections ``[arm]`` (plant arm), ``[sensor]``, ``[surface]``, ``[friction]``,
``[simulation]``, ``[task]``, ``[controller]`` (with an optional ``[controller.nominal_arm]``:
the controller's nominal arm, same keys as ``[arm]``, each key defaulting to the plant's) and
``[imperfections]``; top-level ``title``/``description`` strings are allowed.  Missing keys take
the paper's values (see ``hil/scenarios/paper_section5.toml``).  Unknown sections or keys, wrong
types and out-of-range values raise ScenarioError naming the key and its valid range.
[controller] keys are named as the drive parameters they set (protocol/parameters.toml) and
[task] keys as the signals they are the set-points of (protocol/signals.toml); a key's earlier
name (``Ts``, ``rho = [..]``, ``torque_saturation``, ...) is refused naming the new one.

``load_scenario(path)`` reads a file, ``parse_scenario(mapping)`` an already-parsed document.
"""
from __future__ import annotations

import math
import sys
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import numpy as np

from hil.plant.arm_dynamics import ArmParams, Elbow, inverse_kinematics
from hil.plant.contact_plant import FrictionParams, SensorParams
from hil.plant.sensor_imperfections import ImperfectionParams
from hil.plant.surface import CircleSurface, LineSurface, SurfaceBase

__all__ = [
    "ScenarioError",
    "SimulationParams",
    "TaskSpec",
    "ControllerSpec",
    "Scenario",
    "DEFAULT_SCENARIO",
    "load_scenario",
    "parse_scenario",
    "drive_joint_ratios",
    "joint_ratio_refusal",
    "with_controller",
]

DEFAULT_SCENARIO = Path(__file__).resolve().parent / "scenarios" / "paper_section5.toml"

_INF = math.inf


class ScenarioError(ValueError):
    """A scenario file or mapping is invalid; the message names the offending key."""


# --------------------------------------------------------------------------- dataclasses
@dataclass(frozen=True)
class SimulationParams:
    """Plant integration settings."""

    dt: float = 1.0e-4


@dataclass(frozen=True)
class TaskSpec:
    """The hybrid task: start, direction and piecewise-constant (held) set-point profiles."""

    duration: float
    start_point: tuple[float, float]
    direction: Literal["ccw", "cw"]
    elbow: Elbow
    initial_force_normal: float
    force_desired_steps: tuple[tuple[float, float], ...]
    velocity_desired_steps: tuple[tuple[float, float], ...]

    def force_desired_at(self, t: float) -> float:
        """Desired normal force (N) at time t (the last step at or before t)."""
        return _held(self.force_desired_steps, t)

    def velocity_desired_at(self, t: float) -> float:
        """Desired tangential speed magnitude (m/s) at time t; the sign is ``direction``."""
        return _held(self.velocity_desired_steps, t)


def _held(steps: tuple[tuple[float, float], ...], t: float) -> float:
    value = steps[0][1]
    for time, v in steps:
        if t >= time:
            value = v
    return value


@dataclass(frozen=True)
class ControllerSpec:
    """Controller settings, carried for the controller (the plant does not use them). Each is
    named as the drive parameter it sets (protocol/parameters.toml), except task_delay (in
    seconds; the drive's task_delay_ticks counts joint periods) and force_integral (false sets
    the integral weights to 0)."""

    ts: float
    joint_ratio: int
    task_delay: float
    rho1: float
    rho2: float
    tau_max1: float
    tau_max2: float
    k_star: float
    curvature_compensation: bool
    force_integral: bool
    nominal_model: Literal["paper", "full"]
    b0_1: float | None
    b0_2: float | None
    nominal_arm: ArmParams
    boundary_layer_margin: float = 1.5
    joint_rate_mapping: bool = False
    force_integral_mode: Literal["model_error", "error"] = "model_error"
    force_integral_weight: float = 0.2
    cont_force_m_d: float = 4.0
    cont_force_d_d: float = 280.0
    cont_velocity_k_p: float = 33.0

    @property
    def joint_period(self) -> float:
        """Period of the joint-level loop, ts / joint_ratio (s)."""
        return self.ts / self.joint_ratio

    @property
    def rho(self) -> tuple[float, float]:
        """(rho1, rho2), N m."""
        return (self.rho1, self.rho2)

    @property
    def tau_max(self) -> tuple[float, float]:
        """(tau_max1, tau_max2), N m."""
        return (self.tau_max1, self.tau_max2)

    @property
    def b0(self) -> tuple[float, float] | None:
        """(b0_1, b0_2), or None: the drive computes B0 from the nominal arm at the start."""
        return None if self.b0_1 is None or self.b0_2 is None else (self.b0_1, self.b0_2)


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario."""

    arm: ArmParams
    sensor: SensorParams
    surface: SurfaceBase
    friction: FrictionParams
    simulation: SimulationParams
    task: TaskSpec
    controller: ControllerSpec
    imperfections: ImperfectionParams
    title: str = ""
    description: str = ""
    source: str = "<mapping>"

    @property
    def nominal_arm(self) -> ArmParams:
        """The controller's nominal arm parameters (the plant's unless overridden)."""
        return self.controller.nominal_arm


# --------------------------------------------------------------------------- key schema
_REQUIRED = object()


@dataclass(frozen=True)
class _Key:
    kind: Literal["float", "int", "bool", "str", "floats", "steps"]
    default: Any = _REQUIRED
    lo: float = -_INF
    hi: float = _INF
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    choices: tuple[str, ...] = ()
    length: int = 0
    optional: bool = False      # may be absent (-> None)

    def range_text(self, name: str) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = "" if self.lo == -_INF else f"{self.lo:g} {'<' if self.lo_open else '<='} "
        hi = "" if self.hi == _INF else f" {'<' if self.hi_open else '<='} {self.hi:g}"
        unit = f" {self.unit}" if self.unit else ""
        what = {"floats": f"each of the {self.length} values of {name}",
                "steps": f"each value of {name}"}.get(self.kind, name)
        return f"{lo}{what}{hi}{unit}" if (lo or hi) else f"{what} any finite number{unit}"


def _f(lo: float = -_INF, hi: float = _INF, unit: str = "", *, default: Any = _REQUIRED,
       lo_open: bool = False, hi_open: bool = False, optional: bool = False) -> _Key:
    return _Key("float", default, lo, hi, lo_open, hi_open, unit, optional=optional)


def _v(n: int, lo: float = -_INF, hi: float = _INF, unit: str = "", *, default: Any = _REQUIRED,
       lo_open: bool = False, optional: bool = False) -> _Key:
    return _Key("floats", default, lo, hi, lo_open, False, unit, length=n, optional=optional)


def _choice(*choices: str, default: Any = _REQUIRED) -> _Key:
    return _Key("str", default, choices=choices)


_ARM_KEYS: dict[str, _Key] = {
    "l1": _f(0.0, 10.0, "m", default=0.5, lo_open=True),
    "l2": _f(0.0, 10.0, "m", default=0.5, lo_open=True),
    "m1": _f(0.0, 1e4, "kg", default=25.0, lo_open=True),
    "m2": _f(0.0, 1e4, "kg", default=13.6, lo_open=True),
    "payload_mass": _f(0.0, 1e3, "kg", default=0.0),
    "joint_viscous": _v(2, 0.0, 1e4, "N m s/rad", default=(0.0, 0.0)),
    "gravity": _f(0.0, 100.0, "m/s^2", default=9.81),
    "com1": _f(0.0, 10.0, "m", default=None, optional=True),
    "com2": _f(0.0, 10.0, "m", default=None, optional=True),
    "inertia1": _f(0.0, 1e4, "kg m^2", default=None, optional=True),
    "inertia2": _f(0.0, 1e4, "kg m^2", default=None, optional=True),
}
_SENSOR_KEYS = {
    "mass": _f(0.0, 100.0, "kg", default=0.025, lo_open=True),
    "stiffness": _f(0.0, 1e9, "N/m", default=1.0e4, lo_open=True),
    "damping": _f(0.0, 1e7, "N s/m", default=22.13),
}
_CIRCLE_KEYS = {
    "type": _choice("circle", "line", default="circle"),
    "centre": _v(2, -100.0, 100.0, "m", default=(0.5, 0.0)),
    "radius": _f(0.0, 100.0, "m", default=0.3, lo_open=True),
    "side": _choice("outside", "inside", default="outside"),
}
_LINE_KEYS = {
    "type": _choice("circle", "line", default="circle"),
    "point": _v(2, -100.0, 100.0, "m"),
    "normal": _v(2, -1e6, 1e6),
}
_FRICTION_KEYS = {
    "coefficient": _f(0.0, 2.0, default=0.2),
    "v_eps": _f(0.0, 1.0, "m/s", default=1.0e-3, lo_open=True),
}
# The plant's step: below 1 us a run takes over 100 times as long as at the default 1e-4 s
# (which resolves the paper's sensor, 632 rad/s), and 1e-9 s never ends in practice.
_SIMULATION_KEYS = {"dt": _f(1.0e-6, 1.0e-4, "s", default=1.0e-4)}
# The longest run the bench takes: the longest task (3600 s) at the default step.
MAX_PLANT_STEPS = 36_000_000
_TASK_KEYS = {
    "duration": _f(0.0, 3600.0, "s", default=1.5, lo_open=True),
    "start_point": _v(2, -100.0, 100.0, "m", default=(0.5, 0.3)),
    "direction": _choice("ccw", "cw", default="ccw"),
    "elbow": _choice("up", "down", default="up"),
    "initial_force_normal": _f(0.0, 1e4, "N", default=10.0),
    "force_desired_steps": _Key("steps", ((0.0, 10.0), (0.4, 20.0)), 0.0, 1e4, unit="N"),
    "velocity_desired_steps": _Key("steps", ((0.0, 0.2), (1.0, 0.4)), 0.0, 10.0, unit="m/s"),
}
# Named as the drive's parameters (protocol/parameters.toml; tests/protocol/
# test_signal_names.py checks it), except CONTROLLER_ONLY_KEYS.
_CONTROLLER_KEYS = {
    "ts": _f(0.0, 1.0, "s", default=0.01, lo_open=True),
    "joint_ratio": _Key("int", 10, 1),   # and what a drive accepts: joint_ratio_refusal()
    "task_delay": _f(0.0, 1.0, "s", default=0.01),
    "rho1": _f(0.0, 1e5, "N m", default=100.0, lo_open=True),
    "rho2": _f(0.0, 1e5, "N m", default=100.0, lo_open=True),
    "tau_max1": _f(0.0, 1e5, "N m", default=500.0, lo_open=True),
    "tau_max2": _f(0.0, 1e5, "N m", default=500.0, lo_open=True),
    "k_star": _f(0.0, 1e9, "N/m", default=1.0e4, lo_open=True),
    "curvature_compensation": _Key("bool", False),
    "force_integral": _Key("bool", True),
    "nominal_model": _choice("paper", "full", default="paper"),
    "b0_1": _f(0.0, 1e4, "kg m^2", default=None, lo_open=True, optional=True),
    "b0_2": _f(0.0, 1e4, "kg m^2", default=None, lo_open=True, optional=True),
    "boundary_layer_margin": _f(0.0, 100.0, default=1.5),
    "joint_rate_mapping": _Key("bool", False),
    "force_integral_mode": _choice("model_error", "error", default="model_error"),
    "force_integral_weight": _f(0.0, 2.0, default=0.2),
    "cont_force_m_d": _f(0.0, 1e4, "kg", default=4.0, lo_open=True),
    "cont_force_d_d": _f(0.0, 1e6, "N s/m", default=280.0),
    "cont_velocity_k_p": _f(0.0, 1e4, "1/s", default=33.0),
}
# [controller] keys that are no drive parameter: task_delay is in seconds (the drive's
# task_delay_ticks counts joint periods), force_integral switches both integral weights off.
CONTROLLER_ONLY_KEYS = ("task_delay", "force_integral")
# Keys of earlier scenario files, and what they are called now (the drive parameter's name).
RENAMED_KEYS: dict[str, dict[str, str]] = {
    "controller": {
        "Ts": "ts = <s>",
        "rho": "rho1 = <N m> and rho2 = <N m> (one number each)",
        "torque_saturation": "tau_max1 = <N m> and tau_max2 = <N m> (one number each)",
        "b0_diagonal": "b0_1 = <kg m^2> and b0_2 = <kg m^2> (one number each)",
        "continuous_m_d": "cont_force_m_d",
        "continuous_d_d": "cont_force_d_d",
        "continuous_velocity_gain": "cont_velocity_k_p",
    },
    "task": {
        "normal_force_steps": "force_desired_steps",
        "tangential_speed_steps": "velocity_desired_steps",
        "initial_normal_force": "initial_force_normal",
    },
}
_IMPERFECTION_KEYS = {
    "encoder_counts_per_rev": _Key("int", 0, 0, 2**31),
    "velocity_measurement": _choice("exact", "encoder_difference", default="exact"),
    "velocity_quantum": _f(0.0, 100.0, "rad/s", default=0.0),
    "force_noise_std": _f(0.0, 1e3, "N", default=0.0),
    "force_offset": _v(2, -1e3, 1e3, "N", default=(0.0, 0.0)),
    "seed": _Key("int", 0, 0, 2**63 - 1),
}
_SECTIONS = ("arm", "sensor", "surface", "friction", "simulation", "task", "controller",
             "imperfections")
_TOP_STRINGS = ("title", "description")


# --------------------------------------------------------------------------- validation
@lru_cache(maxsize=1)
def drive_joint_ratios() -> tuple[int, ...]:
    """The joint ratios a drive accepts (hdc_params_validate, firmware/drive/param_service.c):
    its parameter table's range, read from protocol/parameters.toml (the source of the
    firmware's generated table), and divisors of the SYNC cycle wrap (protocol/hdc.dbc), so that
    task cycles stay aligned across it. The core alone (hdc_config_validate) would take up to
    1000; the drive is what runs, on the bench as on a board."""
    from protocol.dbc import SYNC_MODULUS            # cantools: only when a ratio is checked
    from protocol.parameter_table import load_parameters
    spec = next(p for p in load_parameters() if p.name == "joint_ratio")
    return tuple(r for r in range(int(spec.min), int(spec.max) + 1) if SYNC_MODULUS % r == 0)


def joint_ratio_refusal(ratio: int) -> str | None:
    """Why a drive refuses ``ratio`` joint ticks per task tick, naming what it accepts (None:
    accepted)."""
    ok = drive_joint_ratios()
    if ratio in ok:
        return None
    from protocol.dbc import SYNC_MODULUS
    return (f"joint_ratio = {ratio!r} is refused by the drive: it accepts {ok[0]} <= joint_ratio "
            f"<= {ok[-1]} dividing {SYNC_MODULUS} (the SYNC cycle wrap), i.e. one of "
            + ", ".join(map(str, ok)))


def _in_range(key: _Key, x: float) -> bool:
    lo_ok = x > key.lo if key.lo_open else x >= key.lo
    hi_ok = x < key.hi if key.hi_open else x <= key.hi
    return math.isfinite(x) and lo_ok and hi_ok


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where} = {value!r} must be a number")
    return float(value)


def _convert(where: str, name: str, key: _Key, value: Any) -> Any:
    bad_range = f"{where} = {value!r} is out of range; valid: {key.range_text(name)}"
    if key.kind == "float":
        x = _number(where, value)
        if not _in_range(key, x):
            raise ScenarioError(bad_range)
        return x
    if key.kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where} = {value!r} must be an integer")
        if not _in_range(key, float(value)):
            raise ScenarioError(bad_range)
        return int(value)
    if key.kind == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(f"{where} = {value!r} must be true or false")
        return value
    if key.kind == "str":
        if value not in key.choices:
            raise ScenarioError(f"{where} = {value!r} is not allowed; valid: {key.range_text(name)}")
        return value
    if key.kind == "floats":
        if not isinstance(value, (list, tuple)) or len(value) != key.length:
            raise ScenarioError(f"{where} = {value!r} must be a list of {key.length} numbers")
        xs = tuple(_number(f"{where}[{i}]", v) for i, v in enumerate(value))
        if not all(_in_range(key, x) for x in xs):
            raise ScenarioError(bad_range)
        return xs
    # steps: [[time, value], ...], first time 0, strictly increasing
    if not isinstance(value, (list, tuple)) or not value:
        raise ScenarioError(f"{where} = {value!r} must be a non-empty list of [time, value] pairs")
    steps = []
    for i, pair in enumerate(value):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise ScenarioError(f"{where}[{i}] = {pair!r} must be a [time, value] pair")
        time = _number(f"{where}[{i}][0]", pair[0])
        v = _number(f"{where}[{i}][1]", pair[1])
        if not _in_range(key, v):
            raise ScenarioError(f"{where}[{i}] value {v!r} is out of range; valid: {key.range_text(name)}")
        steps.append((time, v))
    times = [s[0] for s in steps]
    if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:])) or not all(map(math.isfinite, times)):
        raise ScenarioError(f"{where}: step times {times} must start at 0 and strictly increase")
    return tuple(steps)


def _refuse_renamed(label: str, section: str, unknown: list[str]) -> None:
    """A ScenarioError naming the new key when one of `unknown` is a key's earlier name."""
    renamed = RENAMED_KEYS.get(section, {})
    old = next((k for k in unknown if k in renamed), None)
    if old is not None:
        source = ("the drive parameter's name, protocol/parameters.toml" if section == "controller"
                  else "the signal's name, protocol/signals.toml")
        raise ScenarioError(f"{label}: {old!r} is now called {renamed[old]} ({source}): "
                            "rename it in the file")


def _section(doc: Mapping[str, Any], name: str, keys: Mapping[str, _Key],
             subtables: tuple[str, ...] = ()) -> dict[str, Any]:
    label = f"[{name}]"
    table = doc.get(name.split(".")[-1], {})
    if not isinstance(table, Mapping):
        raise ScenarioError(f"{label} must be a table, got {table!r}")
    unknown = [k for k in table if k not in keys and k not in subtables]
    _refuse_renamed(label, name, unknown)
    if unknown:
        valid = ", ".join(list(keys) + [f"[{name}.{s}]" for s in subtables])
        raise ScenarioError(f"{label}: unknown key {unknown[0]!r}; valid keys: {valid}")
    out: dict[str, Any] = {}
    for k, spec in keys.items():
        if k in table:
            out[k] = _convert(f"{label} {k}", k, spec, table[k])
        elif spec.default is _REQUIRED:
            raise ScenarioError(f"{label}: missing key {k!r} ({spec.range_text(k)})")
        else:
            out[k] = spec.default
    return out


def _arm(values: dict[str, Any], label: str) -> ArmParams:
    for i, (com, length) in enumerate((("com1", "l1"), ("com2", "l2")), start=1):
        if values[com] is not None and values[com] > values[length]:
            raise ScenarioError(f"{label} {com} = {values[com]!r} must not exceed l{i} = {values[length]!r}")
    try:
        return ArmParams(**values)
    except ValueError as exc:  # pragma: no cover - ranges are checked above
        raise ScenarioError(f"{label}: {exc}") from exc


def _surface(doc: Mapping[str, Any]) -> SurfaceBase:
    table = doc.get("surface", {})
    if not isinstance(table, Mapping):
        raise ScenarioError(f"[surface] must be a table, got {table!r}")
    kind = _convert("[surface] type", "type", _CIRCLE_KEYS["type"], table.get("type", "circle"))
    if kind == "circle":
        v = _section(doc, "surface", _CIRCLE_KEYS)
        return CircleSurface(centre=v["centre"], radius=v["radius"], side=v["side"])
    v = _section(doc, "surface", _LINE_KEYS)
    if math.hypot(*v["normal"]) < 1e-12:
        raise ScenarioError(f"[surface] normal = {list(v['normal'])} must be a non-zero vector")
    return LineSurface(point=v["point"], normal_vector=v["normal"])


def _multiple(a: float, b: float) -> bool:
    r = a / b
    return abs(r - round(r)) <= 1e-6 * max(1.0, r)


def _cross_checks(arm: ArmParams, sensor: SensorParams, surface: SurfaceBase,
                  sim: SimulationParams, task: TaskSpec, ctrl: ControllerSpec) -> None:
    why = joint_ratio_refusal(ctrl.joint_ratio)
    if why is not None:
        raise ScenarioError(f"[controller] {why}: set joint_ratio to one of them")
    if (ctrl.b0_1 is None) != (ctrl.b0_2 is None):
        raise ScenarioError("[controller] b0_1 and b0_2 go together: give both (the nominal "
                            "inertias of the two joints, kg m^2) or neither (the drive's B0 of "
                            "the nominal arm at the start point)")
    dt = sim.dt
    steps = task.duration / dt
    if steps > MAX_PLANT_STEPS:
        raise ScenarioError(
            f"[task] duration = {task.duration!r} s at [simulation] dt = {dt!r} s is {steps:.3g} "
            f"plant steps; at most {MAX_PLANT_STEPS:,} (3600 s at dt = 1e-4 s): shorten the "
            f"task to <= {MAX_PLANT_STEPS * dt:g} s or raise dt")
    for label, value in (("[task] duration", task.duration), ("[controller] task_delay", ctrl.task_delay),
                         ("[controller] ts / joint_ratio", ctrl.joint_period)):
        if not _multiple(value, dt):
            raise ScenarioError(f"{label} = {value!r} s must be an integer multiple of [simulation] dt = {dt!r} s")
    for label, steps in (("force_desired_steps", task.force_desired_steps),
                         ("velocity_desired_steps", task.velocity_desired_steps)):
        if steps[-1][0] > task.duration:
            raise ScenarioError(f"[task] {label}: step time {steps[-1][0]!r} s is after duration = {task.duration!r} s")
    sp = np.array(task.start_point)
    phi = surface.signed_distance(sp)
    if abs(phi) > 1e-6:
        raise ScenarioError(
            f"[task] start_point = {list(task.start_point)} is {phi:.4g} m off the surface of [surface]; "
            "put it on the surface (tolerance 1e-6 m)")
    tip = sp - (task.initial_force_normal / sensor.stiffness) * surface.normal(sp)
    try:
        inverse_kinematics(arm, tip, task.elbow)
    except ValueError as exc:
        raise ScenarioError(f"[task] start_point = {list(task.start_point)}: {exc}") from exc


def parse_scenario(doc: Mapping[str, Any], source: str = "<mapping>") -> Scenario:
    """Validate a parsed TOML document (a mapping) and build the Scenario."""
    try:
        return _parse(doc, source)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None


def _parse(doc: Mapping[str, Any], source: str) -> Scenario:
    unknown = [k for k in doc if k not in _SECTIONS and k not in _TOP_STRINGS]
    if unknown:
        raise ScenarioError(f"unknown section or key {unknown[0]!r}; valid sections: "
                            + ", ".join(f"[{s}]" for s in _SECTIONS) + "; top-level keys: title, description")
    for k in _TOP_STRINGS:
        if k in doc and not isinstance(doc[k], str):
            raise ScenarioError(f"{k} = {doc[k]!r} must be a string")
    arm_values = _section(doc, "arm", _ARM_KEYS)
    arm = _arm(arm_values, "[arm]")
    sensor = SensorParams(**_section(doc, "sensor", _SENSOR_KEYS))
    surface = _surface(doc)
    friction = FrictionParams(**_section(doc, "friction", _FRICTION_KEYS))
    sim = SimulationParams(**_section(doc, "simulation", _SIMULATION_KEYS))
    t = _section(doc, "task", _TASK_KEYS)
    task = TaskSpec(duration=t["duration"], start_point=t["start_point"], direction=t["direction"],
                    elbow=t["elbow"], initial_force_normal=t["initial_force_normal"],
                    force_desired_steps=t["force_desired_steps"],
                    velocity_desired_steps=t["velocity_desired_steps"])
    c = _section(doc, "controller", _CONTROLLER_KEYS, subtables=("nominal_arm",))
    ctrl_table = doc.get("controller", {})
    nominal_keys = {k: _Key(**{**spec.__dict__, "default": arm_values[k]}) for k, spec in _ARM_KEYS.items()}
    nominal = _arm(_section(ctrl_table, "controller.nominal_arm", nominal_keys), "[controller.nominal_arm]")
    ctrl = ControllerSpec(nominal_arm=nominal, **c)
    imp = ImperfectionParams(**_section(doc, "imperfections", _IMPERFECTION_KEYS))
    _cross_checks(arm, sensor, surface, sim, task, ctrl)
    return Scenario(arm=arm, sensor=sensor, surface=surface, friction=friction, simulation=sim,
                    task=task, controller=ctrl, imperfections=imp, title=doc.get("title", ""),
                    description=doc.get("description", ""), source=source)


def with_controller(scenario: Scenario, settings: Mapping[str, Any]) -> Scenario:
    """The scenario with some [controller] keys set otherwise, each checked as in a scenario
    file (type, range) and the whole scenario cross-checked again."""
    label = "[controller]"
    unknown = [k for k in settings if k not in _CONTROLLER_KEYS]
    _refuse_renamed(label, "controller", unknown)
    if unknown:
        raise ScenarioError(f"{label}: unknown key {unknown[0]!r}; valid keys: "
                            + ", ".join(_CONTROLLER_KEYS))
    values = {k: _convert(f"{label} {k}", k, _CONTROLLER_KEYS[k], v) for k, v in settings.items()}
    ctrl = replace(scenario.controller, **values)
    _cross_checks(scenario.arm, scenario.sensor, scenario.surface, scenario.simulation,
                  scenario.task, ctrl)
    return replace(scenario, controller=ctrl)


def load_scenario(path: str | Path = DEFAULT_SCENARIO) -> Scenario:
    """Read and validate a scenario TOML file (default: the paper's Section 5 set-up). A file
    read before and unchanged since (same size and modification time) is not parsed again:
    the console and its loopback bench both load the task (a Scenario is immutable)."""
    path = Path(path)
    try:
        st = path.stat()
    except OSError:
        return _load_scenario(path)          # _load_scenario says what is wrong
    return _cached_scenario(path.resolve(), st.st_mtime_ns, st.st_size, str(path))


@lru_cache(maxsize=8)
def _cached_scenario(resolved: Path, mtime_ns: int, size: int, shown: str) -> Scenario:
    return _load_scenario(Path(shown))


def _load_scenario(path: Path) -> Scenario:
    try:
        with path.open("rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise ScenarioError(f"scenario file {str(path)!r} not found") from None
    except IsADirectoryError:
        raise ScenarioError(f"{path} is a directory: give a scenario .toml file (e.g. "
                            f"{DEFAULT_SCENARIO.name} in hil/scenarios)") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a text file (the byte at offset {exc.start} is not "
                            "UTF-8); a scenario is TOML text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return parse_scenario(doc, source=str(path))


def load_scenario_for(program: str, path: str | Path) -> Scenario:
    """load_scenario for a command line: a file that cannot be used is one line on stderr
    naming what is wrong, and exit code 2 (no traceback)."""
    try:
        return load_scenario(path)
    except ScenarioError as e:
        print(f"{program}: {e}", file=sys.stderr)
        raise SystemExit(2) from None
