"""The pictures of a campaign an engineer looks at first: where in the input space runs fail
(a pass/fail map over the two most influential inputs, or a pass-rate map over a sweep's
tunings) and how the metrics sit against their bounds (histograms)."""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow as pa  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from hil.campaign.influence import influence  # noqa: E402
from hil.campaign.pass_rate import (INPUT_PREFIX, METRIC_PREFIX, Tuning, best_tuning,  # noqa: E402
                                    grid_parameters, numbers, pass_rate, passed, ran, tunings)
from hil.experiments.task_bounds import PAPER_BOUNDS, Bound  # noqa: E402

PASS, FAIL, NOT_RUN = "tab:green", "tab:red", "black"


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def campaign_title(name: str, table: pa.Table) -> str:
    return f"{name}: n = {table.num_rows}\npass {pass_rate(table).text()}"


def _outcomes(table: pa.Table) -> dict[str, tuple[np.ndarray, str, str]]:
    """label -> (row mask, colour, marker) for pass / fail / failed to run."""
    ok, good = ran(table), passed(table)
    return {f"pass ({int(good.sum())})": (good, PASS, "o"),
            f"fail ({int((ok & ~good).sum())})": (ok & ~good, FAIL, "x"),
            f"failed to run ({int((~ok).sum())})": (~ok, NOT_RUN, "D")}


