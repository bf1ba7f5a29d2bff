"""What the protocol's signal resolution costs the paper task: `python -m hil.experiments.wire_resolution`.

The same firmware core, the same plant and the same timing model as the bench, once through
CAN frames (every value rounded to its DBC resolution) and once called directly with the
plant's exact values. The difference in the metrics is the price of the wire format."""
from __future__ import annotations

import sys
from typing import Any

import numpy as np

import drivecore

from hil.bench.lockstep import RunRecord
from hil.bench.firmware_config import RunVariant, firmware_config
from hil.plant.contact_plant import ContactPlant
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.scenario import Scenario, load_scenario


def run_direct(scenario: Scenario, variant: RunVariant, precision: str = "f32") -> RunRecord:
    """The controller core on the plant with exact floats: no frames, no drive states."""
    fw = drivecore.load(precision)  # type: ignore[arg-type]
    ffi, lib = fw.ffi, fw.lib
    cfg = firmware_config(fw, scenario, variant)
    plant = ContactPlant.from_scenario(scenario)
    task = scenario.task
    tj = scenario.controller.joint_period
    sign = 1.0 if task.direction == "ccw" else -1.0
    ctl = ffi.new("hdc_controller *")
    meas = ffi.new("hdc_measurement *")
    sp = ffi.new("hdc_setpoint *")
    cmd = ffi.new("hdc_command *")
    n = int(round(task.duration / tj))
    cols: dict[str, list[Any]] = {k: [] for k in (
        "t", "q", "qdot", "tau_cmd", "force_normal", "force_desired", "velocity_tangential",
        "velocity_desired", "contact_force", "in_contact", "tip")}
    for i in range(n):
        t = i * tj
        m = plant.measure()
        for j in range(2):
            meas.q[j], meas.qd[j], meas.force[j] = m.q[j], m.qdot[j], m.force[j]
        sp.force[1] = task.force_desired_at(t)
        sp.velocity[0] = sign * task.velocity_desired_at(t)
        if i == 0 and lib.hdc_controller_init(ctl, cfg, meas) != lib.HDC_OK:
            raise RuntimeError("the core refused the configuration")
        lib.hdc_controller_step(ctl, meas, sp, cmd)
        tau = np.array([cmd.tau[0], cmd.tau[1]])
        out = plant.outputs()
        for k, v in (("t", t), ("q", out.q), ("qdot", out.qdot), ("tau_cmd", tau),
                     ("force_normal", m.normal_force), ("force_desired", sp.force[1]),
                     ("velocity_tangential", sign * float(out.tangent @ out.tip_velocity)),
                     ("velocity_desired", task.velocity_desired_at(t)),
                     ("contact_force", out.contact_force), ("in_contact", out.in_contact),
                     ("tip", out.tip_position)):
            cols[k].append(v)
        plant.step(tau, tj)   # TORQUE(k) drives cycle k+1, as on the bench
    a = {k: np.asarray(v) for k, v in cols.items()}
    return RunRecord(**a, tau_applied=a["tau_cmd"], drive_state=np.full(n, 2),
                     joint_period=tj, task_period=scenario.controller.ts,
                     torque_limit=min(scenario.controller.tau_max), stop_reason="completed")


def compare(scenario: Scenario) -> dict[str, dict[str, float]]:
    wire = run_loopback(scenario, VARIANTS[0])
    direct = run_direct(scenario, VARIANTS[0])
    mw, md = run_metrics(wire), run_metrics(direct)
    return {
        "force.rms_error_N": {"wire": mw["force"]["rms_error_N"], "exact": md["force"]["rms_error_N"]},
        "force.step_overshoot_pct": {"wire": mw["force"]["step_overshoot_pct"],
                                     "exact": md["force"]["step_overshoot_pct"]},
        "velocity.rms_error_mps": {"wire": mw["velocity"]["rms_error_mps"],
                                   "exact": md["velocity"]["rms_error_mps"]},
        "max |F_wire - F_exact| N": {"wire": float(np.abs(wire.force_normal - direct.force_normal).max()),
                                     "exact": 0.0},
        "max |tau_wire - tau_exact| N m": {"wire": float(np.abs(wire.tau_cmd - direct.tau_cmd).max()),
                                           "exact": 0.0},
    }


def main() -> int:
    rows = compare(load_scenario())
    print(f"{'metric':<32} {'via CAN frames':>15} {'exact floats':>13}")
    for name, r in rows.items():
        print(f"{name:<32} {r['wire']:15.5f} {r['exact']:13.5f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
