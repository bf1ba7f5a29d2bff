"""The inputs a campaign may vary, by name, and how each lands in a run.

    arm.m1 / m2 / l1 / l2 / payload_mass / gravity / joint_viscous   the plant's arm; the
        controller keeps the scenario's (its nominal model), as in the paper's robustness test
    sensor.mass / stiffness / damping            the force sensor (plant)
    friction.coefficient / v_eps                 Coulomb friction at the contact (plant)
    surface.radius / centre_offset_x / centre_offset_y
        the true surface; the controller keeps the scenario's surface model, so these are
        geometric model errors; the task starts at the true surface's point nearest the
        scenario's start point
    imperfections.force_noise_std / force_bias_normal / force_bias_tangential /
        velocity_quantum / encoder_counts_per_rev                  sensor imperfections
    controller.<key>   a [controller] key of the scenario (rho1, rho2, tau_max1, ...: the drive
                       parameters' names); controller.rho and controller.tau_max set both joints
    param.<name>       a writable parameter of protocol/parameters.toml, written into the
                       drive's configuration with the drive's own checks (hdc_params_write)
    wire.<fault>.<FRAME>   the rate of one fault kind of hil.bench.wire_faults (drop, late,
                       duplicate, replay, corrupt, reorder) on one frame of the DBC, from RUNNING
    wire.measurement_delay_cycles   the sensors' latency: from the first frame on, the
                       measurement frames (JOINT1/2_MEAS, FORCE_MEAS) carry readings this many
                       joint cycles old, each in its own cycle's E2E header
                       (hil.bench.wire_faults); a frame held late on the wire is a different
                       fault, wire.late.<FRAME>, which the drive refuses
    wire.glitch.<FRAME>.<signal>   one E2E-valid frame of FRAME with `signal` offset by the
                       value (hil.bench.wire_faults, issue 17), at joint cycle
                       wire.glitch_cycle of the task (default 300, t = 0.3 s; a frame not
                       sent every cycle: the first at or after it), for wire.glitch_frames
                       frames of its id (default 1)"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import tomllib

from protocol.parameter_table import ParamSpec, load_parameters

from hil.scenario import Scenario, parse_scenario

ARM_KEYS = ("m1", "m2", "l1", "l2", "payload_mass", "gravity", "joint_viscous")
SENSOR_KEYS = ("mass", "stiffness", "damping")
FRICTION_KEYS = ("coefficient", "v_eps")
SURFACE_KEYS = ("radius", "centre_offset_x", "centre_offset_y")
IMPERFECTION_KEYS = ("force_noise_std", "force_bias_normal", "force_bias_tangential",
                     "velocity_quantum", "encoder_counts_per_rev")
CONTROLLER_KEYS = ("task_delay", "rho", "rho1", "rho2", "tau_max", "tau_max1", "tau_max2",
                   "k_star", "boundary_layer_margin", "force_integral_weight", "cont_force_m_d",
                   "cont_force_d_d", "cont_velocity_k_p", "joint_ratio")
# The inputs that set a key of both joints at once: controller.rho is rho1 and rho2.
BOTH_JOINTS = ("rho", "tau_max")
# Earlier names of controller inputs (the scenario's earlier keys) and their names now.
RENAMED_CONTROLLER_KEYS = {"rho_1": "rho1", "rho_2": "rho2", "torque_saturation": "tau_max",
                           "continuous_m_d": "cont_force_m_d", "continuous_d_d": "cont_force_d_d",
                           "continuous_velocity_gain": "cont_velocity_k_p"}
FAMILIES = {"arm": ARM_KEYS, "sensor": SENSOR_KEYS, "friction": FRICTION_KEYS,
            "surface": SURFACE_KEYS, "imperfections": IMPERFECTION_KEYS,
            "controller": CONTROLLER_KEYS}


@lru_cache(maxsize=1)
def writable_parameters() -> dict[str, ParamSpec]:
    return {p.name: p for p in load_parameters() if not p.read_only}


def _wire_kinds() -> tuple[str, ...]:
    from hil.bench.wire_faults import FAULT_KINDS
    return tuple(FAULT_KINDS)


def _bench_frames() -> tuple[str, ...]:
    from hil.bench.wire_faults import frame_names
    return frame_names()


def check_input_name(name: str) -> None:
    """ValueError naming what is allowed when `name` is not an input this builder knows."""
    family, _, key = name.partition(".")
    if family in FAMILIES:
        if family == "controller" and key in RENAMED_CONTROLLER_KEYS:
            raise ValueError(f"{name!r} is now controller.{RENAMED_CONTROLLER_KEYS[key]} (the "
                             "drive parameter's name, as the scenario's [controller] key)")
        if key not in FAMILIES[family]:
            raise ValueError(f"{name!r}: {family}.<key> takes {', '.join(FAMILIES[family])}")
        return
    if family == "param":
        if key not in writable_parameters():
            raise ValueError(f"{name!r}: param.<name> takes a writable parameter of "
                             f"protocol/parameters.toml: {', '.join(sorted(writable_parameters()))}")
        return
    if family == "wire":
        if key in ("measurement_delay_cycles", "glitch_cycle", "glitch_frames"):
            return
        if key.startswith("glitch."):
            _, _, rest = key.partition(".")
            frame, _, signal = rest.partition(".")
            if frame not in _bench_frames():
                raise ValueError(f"{name!r}: wire.glitch.<FRAME>.<signal> takes a frame of "
                                 f"{', '.join(_bench_frames())}")
            from hil.bench.wire_faults import _glitch
            _glitch(name, {"frame": frame, "signal": signal, "cycle": 0})
            return
        kind, _, frame = key.partition(".")
        if kind not in _wire_kinds() or frame not in _bench_frames():
            raise ValueError(f"{name!r}: wire.<fault>.<FRAME> takes a fault of "
                             f"{', '.join(_wire_kinds())} and a frame of "
                             f"{', '.join(_bench_frames())}; or wire.measurement_delay_cycles, "
                             "wire.glitch.<FRAME>.<signal>, wire.glitch_cycle, "
                             "wire.glitch_frames")
        return
    raise ValueError(f"{name!r}: an input is one of " + ", ".join(f"{f}.<key>" for f in FAMILIES)
                     + ", param.<name>, wire.<...>")


@lru_cache(maxsize=8)
def scenario_document(path: Path) -> dict[str, Any]:
    """The scenario file as TOML data (each sample edits a deep copy), checked once."""
    doc = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    parse_scenario(doc, str(path))
    return doc


@dataclass
class RunInputs:
    """One sample's run: the plant-and-world scenario, the controller's surface model, the
    parameter writes and the wire's impairments."""

    scenario: Scenario
    model_scenario: Scenario               # what the controller is told (nominal surface)
    params: dict[str, float] = field(default_factory=dict)
    wire: dict[str, Any] = field(default_factory=dict)


