"""What a campaign found, in words and numbers: the pass rate with its interval, the tunings
of a sweep and the best one, the influence ranking, the bounded metrics' percentiles, and the
worst cases with the command that replays each as a single run with figures.

summary_facts() gathers the facts as a JSON-able dict (summary.json); summary_markdown() writes
the same dict as text (summary.md), so the two never disagree."""
from __future__ import annotations

import json
import math
import shlex
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from hil.campaign.influence import influence, margins
from hil.campaign.pass_rate import (INPUT_PREFIX, METRIC_PREFIX, PassRate, Tuning, best_tuning,
                                    column, grid_parameters, input_names, numbers, pass_rate,
                                    ran, tunings)
from hil.experiments.task_bounds import PAPER_BOUNDS, Bound

REPLAY_DIR = "out/replay"


def replay_command(toml: str | Path, name: str, sample_id: int) -> str:
    """The shell command that reruns one sample alone, with its figures."""
    out = f"{REPLAY_DIR}/{name}-{sample_id}"
    return (f"python -m hil.campaign replay {shlex.quote(str(toml))} --sample {sample_id} "
            f"--out {shlex.quote(out)}")


@dataclass(frozen=True)
class WorstCase:
    sample_id: int
    grid_index: int
    replicate: int
    status: str             # "ok" or "failed" (failed to run)
    margin: float           # worst metric / bound (> 1 broken; inf: failed, stopped, missing)
    inputs: dict[str, float]
    violations: str         # the bounds it broke, as the runner recorded them
    error: str              # why it failed to run ("" when it ran)
    replay: str


def worst_cases(table: pa.Table, toml: str | Path, name: str, count: int = 10,
                bounds: Iterable[Bound] = PAPER_BOUNDS) -> list[WorstCase]:
    """The count samples furthest beyond their bounds: those that failed to run first (their
    error is the finding), then by margin, largest first; ties by sample id."""
    if count < 0:
        raise ValueError(f"count = {count}: ask for 0 or more worst cases")
    margin = margins(table, bounds)
    sample = column(table, "sample_id").astype(np.int64)
    ok = ran(table)
    order = np.lexsort((sample, -margin, ok))[:count]     # last key sorts first: not ok first
    grid, rep = column(table, "grid_index"), column(table, "replicate")
    violations, errors = column(table, "violations"), column(table, "error")
    inputs = {n: numbers(table, INPUT_PREFIX + n) for n in input_names(table)}
    return [WorstCase(int(sample[r]), int(grid[r]), int(rep[r]), "ok" if ok[r] else "failed",
                      float(margin[r]), {n: float(v[r]) for n, v in inputs.items()},
                      str(violations[r] or ""), str(errors[r] or ""),
                      replay_command(toml, name, int(sample[r])))
            for r in order]


def metric_percentiles(table: pa.Table, bounds: Iterable[Bound]) -> list[dict[str, Any]]:
    """p50 / p95 / max of each bounded metric over the runs that ran, with how many runs are
    beyond the bound and how many lack the metric (which breaks the bound too)."""
    ok = ran(table)
    out = []
    for metric, bound in bounds:
        values = numbers(table, METRIC_PREFIX + metric)[ok]
        finite = values[np.isfinite(values)]
        p50, p95, top = (np.percentile(finite, [50, 95, 100]) if finite.size
                         else (math.nan,) * 3)
        out.append({"metric": metric, "bound": float(bound), "p50": float(p50),
                    "p95": float(p95), "max": float(top), "beyond": int((finite > bound).sum()),
                    "missing": int(len(values) - len(finite))})
    return out


def _rate(rate: PassRate) -> dict[str, Any]:
    return {"n": rate.n, "passed": rate.k, "rate": rate.rate, "low": rate.low,
            "high": rate.high, "confidence": rate.confidence}


def _tuning(t: Tuning) -> dict[str, Any]:
    return {"grid_index": t.grid_index, "inputs": t.inputs, **_rate(t.rate),
            "force_rms_mean_N": t.tie_metric_mean}


def _throughput(table: pa.Table, elapsed_s: float | None) -> dict[str, Any]:
    wall = numbers(table, "wall_s") if "wall_s" in table.column_names else np.array([])
    wall = wall[np.isfinite(wall)]
    workers = (len(set(column(table, "worker"))) if "worker" in table.column_names else 0)
    mean = float(wall.mean()) if wall.size else math.nan
    return {"mean_sample_s": mean, "workers_seen": workers,
            # one worker process busy all the time: what a core gives
            "runs_per_hour_per_worker": 3600 / mean if mean > 0 else math.nan,
            "elapsed_s": elapsed_s,
            "runs_per_hour": (3600 * table.num_rows / elapsed_s
                              if elapsed_s and elapsed_s > 0 else None)}


