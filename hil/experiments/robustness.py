"""Robustness of the paper task to a plant unlike the controller's nominal model:
`python -m hil.experiments.robustness` runs the dead-beat task with the plant's link masses +30 % and
-30 % and with a 2 kg payload at the tip (the controller keeps the nominal model) and prints
the metrics side by side with the nominal run."""
from __future__ import annotations

import dataclasses
import sys
from typing import Any

from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.scenario import Scenario, load_scenario


def plant_cases(scenario: Scenario) -> dict[str, Scenario]:
    """The nominal scenario and its three off-nominal plants (controller unchanged)."""
    arm = scenario.arm
    variants = {
        "nominal": arm,
        "masses +30 %": dataclasses.replace(arm, m1=arm.m1 * 1.3, m2=arm.m2 * 1.3),
        "masses -30 %": dataclasses.replace(arm, m1=arm.m1 * 0.7, m2=arm.m2 * 0.7),
        "payload 2 kg": dataclasses.replace(arm, payload_mass=arm.payload_mass + 2.0),
    }
    return {name: dataclasses.replace(scenario, arm=a) for name, a in variants.items()}


def robustness_metrics(scenario: Scenario) -> dict[str, dict[str, Any]]:
    return {name: run_metrics(run_loopback(s, VARIANTS[0]))
            for name, s in plant_cases(scenario).items()}


def main() -> int:
    results = robustness_metrics(load_scenario())
    print(f"{'plant':<14} {'F rms N':>8} {'F os %':>7} {'F settle':>8} {'v rms m/s':>9} "
          f"{'v os %':>7} {'v settle':>8} {'contact lost s':>14} {'peak tau N m':>14}")
    for name, m in results.items():
        f, v = m["force"], m["velocity"]
        print(f"{name:<14} {f['rms_error_N']:8.3f} {f['step_overshoot_pct']:7.1f} "
              f"{str(f['settle_samples']):>8} {v['rms_error_mps']:9.4f} "
              f"{v['step_overshoot_pct']:7.1f} {str(v['settle_samples']):>8} "
              f"{m['contact_lost_s']:14.3f} {max(m['torque']['peak_Nm']):14.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
