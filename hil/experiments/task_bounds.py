"""The paper task's acceptance bounds (issue 3), as data: what a run must meet to pass.

tests/bench/test_paper_task.py asserts them on the lockstep run, `make realtime` reports them,
and a campaign (hil.campaign) uses them as its pass criteria unless its file names others."""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

# (metric path, bound): the metric at that path of run_metrics()'s dict must be <= bound;
# a metric that is None (a step that never settles) breaks its bound.
Bound = tuple[str, float]

PAPER_BOUNDS: tuple[Bound, ...] = (
    ("force.settle_samples", 15),
    ("force.step_overshoot_pct", 25),
    ("force.rms_error_N", 1.6),
    ("velocity.settle_samples", 5),
    ("velocity.step_overshoot_pct", 10),
    ("contact_lost_s", 0.0),
    ("bus.e2e_errors", 0),
    ("bus.load_pct", 60),
)


def metric_at(metrics: Mapping[str, Any], path: str) -> Any:
    """metrics["force"]["rms_error_N"] for path "force.rms_error_N"; KeyError names the path."""
    value: Any = metrics
    for part in path.split("."):
        if not isinstance(value, Mapping) or part not in value:
            raise KeyError(f"no metric {path!r} (known groups: {', '.join(sorted(metrics))})")
        value = value[part]
    return value


def bound_violations(metrics: Mapping[str, Any],
                     bounds: Iterable[Bound] = PAPER_BOUNDS) -> list[str]:
    """What of the bounds a run's metrics break (empty: within all of them)."""
    bad = []
    if metrics.get("stop_reason", "completed") != "completed":
        bad.append(f"stop_reason = {metrics['stop_reason']}")
    for path, bound in bounds:
        value = metric_at(metrics, path)
        if value is None or not value <= bound:
            shown = f"{value:.4g}" if isinstance(value, float) else str(value)
            bad.append(f"{path} = {shown} (bound {bound})")
    return bad
