"""One campaign sample again, as a single run with figures, records and its bus log, the way
`make demo` shows the paper task: for looking at a worst case."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from hil.campaign.drive_setup import run_lockstep
from hil.campaign.sample import sample_inputs, sample_run
from hil.campaign.spec import Campaign
from hil.experiments.figures import force_figure, torque_figure, velocity_figure
from hil.experiments.metrics import run_metrics
from hil.experiments.records import save_bus_log, save_signals
from hil.experiments.task_bounds import bound_violations


def replay_sample(campaign: Campaign, sample_id: int, out: Path) -> dict[str, Any]:
    """Run the sample and write its outputs to `out`; the facts printed and in replay.json."""
    inputs = sample_inputs(campaign, sample_id)
    rec, injected = run_lockstep(campaign, sample_run(campaign, sample_id, inputs))
    out.mkdir(parents=True, exist_ok=True)
    label = f"{campaign.name} sample {sample_id}"
    save_signals(rec, out / "record.npz", out / "record.csv")
    save_bus_log(rec, out / "bus.log")
    force_figure(rec, out / "force.png", f"{label}: normal force")
    velocity_figure(rec, out / "velocity.png", f"{label}: tangential velocity")
    torque_figure(rec, out / "torques.png", f"{label}: joint torques")
    metrics = run_metrics(rec)
    facts = {"campaign": campaign.name, "campaign_file": str(campaign.source),
             "sample_id": sample_id, "inputs": inputs, "wire_faults_injected": injected,
             "violations": bound_violations(metrics, campaign.bounds), "metrics": metrics}
    (out / "replay.json").write_text(json.dumps(facts, indent=2) + "\n")
    return facts
