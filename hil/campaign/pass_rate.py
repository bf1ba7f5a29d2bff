"""How often a campaign's runs pass, with how much confidence: the Wilson score interval, the
pass rate of the whole campaign and of each tuning (grid point) of a sweep, and the best tuning.

A sample that failed to run (status "failed") counts as a sample that did not pass: a campaign
cannot claim a pass it did not see. Its count is reported beside the rate (hil.campaign.report).

The results table is the campaign's Parquet dataset as pyarrow.parquet.read_table() returns it:
one row per sample, inputs in "in.<name>" columns, metrics in "m.<path>" columns."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np
import pyarrow as pa

INPUT_PREFIX = "in."
METRIC_PREFIX = "m."
# the metric that breaks ties between tunings of equal pass rate: the tracking quality itself
TIE_METRIC = "force.rms_error_N"


def column(table: pa.Table, name: str) -> np.ndarray:
    """One column as numpy (nulls as NaN for numbers); a missing column is named with a fix."""
    if name not in table.column_names:
        raise KeyError(f"the results table has no column {name!r}; is it a campaign's results "
                       f"dataset (pyarrow.parquet.read_table(<out>/<campaign>/results))? "
                       f"columns: {', '.join(table.column_names)}")
    values = table.column(name)
    if pa.types.is_dictionary(values.type):        # a partition column of a Parquet dataset
        values = values.cast(values.type.value_type)
    return values.to_numpy()


def numbers(table: pa.Table, name: str) -> np.ndarray:
    return np.asarray(column(table, name), dtype=float)


def input_names(table: pa.Table) -> list[str]:
    """The campaign's input parameters ("arm.m1", ...), in the table's column order."""
    return [c[len(INPUT_PREFIX):] for c in table.column_names if c.startswith(INPUT_PREFIX)]


def ran(table: pa.Table) -> np.ndarray:
    """True for the samples that ran to their metrics (status "ok")."""
    return np.asarray(column(table, "status") == "ok", dtype=bool)


def passed(table: pa.Table) -> np.ndarray:
    # a failed-to-run row has passed = false already; the mask makes sure of it
    return np.asarray(column(table, "passed"), dtype=bool) & ran(table)


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float, float]:
    """(k / n, low, high): the Wilson score interval of a binomial proportion. Unlike the normal
    approximation it stays inside [0, 1] and is not empty at k = 0 or k = n, where a campaign
    of all passes still only shows the rate is high, not that it is 1."""
    if n <= 0:
        raise ValueError(f"no samples (n = {n}): a pass rate needs at least one finished sample; "
                         "run the campaign (or wait for its first results) first")
    if not 0 <= k <= n:
        raise ValueError(f"{k} passes out of {n} samples: passes must be between 0 and n")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence {confidence} must be strictly between 0 and 1 (e.g. 0.95)")
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # at k = 0 (k = n) the bound is exactly 0 (1); the formula gives it up to rounding
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return p, low, high


@dataclass(frozen=True)
class PassRate:
    n: int                 # samples, failed-to-run ones included
    k: int                 # samples that passed
    rate: float
    low: float
    high: float
    confidence: float

    def text(self) -> str:
        pct = round(self.confidence * 100)
        return (f"{self.rate:.1%} ({self.k}/{self.n}; {pct} % CI "
                f"{self.low:.1%} to {self.high:.1%})")


def pass_rate(table: pa.Table, confidence: float = 0.95) -> PassRate:
    """The campaign's pass rate over every sample in the table."""
    ok = passed(table)
    n, k = len(ok), int(ok.sum())
    return PassRate(n, k, *wilson(k, n, confidence), confidence)


@dataclass(frozen=True)
class Tuning:
    """One grid point of a sweep: its grid inputs' values and how the plants fared with it."""
    grid_index: int
    inputs: dict[str, float]
    rate: PassRate
    tie_metric_mean: float     # mean force rms error of its runs (NaN: none has it)


def grid_parameters(table: pa.Table) -> list[str]:
    """The inputs that set the tuning: constant within each grid point, different between
    grid points (the random plant inputs change within a grid point)."""
    index = column(table, "grid_index")
    points = np.unique(index)
    if len(points) < 2:
        return []
    found = []
    for name in input_names(table):
        values = numbers(table, INPUT_PREFIX + name)
        per_point = [np.unique(values[index == g]) for g in points]
        if all(len(v) == 1 for v in per_point) and len({float(v[0]) for v in per_point}) > 1:
            found.append(name)
    return found


def tunings(table: pa.Table, grid: Sequence[str] | None = None,
            confidence: float = 0.95) -> dict[int, Tuning]:
    """grid_index -> Tuning, in grid order. grid names the grid inputs (the campaign's
    grid_inputs); None finds them from the table (grid_parameters)."""
    names = list(grid_parameters(table) if grid is None else grid)
    index = column(table, "grid_index").astype(np.int64)
    ok = passed(table)
    tie = (numbers(table, METRIC_PREFIX + TIE_METRIC) if METRIC_PREFIX + TIE_METRIC
           in table.column_names else np.full(len(index), np.nan))
    inputs = {name: numbers(table, INPUT_PREFIX + name) for name in names}
    out: dict[int, Tuning] = {}
    for g in np.unique(index):
        rows = index == g
        first = int(np.flatnonzero(rows)[0])
        n, k = int(rows.sum()), int(ok[rows].sum())
        finite = tie[rows][np.isfinite(tie[rows])]
        out[int(g)] = Tuning(int(g), {name: float(v[first]) for name, v in inputs.items()},
                             PassRate(n, k, *wilson(k, n, confidence), confidence),
                             float(finite.mean()) if finite.size else math.nan)
    return out


def best_tuning(points: dict[int, Tuning]) -> Tuning:
    """The tuning that passes the most plants: highest pass rate, then the higher lower bound
    of its interval (more samples behind the same rate), then the lower mean force rms error,
    then the lower grid index (so the answer never depends on dict order)."""
    if not points:
        raise ValueError("no tunings to choose from: the results table is empty")

    def key(t: Tuning) -> tuple[float, float, float, int]:
        tie = t.tie_metric_mean if math.isfinite(t.tie_metric_mean) else math.inf
        return (-t.rate.rate, -t.rate.low, tie, t.grid_index)
    return min(points.values(), key=key)
