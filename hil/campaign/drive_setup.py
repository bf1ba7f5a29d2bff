"""The drive side of a campaign sample: the firmware's configuration from the controller's
model of the world, the sample's parameter writes through the drive's own checks, and the
lockstep run on the loopback bus (with the wire's impairments when the sample has any)."""
from __future__ import annotations

from functools import lru_cache
from typing import Any

import drivecore

from hil.bench.firmware_config import BenchConfigError, RunVariant, firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.lockstep import Bench, RunRecord
from hil.bench.sync_bus import SynchronousBus
from hil.campaign.inputs import RunInputs, scenario_document, writable_parameters
from hil.campaign.spec import Campaign
from hil.scenario import parse_scenario

PARAM_RESULTS = {0: "ok", 1: "unknown parameter", 2: "read-only", 3: "out of range",
                 4: "not writable in this state", 5: "storage", 6: "bad operation",
                 7: "not a value of its type", 8: "the whole set is invalid"}


def _variant(campaign: Campaign) -> RunVariant:
    from hil.experiments.paper import DEMO_VARIANTS as VARIANTS
    return next(v for v in VARIANTS if v.name == campaign.variant)


def drive_configuration(campaign: Campaign, run: RunInputs) -> tuple[Any, Any]:
    """(hdc_config *, hdc_drive_limits *) of the sample, or BenchConfigError saying which
    write the drive refused and why."""
    fw = drivecore.load("f32")
    ffi, lib = fw.ffi, fw.lib
    variant = _variant(campaign)
    cfg = firmware_config(fw, variant.applied_to(run.model_scenario), variant)
    limits = ffi.new("hdc_drive_limits *")
    lib.hdc_drive_default_limits(cfg, limits)
    why = ffi.new("hdc_status *")
    for name, value in run.params.items():
        spec = writable_parameters()[name]
        res = lib.hdc_params_write(cfg, limits, spec.id, float(value), why)
        if res != 0:
            reason = PARAM_RESULTS.get(int(res), f"result {int(res)}")
            if int(res) == 8:
                reason += ": " + ffi.string(lib.hdc_status_name(why[0])).decode()
            raise BenchConfigError(f"the drive refuses param.{name} = {value:.6g}: {reason}")
    return cfg, limits


@lru_cache(maxsize=8)
def _base_configuration(campaign: Campaign) -> tuple[Any, Any]:
    doc = scenario_document(campaign.scenario)
    base = parse_scenario(doc, str(campaign.scenario))
    return drive_configuration(campaign, RunInputs(scenario=base, model_scenario=base))


def read_parameter(campaign: Campaign, name: str) -> float:
    """A writable parameter's value in the drive's configuration for the campaign's scenario."""
    cfg, limits = _base_configuration(campaign)
    obj: Any = {"cfg": cfg, "limits": limits}
    field = writable_parameters()[name].field
    root, *parts = field.replace("]", "").split(".")
    obj = obj[root]
    for part in parts:
        attr, _, index = part.partition("[")
        obj = getattr(obj, attr)
        if index:
            obj = obj[int(index)]
    return float(obj)


def run_lockstep(campaign: Campaign, run: RunInputs) -> tuple[RunRecord, int]:
    """The sample's lockstep run: its record and the number of wire faults injected."""
    fw = drivecore.load("f32")
    cfg, limits = drive_configuration(campaign, run)
    drive = InProcessDrive(None, cfg, fw, limits=limits)
    scenario = _variant(campaign).applied_to(run.scenario)   # the bench sees the drive's settings
    with SynchronousBus(drive, channel="hdc-campaign") as wire:
        if not run.wire:
            return Bench(scenario, wire).run(), 0
        from hil.bench.wire_faults import WireFaultBus, WireFaults
        with WireFaultBus(wire, WireFaults.from_dict(run.wire)) as impaired:
            rec = Bench(scenario, impaired).run()
            return rec, impaired.injected()