def _json_safe(value: Any) -> Any:
    """NaN and inf are not JSON: they become null (the markdown shows them as such)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def summary_facts(table: pa.Table, name: str, toml: str | Path,
                  bounds: Iterable[Bound] = PAPER_BOUNDS, grid: Sequence[str] | None = None,
                  worst: int = 10, elapsed_s: float | None = None) -> dict[str, Any]:
    """Everything the summary says, as a JSON-able dict (non-finite numbers as None). grid names
    the campaign's grid inputs (None: found from the table); elapsed_s is the campaign's wall
    time, when the caller measured it, for the runs per hour."""
    if table.num_rows == 0:
        raise ValueError(f"{name}: the results table is empty; summarise the campaign once it "
                         "has finished samples")
    bounds = [(str(m), float(b)) for m, b in bounds]
    grid = list(grid_parameters(table) if grid is None else grid)
    ok = ran(table)
    facts: dict[str, Any] = {
        "campaign": name, "toml": str(toml), "samples": table.num_rows,
        "ran": int(ok.sum()), "failed_to_run": int((~ok).sum()),
        "pass_rate": _rate(pass_rate(table)),
        "bounds": [[m, b] for m, b in bounds],
        "grid_inputs": grid, "tunings": [], "best_tuning": None,
        "influence": [{"parameter": i.parameter, "spearman": i.spearman, "score": i.score,
                       "n": i.n} for i in influence(table, bounds)],
        "metrics": metric_percentiles(table, bounds),
        "worst_cases": [asdict(w) for w in worst_cases(table, toml, name, worst, bounds)],
        "throughput": _throughput(table, elapsed_s),
    }
    if grid:
        points = tunings(table, grid)
        facts["tunings"] = [_tuning(t) for t in points.values()]
        facts["best_tuning"] = _tuning(best_tuning(points))
    return _json_safe(facts)


def _num(value: Any, fmt: str = ".4g") -> str:
    return "-" if value is None else format(value, fmt)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _inputs(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {_num(v)}" for k, v in values.items())


def _ci(r: dict[str, Any]) -> str:
    return f"{r['low']:.1%} to {r['high']:.1%}"


def summary_markdown(facts: dict[str, Any]) -> str:
    """The summary.md text of summary_facts()' dict."""
    r = facts["pass_rate"]
    pct = round(r["confidence"] * 100)
    lines = [f"# Campaign {facts['campaign']}", "",
             f"- campaign file: `{facts['toml']}`",
             f"- samples: {facts['samples']} ({facts['ran']} ran, "
             f"{facts['failed_to_run']} failed to run"
             + ("; those count as not passing)" if facts["failed_to_run"] else ")"),
             f"- pass rate: **{r['rate']:.1%}** ({r['passed']}/{r['n']}), "
             f"{pct} % CI {_ci(r)} (Wilson)",
             "- bounds (metric <= bound): "
             + ", ".join(f"{m} <= {b:g}" for m, b in facts["bounds"])]
    th = facts["throughput"]
    if th["mean_sample_s"] is not None:
        lines.append(f"- throughput: {_num(th['mean_sample_s'], '.3g')} s per sample, "
                     f"{_num(th['runs_per_hour_per_worker'], '.0f')} runs/h per worker "
                     f"(workers seen: {th['workers_seen']})"
                     + (f", {th['runs_per_hour']:.0f} runs/h over the campaign"
                        if th["runs_per_hour"] else ""))
    if facts["tunings"]:
        grid, best = facts["grid_inputs"], facts["best_tuning"]
        lines += ["", "## Pass rate per tuning", "",
                  "| grid | " + " | ".join(grid)
                  + " | passed | rate | 95 % CI | mean force rms [N] |",
                  "|---" * (len(grid) + 5) + "|"]
        for t in facts["tunings"]:
            mark = " **best**" if t["grid_index"] == best["grid_index"] else ""
            lines.append(f"| {t['grid_index']}{mark} | "
                         + " | ".join(_num(t["inputs"][g]) for g in grid)
                         + f" | {t['passed']}/{t['n']} | {t['rate']:.1%} | {_ci(t)} | "
                           f"{_num(t['force_rms_mean_N'], '.3g')} |")
        lines += ["", f"Best tuning: grid point {best['grid_index']} ({_inputs(best['inputs'])}), "
                      f"pass rate {best['rate']:.1%}, CI {_ci(best)}."]
    lines += ["", "## Influence on the margin (Spearman rank correlation)", "",
              "| input | rho | abs |", "|---|---|---|"]
    lines += [f"| {i['parameter']} | {i['spearman']:+.3f} | {i['score']:.3f} |"
              for i in facts["influence"]] or ["| (no input varies) | | |"]
    lines += ["", "## Bounded metrics (runs that ran)", "",
              "| metric | bound | p50 | p95 | max | beyond | missing |",
              "|---|---|---|---|---|---|---|"]
    lines += [f"| {m['metric']} | {m['bound']:g} | {_num(m['p50'])} | {_num(m['p95'])} | "
              f"{_num(m['max'])} | {m['beyond']} | {m['missing']} |" for m in facts["metrics"]]
    worst = facts["worst_cases"]
    lines += ["", "## Worst cases", "",
              "Margin: the worst metric / bound (> 1 breaks a bound; - failed to run, stopped "
              "early or lacks a metric).", "",
              "| sample | status | margin | inputs | violations or error |",
              "|---|---|---|---|---|"]
    lines += [f"| {w['sample_id']} | {w['status']} | {_num(w['margin'], '.3g')} | "
              f"{_cell(_inputs(w['inputs']))} | {_cell(w['error'] or w['violations'] or 'none')} |"
              for w in worst]
    if worst:
        lines += ["", "Replay one as a single run with figures:", "", "```"]
        lines += [w["replay"] for w in worst]
        lines += ["```"]
    return "\n".join(lines) + "\n"


def write_summary(facts: dict[str, Any], out_dir: Path) -> tuple[Path, Path]:
    """Writes summary.md and summary.json into out_dir; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    md, js = out_dir / "summary.md", out_dir / "summary.json"
    md.write_text(summary_markdown(facts))
    js.write_text(json.dumps(facts, indent=2, allow_nan=False) + "\n")
    return md, js
