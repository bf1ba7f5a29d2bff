"""Which inputs decide whether a run passes: each varied input's Spearman rank correlation with
the run's margin, the worst of its metrics measured against its bound.

The margin is continuous where pass/fail is not, so the ranking still says which inputs push
the runs towards their bounds when every run passes (or every run fails). Ranks make it blind
to the units and to monotone rescaling of both sides; it sees monotone effects (heavier arm,
worse settling) and only weakly an optimum in the middle of a range: for tunings, read the pass
rate per grid point (hil.campaign.pass_rate.tunings)."""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from hil.campaign.pass_rate import INPUT_PREFIX, METRIC_PREFIX, column, input_names, numbers, ran
from hil.experiments.task_bounds import PAPER_BOUNDS, Bound


def bound_ratio(values: np.ndarray, bound: float) -> np.ndarray:
    """How far each value is towards its bound: value / bound for a positive bound (1 at the
    bound, > 1 beyond it). A bound <= 0 (no lost contact, no E2E errors) is met or not: it adds
    0 while met and 1 + the excess when broken. A missing value (NaN) breaks its bound: inf."""
    values = np.asarray(values, dtype=float)
    if bound > 0:
        ratio = values / bound
    else:
        ratio = np.where(values <= bound, 0.0, 1.0 + (values - bound))
    return np.where(np.isnan(values), math.inf, ratio)


def margins(table: pa.Table, bounds: Iterable[Bound] = PAPER_BOUNDS) -> np.ndarray:
    """Per sample, the largest bound ratio over the bounds (> 1: a bound broken); inf for a run
    that stopped early or failed to run, whose metrics do not describe the task."""
    ratios = [bound_ratio(numbers(table, METRIC_PREFIX + path), float(bound))
              for path, bound in bounds]
    worst = np.max(ratios, axis=0) if ratios else np.zeros(table.num_rows)
    complete = ran(table) & (column(table, "stop_reason") == "completed")
    return np.where(complete, worst, math.inf)


def average_ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given the mean of the ranks they share (as scipy.stats.rankdata);
    inf ranks last, as a value beyond every finite one."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    order = np.argsort(x, kind="stable")
    xs = x[order]
    # compare with ==, not diff: inf - inf is NaN and would split a tie of infs
    starts = np.flatnonzero(np.r_[True, xs[1:] != xs[:-1]])
    ends = np.r_[starts[1:], n]
    ranks = np.empty(n)
    ranks[order] = np.repeat((starts + ends + 1) / 2.0, ends - starts)
    return ranks


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation; 0 when either side is constant (nothing to correlate)."""
    if len(x) < 2:
        return 0.0
    rx, ry = average_ranks(x), average_ranks(y)
    rx, ry = rx - rx.mean(), ry - ry.mean()
    denom = math.sqrt(float(rx @ rx) * float(ry @ ry))
    return float(rx @ ry) / denom if denom > 0 else 0.0


@dataclass(frozen=True)
class Influence:
    parameter: str        # an input name ("arm.payload_mass")
    spearman: float       # signed: > 0 when raising the input moves runs towards their bounds
    n: int                # runs it was measured on

    @property
    def score(self) -> float:
        return abs(self.spearman)


def varying_inputs(table: pa.Table) -> list[str]:
    """The inputs with more than one value in the table (the others cannot explain anything)."""
    out = []
    for name in input_names(table):
        values = numbers(table, INPUT_PREFIX + name)
        if len(np.unique(values[np.isfinite(values)])) > 1:
            out.append(name)
    return out


def influence(table: pa.Table, bounds: Iterable[Bound] = PAPER_BOUNDS) -> list[Influence]:
    """The varied inputs, most influential first (ties by name, so the order is reproducible).
    Samples that failed to run are left out of the score, having no margin to correlate with,
    but an input is listed when it varies over any sample (score 0 if only over those)."""
    keep = ran(table)
    margin = margins(table, bounds)[keep]
    out = []
    for name in varying_inputs(table):
        x = numbers(table, INPUT_PREFIX + name)[keep]
        finite = np.isfinite(x)
        out.append(Influence(name, spearman(x[finite], margin[finite]), int(finite.sum())))
    return sorted(out, key=lambda i: (-i.score, i.parameter))
