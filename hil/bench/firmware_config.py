"""The firmware's configuration for a bench run: the scenario's [controller] section mapped
onto the core's hdc_config (firmware/core/include/hdc/config.h).

Start from the firmware's own paper defaults (so every gain is derived the way the drive
derives it), apply the scenario, then re-derive the gains that depend on what changed."""
from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

import drivecore

from hil.plant.arm_dynamics import inverse_kinematics
from hil.scenario import Scenario, ScenarioError, joint_ratio_refusal, with_controller

TaskLaw = Literal["deadbeat", "continuous"]


class BenchConfigError(ValueError):
    """The scenario asks for something the firmware refuses; the message says what."""


# what the bench and the drive must share: a run variant cannot set them for the drive alone
_BENCH_SHARED = ("ts", "joint_ratio", "task_delay")


@dataclass(frozen=True)
class RunVariant:
    """What distinguishes the runs of one scenario (the paper's Figs. 6-8 and Fig. 9, and the
    dead-beat laws read literally)."""

    name: str
    law: TaskLaw = "deadbeat"
    task_delay: float | None = None  # s; None: the scenario's
    # [controller] keys this run sets over the scenario's, as (key, value) pairs (a mapping is
    # taken and stored as sorted pairs, so a variant stays hashable)
    controller: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        pairs = self.controller
        items = pairs.items() if isinstance(pairs, Mapping) else pairs
        object.__setattr__(self, "controller", tuple(sorted((str(k), v) for k, v in items)))
        shared = [k for k, _ in self.controller if k in _BENCH_SHARED]
        if shared:
            raise ValueError(f"RunVariant {self.name!r}: {shared[0]} is the bench's as much as the "
                             "drive's: set it in the scenario's [controller] (task_delay: the "
                             "variant's task_delay field)")

    def applied_to(self, scenario: Scenario) -> Scenario:
        """The scenario with this run's controller settings (checked like a scenario file's)."""
        if not self.controller:
            return scenario
        try:
            return with_controller(scenario, dict(self.controller))
        except ScenarioError as e:
            raise BenchConfigError(f"run {self.name!r}: {e}") from None


def start_configuration(scenario: Scenario) -> np.ndarray:
    """Joint angles at the task's start point (the tip on the surface, preload not included)."""
    return np.asarray(inverse_kinematics(scenario.nominal_arm, scenario.task.start_point,
                                         scenario.task.elbow), dtype=float)


def firmware_config(fw: drivecore.Firmware, scenario: Scenario, variant: RunVariant) -> Any:
    """A validated hdc_config (cffi object) for the scenario and run variant (its controller
    settings applied to the scenario's)."""
    ffi, lib = fw.ffi, fw.lib
    scenario = variant.applied_to(scenario)
    c = scenario.controller
    cfg = ffi.new("hdc_config *")
    lib.hdc_config_paper_defaults(cfg)

    cfg.ts = c.ts
    if not 0 < c.joint_ratio <= 0xFFFF:   # hdc_config.joint_ratio is 16 bits: cffi would raise
        raise BenchConfigError(joint_ratio_refusal(c.joint_ratio) or
                               f"joint_ratio = {c.joint_ratio} does not fit the firmware")
    cfg.joint_ratio = c.joint_ratio
    delay = c.task_delay if variant.task_delay is None else variant.task_delay
    ticks = delay / c.joint_period
    if abs(ticks - round(ticks)) > 1e-6:
        raise BenchConfigError(f"task delay {delay} s is not a whole number of joint periods "
                               f"({c.joint_period} s)")
    cfg.task_delay_ticks = int(round(ticks))

    arm = scenario.nominal_arm
    if any(v is not None for v in (arm.com1, arm.com2, arm.inertia1, arm.inertia2)):
        raise BenchConfigError("the firmware's nominal arm has uniform rods: remove com1/com2/"
                               "inertia1/inertia2 from [controller.nominal_arm]")
    cfg.arm.length[0], cfg.arm.length[1] = arm.l1, arm.l2
    cfg.arm.mass[0], cfg.arm.mass[1] = arm.m1, arm.m2
    cfg.arm.payload_mass = arm.payload_mass
    cfg.arm.gravity = arm.gravity

    surf = scenario.surface
    kind = type(surf).__name__
    if kind == "CircleSurface":
        cfg.surface.kind = lib.HDC_SURFACE_CIRCLE
        cfg.surface.centre[0], cfg.surface.centre[1] = surf.centre
        cfg.surface.radius = surf.radius
        cfg.surface.side = lib.HDC_SIDE_OUTSIDE if surf.side == "outside" else lib.HDC_SIDE_INSIDE
    elif kind == "LineSurface":
        cfg.surface.kind = lib.HDC_SURFACE_LINE
        cfg.surface.point[0], cfg.surface.point[1] = surf.point
        cfg.surface.normal[0], cfg.surface.normal[1] = surf.normal_vector
    else:
        raise BenchConfigError(f"the firmware has no surface model for {kind}")

    cfg.law = lib.HDC_LAW_DEADBEAT if variant.law == "deadbeat" else lib.HDC_LAW_CONTINUOUS
    cfg.curvature_compensation = c.curvature_compensation
    cfg.joint_rate_mapping = c.joint_rate_mapping
    cfg.force.k_star = c.k_star
    cfg.force.integral_mode = (lib.HDC_FORCE_INTEGRAL_MODEL_ERROR if c.force_integral_mode ==
                               "model_error" else lib.HDC_FORCE_INTEGRAL_ERROR)
    cfg.force_integral_weight = c.force_integral_weight
    cfg.boundary_layer_margin = c.boundary_layer_margin
    cfg.continuous_force.m_d = c.cont_force_m_d
    cfg.continuous_force.d_d = c.cont_force_d_d
    cfg.continuous_velocity.k_p = c.cont_velocity_k_p
    if not c.force_integral:
        cfg.force_integral_weight = 0.0
        cfg.continuous_force.k_i = 0.0
    cfg.nominal = lib.HDC_NOMINAL_PAPER if c.nominal_model == "paper" else lib.HDC_NOMINAL_FULL
    for i in range(2):
        cfg.sliding.rho[i] = c.rho[i]
        cfg.sliding.tau_max[i] = c.tau_max[i]
    if c.b0 is not None:
        cfg.sliding.b0[0], cfg.sliding.b0[1] = c.b0
    else:
        q0 = start_configuration(scenario)
        st = lib.hdc_config_b0_from_model(cfg, [float(q0[0]), float(q0[1])] + [0.0] * 4)
        if st != lib.HDC_OK:
            raise BenchConfigError(_status(fw, st))
    lib.hdc_config_derive_gains(cfg)
    st = lib.hdc_config_validate(cfg)
    if st != lib.HDC_OK:
        raise BenchConfigError(f"the firmware refuses this configuration: {_status(fw, st)}")
    return cfg


CONFIG_FILE_MAGIC = b"HDCCFG1\0"


def write_config_file(fw: drivecore.Firmware, cfg: Any, path: Path) -> Path:
    """The configuration file the Linux drive process loads (firmware/ports/linux/config_file.c):
    magic, size, CRC-32, then the hdc_config bytes of this very build."""
    blob = bytes(fw.ffi.buffer(cfg))
    path.write_bytes(CONFIG_FILE_MAGIC + struct.pack("<II", len(blob), zlib.crc32(blob)) + blob)
    return path


def _status(fw: drivecore.Firmware, st: int) -> str:
    return fw.ffi.string(fw.lib.hdc_status_name(st)).decode()
