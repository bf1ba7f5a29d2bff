"""Issue 12, item 5: every refusal names the limit that was broken. A torque saturation of
700 N m was refused as "must be > 0" (the limit is the wire's 655 N m); joint_ratio = 1000 gave
default supervision limits outside the parameter table, refused as "a supervision limit is
outside its table range" without saying which. The numbers in the drive's messages are
checked against protocol/parameters.toml, so the two cannot drift apart."""
from __future__ import annotations

from dataclasses import replace

import pytest

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config
from hil.bench.in_process_drive import FirmwareError, InProcessDrive
from hil.scenario import load_scenario
from protocol.parameter_table import load_parameters

TABLE = {p.name: p for p in load_parameters()}
LIMITS = ["meas_hold_max", "force_max_age", "setpoint_max_age", "sync_timeout_cycles",
          "start_timeout"]


def _why(fw: drivecore.Firmware, code: int) -> str:
    return fw.ffi.string(fw.lib.hdc_status_name(code)).decode()


def _init(fw: drivecore.Firmware, cfg, limits) -> int:
    return int(fw.lib.hdc_drive_init(fw.ffi.new("hdc_drive *"), cfg, limits))


def _drive_config(fw: drivecore.Firmware, **controller: object):
    sc = load_scenario()
    sc = replace(sc, controller=replace(sc.controller, **controller))
    cfg = firmware_config(fw, sc, RunVariant("deadbeat"))
    limits = fw.ffi.new("hdc_drive_limits *")
    fw.lib.hdc_drive_default_limits(cfg, limits)
    return cfg, limits


def test_a_torque_saturation_past_the_wire_names_the_wire_limit(fw32) -> None:
    cfg, limits = _drive_config(fw32, tau_max1=700.0, tau_max2=700.0)
    why = _why(fw32, _init(fw32, cfg, limits))
    assert "655" in why and "> 0" not in why, why
    with pytest.raises(FirmwareError, match="655"):             # what the bench says
        InProcessDrive(None, cfg, fw32)
    cfg.sliding.tau_max[0] = cfg.sliding.tau_max[1] = -1.0
    assert "> 0" in _why(fw32, _init(fw32, cfg, limits))         # the other side, named


@pytest.mark.parametrize("ratio", [1, 2, 10, 100, 101, 120, 1000])
def test_default_supervision_limits_are_always_in_the_table(fw32, ratio: int) -> None:
    cfg, limits = _drive_config(fw32)
    cfg.joint_ratio = ratio
    fw32.lib.hdc_drive_default_limits(cfg, limits)
    for name in LIMITS[1:]:
        spec = TABLE[name]
        assert spec.min <= getattr(limits, name) <= spec.max, (ratio, name)


def test_joint_ratio_1000_is_refused_naming_joint_ratio_and_its_table_range(fw32) -> None:
    cfg, limits = _drive_config(fw32, joint_ratio=1000)
    why = _why(fw32, _init(fw32, cfg, limits))
    spec = TABLE["joint_ratio"]
    assert "joint_ratio" in why and f"[{spec.min:g}, {spec.max:g}]" in why, why


@pytest.mark.parametrize("name", LIMITS)
def test_each_supervision_limit_out_of_the_table_is_named_with_its_range(fw32, name: str
                                                                          ) -> None:
    spec = TABLE[name]
    for bad in (spec.min - 1, spec.max + 1):
        if not 0 <= bad <= 0xFFFF:
            continue
        cfg, limits = _drive_config(fw32)
        setattr(limits, name, int(bad))
        why = _why(fw32, _init(fw32, cfg, limits))
        assert f"{name} must be in [{spec.min:g}, {spec.max:g}]" in why, (bad, why)
