"""Robustness of the paper task to a plant unlike the controller's nominal model:
`python -m hil.experiments.robustness` runs the dead-beat task with the plant's link masses +30 % and
-30 % and with a 2 kg payload at the tip (the controller keeps the nominal model) and prints
the metrics side by side with the nominal run. While they run, a terminal's stderr shows a
progress bar per plant; stdout holds the table alone."""
from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from typing import Any, TextIO

from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.experiments.progress import progress_bar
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


def robustness_metrics(scenario: Scenario, progress: Callable[[str], Callable[[float], None]]
                       | None = None) -> dict[str, dict[str, Any]]:
    """The metrics of each plant case; progress(label) gives the run's progress callback."""
    cases = plant_cases(scenario)
    return {name: run_metrics(run_loopback(
                s, VARIANTS[0], progress=progress(f"{name} ({i}/{len(cases)})")
                if progress is not None else None))
            for i, (name, s) in enumerate(cases.items(), 1)}


def render_table(results: dict[str, dict[str, Any]]) -> str:
    """The metrics side by side, one line per plant."""
    lines = [f"{'plant':<14} {'F rms N':>8} {'F os %':>7} {'F settle':>8} {'v rms m/s':>9} "
             f"{'v os %':>7} {'v settle':>8} {'contact lost s':>14} {'peak tau N m':>14}"]
    for name, m in results.items():
        f, v = m["force"], m["velocity"]
        lines.append(f"{name:<14} {f['rms_error_N']:8.3f} {f['step_overshoot_pct']:7.1f} "
                     f"{str(f['settle_samples']):>8} {v['rms_error_mps']:9.4f} "
                     f"{v['step_overshoot_pct']:7.1f} {str(v['settle_samples']):>8} "
                     f"{m['contact_lost_s']:14.3f} {max(m['torque']['peak_Nm']):14.0f}")
    return "\n".join(lines)


def main(stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    """The table on stdout; the progress of each run on stderr, when it is a terminal."""
    out = stdout if stdout is not None else sys.stdout
    err = stderr if stderr is not None else sys.stderr
    results = robustness_metrics(load_scenario(),
                                 lambda label: progress_bar(label, err, keep=False))
    out.write(render_table(results) + "\n")
    out.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