def pass_fail_map(table: pa.Table, x: str, y: str, path: Path, title: str) -> Path:
    """Every sample at its two input values, marked by outcome."""
    fig, ax = plt.subplots(figsize=(6.5, 5))
    xs, ys = numbers(table, INPUT_PREFIX + x), numbers(table, INPUT_PREFIX + y)
    for label, (rows, colour, marker) in _outcomes(table).items():
        if not rows.any():
            continue
        if marker == "o":       # open circles: the passes do not hide a fail drawn under them
            ax.scatter(xs[rows], ys[rows], s=18, marker=marker, edgecolors=colour,
                       facecolors="none", linewidths=1, label=label)
        else:
            ax.scatter(xs[rows], ys[rows], s=18, marker=marker, color=colour, linewidths=1,
                       label=label)
    ax.set(xlabel=x, ylabel=y, title=title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def pass_fail_strip(table: pa.Table, x: str, path: Path, title: str) -> Path:
    """One input varies: the samples along it, one lane per outcome."""
    fig, ax = plt.subplots(figsize=(7, 2.8))
    xs = numbers(table, INPUT_PREFIX + x)
    labels = []
    for lane, (label, (rows, colour, marker)) in enumerate(_outcomes(table).items()):
        labels.append(label)
        ax.scatter(xs[rows], np.full(int(rows.sum()), lane), s=18, marker=marker, color=colour)
    ax.set_yticks(range(len(labels)), labels)
    ax.set_ylim(-0.5, len(labels) - 0.5)
    ax.set(xlabel=x, title=title)
    ax.grid(alpha=0.3, axis="x")
    return _save(fig, path)


def pass_rate_heatmap(points: dict[int, Tuning], x: str, y: str, path: Path,
                      title: str) -> Path:
    """A sweep over (at least) two grid inputs: the pass rate of each (x, y) cell, written in
    it, the best tuning's cell outlined. Other grid inputs, if any, are pooled per cell."""
    xv = sorted({t.inputs[x] for t in points.values()})
    yv = sorted({t.inputs[y] for t in points.values()})
    n = np.zeros((len(yv), len(xv)), dtype=int)
    k = np.zeros_like(n)
    for t in points.values():
        i, j = yv.index(t.inputs[y]), xv.index(t.inputs[x])
        n[i, j] += t.rate.n
        k[i, j] += t.rate.k
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(n > 0, k / np.maximum(n, 1), np.nan)
    fig, ax = plt.subplots(figsize=(1.1 * len(xv) + 3, 0.7 * len(yv) + 2.5))
    image = ax.imshow(rate, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    for i in range(len(yv)):
        for j in range(len(xv)):
            if n[i, j]:
                ax.text(j, i, f"{rate[i, j]:.0%}\n{k[i, j]}/{n[i, j]}", ha="center",
                        va="center", fontsize=8)
    best = best_tuning(points)
    bi, bj = yv.index(best.inputs[y]), xv.index(best.inputs[x])
    ax.add_patch(Rectangle((bj - 0.5, bi - 0.5), 1, 1, fill=False, edgecolor="black", lw=3))
    ax.set_xticks(range(len(xv)), [f"{v:.4g}" for v in xv])
    ax.set_yticks(range(len(yv)), [f"{v:.4g}" for v in yv])
    others = [p for p in best.inputs if p not in (x, y)]
    pooled = f"\n(pooled over {', '.join(others)})" if others else ""
    ax.set(xlabel=x, ylabel=y, title=title + pooled)
    fig.colorbar(image, ax=ax, label="pass rate")
    return _save(fig, path)


def pass_rate_by_tuning(points: dict[int, Tuning], x: str, path: Path, title: str) -> Path:
    """A sweep over one grid input: the pass rate at each value with its interval."""
    ordered = sorted(points.values(), key=lambda t: t.inputs[x])
    xs = np.array([t.inputs[x] for t in ordered])
    rate = np.array([t.rate.rate for t in ordered])
    err = np.array([[t.rate.rate - t.rate.low for t in ordered],
                    [t.rate.high - t.rate.rate for t in ordered]])
    best = best_tuning(points)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.errorbar(xs, rate, yerr=err, fmt="o-", capsize=3, label="pass rate (95 % CI)")
    ax.plot([best.inputs[x]], [best.rate.rate], "s", ms=12, mfc="none", mec="black",
            label=f"best: {x} = {best.inputs[x]:.4g}")
    ax.set(xlabel=x, ylabel="pass rate", ylim=(-0.05, 1.05), title=title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def metric_histograms(table: pa.Table, bounds: Sequence[Bound], path: Path,
                      title: str) -> Path:
    """Each bounded metric over the runs that ran, its bound as a line, the count beyond."""
    ok = ran(table)
    cols = min(4, len(bounds))
    rows = -(-len(bounds) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows + 0.6), squeeze=False)
    for ax, (metric, bound) in zip(axes.flat, bounds):
        values = numbers(table, METRIC_PREFIX + metric)[ok]
        finite = values[np.isfinite(values)]
        beyond = int((finite > bound).sum())
        missing = len(values) - len(finite)
        if finite.size:
            # the bins span the bound too: how far the runs are from it is the point
            low, high = min(finite.min(), bound), max(finite.max(), bound)
            if high - low <= 0:
                low, high = low - 0.5, high + 0.5
            ax.hist(finite, bins=30, range=(low, high), color="tab:blue", alpha=0.8)
        else:
            ax.text(0.5, 0.5, "no values", transform=ax.transAxes, ha="center")
        ax.axvline(bound, color=FAIL, ls="--", lw=1.5)
        note = f", {missing} missing" if missing else ""
        ax.set_title(f"{metric}\n{beyond} beyond {bound:g}{note}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(bounds):]:
        ax.set_visible(False)
    fig.suptitle(title.replace("\n", ", "), fontsize=10)
    return _save(fig, path)


def campaign_figures(table: pa.Table, name: str, out_dir: Path,
                     bounds: Iterable[Bound] = PAPER_BOUNDS,
                     grid: Sequence[str] | None = None) -> list[Path]:
    """Writes the campaign's figures into out_dir and returns their paths: one map (a pass-rate
    heatmap for a sweep over two or more grid inputs, pass rate per tuning for one, a pass/fail
    scatter over the two most influential inputs otherwise, a strip when a single input
    varies, none when nothing varies) and one sheet of metric histograms. grid names the
    campaign's grid inputs; None finds them from the table."""
    if table.num_rows == 0:
        raise ValueError(f"{name}: the results table is empty; nothing to draw until the "
                         "campaign has finished samples")
    bounds = list(bounds)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    title = campaign_title(name, table)
    grid = list(grid_parameters(table) if grid is None else grid)
    ranked = [i.parameter for i in influence(table, bounds)]
    written = []
    if grid:
        points = tunings(table, grid)
        order = sorted(grid, key=lambda p: ranked.index(p) if p in ranked else len(ranked))
        if len(order) >= 2:
            written.append(pass_rate_heatmap(points, order[0], order[1],
                                             out_dir / "pass_rate_map.png", title))
        else:
            written.append(pass_rate_by_tuning(points, order[0],
                                               out_dir / "pass_rate_by_tuning.png", title))
    else:
        if len(ranked) >= 2:
            written.append(pass_fail_map(table, ranked[0], ranked[1],
                                         out_dir / "pass_fail_map.png", title))
        elif ranked:
            written.append(pass_fail_strip(table, ranked[0], out_dir / "pass_fail_strip.png",
                                           title))
    if bounds:
        written.append(metric_histograms(table, bounds, out_dir / "metric_histograms.png", title))
    return written