def _set(doc: dict[str, Any], section: str, key: str, value: Any) -> None:
    doc.setdefault(section, {})[key] = value


def nominal_values(path: Path, names: list[str], config_value: Any = None) -> dict[str, float]:
    """Each input's value in the scenario (what `scale` multiplies). param.* inputs read the
    drive's configuration for the scenario (config_value(name) -> float)."""
    doc = scenario_document(path)
    base = parse_scenario(doc, str(path))
    out: dict[str, float] = {}
    for name in names:
        family, _, key = name.partition(".")
        if family == "arm":
            v = getattr(base.arm, key)
            out[name] = float(v[0] if key == "joint_viscous" else v)
        elif family in ("sensor", "friction"):
            out[name] = float(getattr(getattr(base, family), key))
        elif family == "surface":
            out[name] = float(base.surface.radius) if key == "radius" else 0.0
        elif family == "imperfections":
            imp = base.imperfections
            out[name] = {"force_bias_normal": float(imp.force_offset[0]),
                         "force_bias_tangential": float(imp.force_offset[1])}.get(
                key, float(getattr(imp, key, 0.0)))
        elif family == "controller":
            c = base.controller
            out[name] = float(getattr(c, key)[0] if key in BOTH_JOINTS else getattr(c, key))
        elif family == "param":
            out[name] = float(config_value(key)) if config_value else writable_parameters()[key].default
        else:
            out[name] = 0.0
    return out


