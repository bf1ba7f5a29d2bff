"""One campaign sample: a pure, seeded lockstep run of the paper task with the sample's
inputs, and the row that records it (inputs, metrics, verdict). What dask runs on a worker.

The same (campaign, sample id) gives the same row on any worker, in any order, on any
machine (the lockstep bench has no wall clock in its results); only wall_s and worker
describe where and how fast it ran. A sample that raises is a row too: status "failed" and
the error, so a campaign never loses or aborts on one."""
from __future__ import annotations

import math
import os
import socket
import time
import traceback
from typing import Any

from hil.campaign.inputs import RunInputs, build_run, nominal_values
from hil.campaign.spec import Campaign
from hil.experiments.task_bounds import bound_violations

# The metrics a row carries, flattened (hil.experiments.metrics.run_metrics paths; list
# entries get their index). A fixed list: every row and every Parquet file has the same
# columns, whatever the run did.
METRIC_COLUMNS = (
    "force.rms_error_N", "force.step_overshoot_pct", "force.settle_samples",
    "velocity.rms_error_mps", "velocity.step_overshoot_pct", "velocity.settle_samples",
    "torque.peak_Nm.0", "torque.peak_Nm.1", "torque.saturated_s.0", "torque.saturated_s.1",
    "contact_lost_s", "bus.frames", "bus.e2e_errors", "bus.load_pct",
)


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for key, value in metrics.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{path}."))
        elif isinstance(value, list | tuple):
            for i, v in enumerate(value):
                out[f"{path}.{i}"] = math.nan if v is None else float(v)
        elif isinstance(value, bool | int | float) or value is None:
            out[path] = math.nan if value is None else float(value)
    return out


def _config_reader(campaign: Campaign) -> Any:
    """param.<name> -> its value in the drive's configuration for the scenario (for `scale`)."""
    def read(name: str) -> float:
        from hil.campaign.drive_setup import read_parameter
        return read_parameter(campaign, name)
    return read


def sample_inputs(campaign: Campaign, sample_id: int) -> dict[str, float]:
    plan = campaign.plan(sample_id)
    nominal = nominal_values(campaign.scenario, [i.name for i in campaign.random_inputs],
                             _config_reader(campaign))
    return campaign.draw(plan, nominal)


def sample_run(campaign: Campaign, sample_id: int,
               values: dict[str, float] | None = None) -> RunInputs:
    """The run of one sample (what replay runs with figures); `values`: its inputs when the
    caller has drawn them already (sample_inputs), so they are not drawn twice."""
    plan = campaign.plan(sample_id)
    if values is None:
        values = sample_inputs(campaign, sample_id)
    return build_run(campaign.scenario, values, campaign.sample_seed(plan))


def run_sample(campaign: Campaign, sample_id: int) -> dict[str, Any]:
    """The row of one sample; never raises for a failure of the run itself."""
    from hil.campaign.drive_setup import run_lockstep
    from hil.experiments.metrics import run_metrics

    plan = campaign.plan(sample_id)
    started = time.perf_counter()
    row: dict[str, Any] = {"sample_id": sample_id, "grid_index": plan.grid_index,
                           "replicate": plan.replicate, "status": "ok", "error": "",
                           "passed": False, "violations": "", "stop_reason": "",
                           "wire_injected": 0}
    values: dict[str, float] = {}
    metrics: dict[str, float] = {}
    try:
        values = sample_inputs(campaign, sample_id)
        rec, injected = run_lockstep(campaign, sample_run(campaign, sample_id, values))
        m = run_metrics(rec)
        metrics = flatten(m)
        bad = bound_violations(m, campaign.bounds)
        row.update(passed=not bad, violations="; ".join(bad), stop_reason=m["stop_reason"],
                   wire_injected=injected)
    except Exception as e:   # noqa: BLE001 - a sample's failure is a result, not a crash
        last = traceback.extract_tb(e.__traceback__)[-1] if e.__traceback__ else None
        where = f" (at {os.path.basename(last.filename)}:{last.lineno})" if last else ""
        row.update(status="failed", error=f"{type(e).__name__}: {e}{where}")
    for i in campaign.inputs:
        row[f"in.{i.name}"] = values.get(i.name, math.nan)
    for name in METRIC_COLUMNS:
        row[f"m.{name}"] = metrics.get(name, math.nan)
    row["wall_s"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row