def build_run(path: Path, values: dict[str, float], seed: int) -> RunInputs:
    """The scenario and the drive settings of one sample; ScenarioError when the drawn values
    make an invalid scenario (the sample is then recorded as failed, with that message)."""
    doc = copy.deepcopy(scenario_document(path))
    base = parse_scenario(doc, str(path))
    # the controller's nominal arm stays the scenario's while the plant's arm varies
    doc.setdefault("controller", {}).setdefault("nominal_arm", dict(doc.get("arm", {})))
    _set(doc, "imperfections", "seed", seed)
    params: dict[str, float] = {}
    wire: dict[str, Any] = {}
    centre_offset = [0.0, 0.0]
    radius = None
    glitches: list[dict[str, Any]] = []
    glitch_at: dict[str, int] = {}
    for name, value in values.items():
        family, _, key = name.partition(".")
        if family == "arm":
            _set(doc, "arm", key, [value, value] if key == "joint_viscous" else value)
        elif family in ("sensor", "friction"):
            _set(doc, family, key, value)
        elif family == "surface":
            if key == "radius":
                radius = value
            else:
                centre_offset["xy".index(key[-1])] = value
        elif family == "imperfections":
            if key.startswith("force_bias_"):
                offset = list(doc.get("imperfections", {}).get("force_offset", [0.0, 0.0]))
                offset[0 if key.endswith("normal") else 1] = value
                _set(doc, "imperfections", "force_offset", offset)
            else:
                _set(doc, "imperfections", key,
                     int(round(value)) if key == "encoder_counts_per_rev" else value)
        elif family == "controller":
            if key in BOTH_JOINTS:
                _set(doc, "controller", f"{key}1", value)
                _set(doc, "controller", f"{key}2", value)
            else:
                _set(doc, "controller", key, int(round(value)) if key == "joint_ratio" else value)
        elif family == "param":
            params[key] = value
        elif family == "wire":
            if key == "measurement_delay_cycles":
                wire.update(measurement_delay_cycles=int(round(value)),
                            delay_frames=["JOINT1_MEAS", "JOINT2_MEAS"])
            elif key in ("glitch_cycle", "glitch_frames"):
                glitch_at[key] = int(round(value))
            elif key.startswith("glitch."):
                frame, _, signal = key.partition(".")[2].partition(".")
                glitches.append({"frame": frame, "signal": signal, "offset": value})
            else:
                kind, _, frame = key.partition(".")
                wire.setdefault(kind, {})[frame] = value
    model = parse_scenario(doc, f"{path} (sample)")
    scenario = model
    if radius is not None or centre_offset != [0.0, 0.0]:
        scenario = parse_scenario(_moved_surface(doc, base, radius, centre_offset),
                                  f"{path} (sample)")
    if glitches:
        wire["glitch"] = [{**g, "cycle": glitch_at.get("glitch_cycle", 300),
                           "frames": glitch_at.get("glitch_frames", 1)} for g in glitches]
    if wire:
        wire["seed"] = seed
        # a latency is there from the first frame; lost or bad frames only once the task runs
        # (during the pre-roll they would only keep the drive from arming)
        only_delay = set(wire) <= {"measurement_delay_cycles", "delay_frames", "seed"}
        wire["active_from"] = "first_frame" if only_delay else "running"
    return RunInputs(scenario=scenario, model_scenario=model, params=params, wire=wire)


def _moved_surface(doc: dict[str, Any], base: Scenario, radius: float | None,
                   offset: list[float]) -> dict[str, Any]:
    """The document with the true surface moved, the start point on it."""
    surf = doc.get("surface", {})
    if surf.get("type", "circle") != "circle":
        raise ValueError("surface.* inputs need a circle surface in the scenario")
    cx, cy = base.surface.centre
    r = base.surface.radius if radius is None else radius
    sx, sy = base.task.start_point
    nx, ny = cx + offset[0], cy + offset[1]
    moved = copy.deepcopy(doc)
    moved["surface"] = {**surf, "centre": [nx, ny], "radius": r}
    # the point of the new circle nearest the scenario's start point
    dx, dy = sx - nx, sy - ny
    d = math.hypot(dx, dy) or 1.0
    moved["task"] = {**moved.get("task", {}), "start_point": [nx + r * dx / d, ny + r * dy / d]}
    return moved
