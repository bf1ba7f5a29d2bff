"""The campaign's analysis on synthetic results tables: the Wilson interval, the influence
ranking, the best tuning of a sweep, the figures, the worst cases and the summary."""
from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pytest

from hil.campaign import figures
from hil.campaign.figures import campaign_figures
from hil.campaign.influence import average_ranks, influence, margins, spearman
from hil.campaign.pass_rate import (PassRate, Tuning, best_tuning, grid_parameters, pass_rate,
                                    tunings, wilson)
from hil.campaign.report import (metric_percentiles, replay_command, summary_facts,
                                 summary_markdown, worst_cases, write_summary)
from hil.experiments.task_bounds import PAPER_BOUNDS, bound_violations

TOML = "hil/campaigns/paper_robustness.toml"
METRICS = ("force.rms_error_N", "force.step_overshoot_pct", "force.settle_samples",
           "velocity.rms_error_mps", "velocity.step_overshoot_pct", "velocity.settle_samples",
           "torque.peak_Nm.0", "torque.peak_Nm.1", "contact_lost_s", "bus.frames",
           "bus.e2e_errors", "bus.load_pct")


def nested(flat: dict[str, float]) -> dict[str, Any]:
    """The runner's metrics dict from flattened paths (what bound_violations reads)."""
    out: dict[str, Any] = {}
    for path, value in flat.items():
        *groups, leaf = path.split(".")
        node = out
        for g in groups:
            node = node.setdefault(g, {})
        node[leaf] = None if math.isnan(value) else value
    return out


def results(inputs: dict[str, np.ndarray], rms: np.ndarray, *, grid_index: np.ndarray | None = None,
            replicate: np.ndarray | None = None, failed: tuple[int, ...] = (),
            overrides: dict[int, dict[str, float]] | None = None) -> pa.Table:
    """A results table as the runner writes it: every metric well within its bound except the
    force rms error (given), a few rows failed to run, passed/violations from the real bounds."""
    n = len(rms)
    cols: dict[str, list[Any]] = {k: [] for k in ("status", "error", "passed", "violations",
                                                  "stop_reason")}
    metric_cols: dict[str, list[float]] = {m: [] for m in METRICS}
    for i in range(n):
        flat = {m: 0.0 for m in METRICS}
        flat.update({"force.rms_error_N": float(rms[i]), "force.step_overshoot_pct": 5.0,
                     "force.settle_samples": 4.0, "velocity.settle_samples": 3.0,
                     "velocity.step_overshoot_pct": 2.0, "bus.load_pct": 30.0,
                     "bus.frames": 1000.0, "torque.peak_Nm.0": 10.0, "torque.peak_Nm.1": 5.0})
        flat.update((overrides or {}).get(i, {}))
        if i in failed:
            flat = {m: math.nan for m in METRICS}
            bad, row = ["x"], ("failed", f"RuntimeError: plant diverged in sample {i}", False,
                               "", "")
        else:
            bad = bound_violations(nested(flat) | {"stop_reason": "completed"})
            row = ("ok", "", not bad, "; ".join(bad), "completed")
        for key, value in zip(cols, row):
            cols[key].append(value)
        for m in METRICS:
            metric_cols[m].append(flat[m])
    data: dict[str, Any] = {
        "sample_id": np.arange(n, dtype=np.int64),
        "grid_index": np.zeros(n, np.int64) if grid_index is None else grid_index,
        "replicate": np.arange(n, dtype=np.int64) if replicate is None else replicate,
        **cols,
        **{f"in.{k}": np.asarray(v, dtype=float) for k, v in inputs.items()},
        **{f"m.{m}": np.asarray(v, dtype=float) for m, v in metric_cols.items()},
        "wall_s": np.full(n, 0.4), "worker": ["tcp://127.0.0.1:1"] * n,
    }
    return pa.table(data)


@pytest.fixture
def monte_carlo() -> pa.Table:
    """Payload decides pass/fail (rms > 1.6 N beyond 2.2 kg); stiffness is noise; m1 varies
    but has no effect; samples 3 and 11 failed to run."""
    rng = np.random.default_rng(7)
    n = 300
    payload = rng.uniform(0, 3, n)
    stiffness = rng.uniform(5e3, 2e4, n)
    m1 = rng.uniform(0.7, 1.3, n)
    rms = 0.5 + 0.5 * payload + rng.normal(0, 0.02, n)
    return results({"arm.payload_mass": payload, "sensor.stiffness": stiffness, "arm.m1": m1,
                    "arm.m2": np.full(n, 2.0)}, rms, failed=(3, 11))


# (rho, boundary-layer margin) -> the payload above which a plant fails with that tuning
THRESHOLDS = {(1.0, 0.1): 1.0, (1.0, 0.2): 1.5, (2.0, 0.1): 2.0,
              (2.0, 0.2): 2.7, (3.0, 0.1): 1.8, (3.0, 0.2): 2.2}


@pytest.fixture
def sweep() -> pa.Table:
    """A 3 x 2 tuning grid, 40 plants (the same 40 at every grid point), rho = 2 with margin
    0.2 passing the most."""
    rng = np.random.default_rng(3)
    plants = rng.uniform(0, 3, 40)
    rho, blm, payload, rms, gi, rep = [], [], [], [], [], []
    for g, ((r, b), limit) in enumerate(THRESHOLDS.items()):
        rho += [r] * 40
        blm += [b] * 40
        payload += list(plants)
        rms += list(np.where(plants > limit, 2.0, 1.0) + 0.01 * g)
        gi += [g] * 40
        rep += list(range(40))
    return results({"controller.rho": np.array(rho), "controller.boundary_layer_margin":
                    np.array(blm), "arm.payload_mass": np.array(payload)}, np.array(rms),
                   grid_index=np.array(gi, np.int64), replicate=np.array(rep, np.int64))


# --- pass rate -------------------------------------------------------------------------------

def test_wilson_known_values() -> None:
    rate, low, high = wilson(0, 10)
    assert (rate, low) == (0.0, 0.0) and high == pytest.approx(0.2775, abs=5e-4)
    assert [round(v, 3) for v in wilson(5, 10)] == [0.5, 0.237, 0.763]
    rate, low, high = wilson(10, 10)
    assert (rate, high) == (1.0, 1.0) and low == pytest.approx(1 - 0.2775, abs=5e-4)


def test_wilson_is_symmetric_and_widens_with_confidence() -> None:
    for k in range(0, 21):
        _, low, high = wilson(k, 20)
        _, low_m, high_m = wilson(20 - k, 20)
        assert low == pytest.approx(1 - high_m) and high == pytest.approx(1 - low_m)
        assert 0 <= low <= k / 20 <= high <= 1
        _, low99, high99 = wilson(k, 20, 0.99)
        assert low99 <= low and high99 >= high


def test_wilson_covers_the_true_rate_about_95_percent_of_the_time() -> None:
    """Exact coverage from the binomial distribution: a wrong z (e.g. 1.645 for 95 %) fails."""
    n = 100
    intervals = [wilson(k, n)[1:] for k in range(n + 1)]
    for p in (0.2, 0.5, 0.9):
        cover = sum(math.comb(n, k) * p**k * (1 - p)**(n - k)
                    for k, (lo, hi) in enumerate(intervals) if lo <= p <= hi)
        assert 0.93 <= cover <= 0.97, (p, cover)


@pytest.mark.parametrize("k, n, confidence, words", [(0, 0, 0.95, "no samples"),
                                                     (11, 10, 0.95, "between 0 and n"),
                                                     (1, 10, 1.0, "strictly between")])
def test_wilson_refuses_what_has_no_interval(k: int, n: int, confidence: float,
                                             words: str) -> None:
    with pytest.raises(ValueError, match=words):
        wilson(k, n, confidence)


def test_failed_to_run_samples_count_as_not_passing(monte_carlo: pa.Table) -> None:
    rate = pass_rate(monte_carlo)
    passed = np.asarray(monte_carlo.column("passed").to_numpy(), dtype=bool)
    assert rate.n == monte_carlo.num_rows == 300
    assert rate.k == int(passed.sum())
    assert 0 < rate.k < 298


# --- margin and influence --------------------------------------------------------------------

def test_average_ranks_share_ties_and_put_inf_last() -> None:
    assert average_ranks(np.array([10.0, 20, 20, 30])).tolist() == [1, 2.5, 2.5, 4]
    assert average_ranks(np.array([math.inf, 1.0, math.inf])).tolist() == [2.5, 1, 2.5]
    x = np.linspace(0.1, 3, 50)
    assert spearman(x, np.exp(x)) == pytest.approx(1.0)
    assert spearman(x, -x**3) == pytest.approx(-1.0)
    assert spearman(x, np.ones(50)) == 0.0


def test_margin_above_one_exactly_when_a_bound_is_broken(monte_carlo: pa.Table) -> None:
    ok = monte_carlo.column("status").to_numpy() == "ok"
    passed = np.asarray(monte_carlo.column("passed").to_numpy(), dtype=bool)
    m = margins(monte_carlo)
    assert np.array_equal(m[ok] > 1, ~passed[ok])
    assert np.all(np.isinf(m[~ok]))


def test_zero_bounds_and_missing_metrics_break_the_margin() -> None:
    """A 6 ms contact loss against a 0 s bound, or a step that never settles (None), must not
    look like a run within its bounds."""
    table = results({"arm.m1": np.array([1.0, 1.1, 1.2])}, np.full(3, 1.0),
                    overrides={1: {"contact_lost_s": 0.006},
                               2: {"force.settle_samples": math.nan}})
    m = margins(table)
    assert m[0] <= 1 and m[1] > 1 and math.isinf(m[2])
    assert table.column("passed").to_pylist() == [True, False, False]


def test_influence_ranks_the_deciding_input_above_noise(monte_carlo: pa.Table) -> None:
    ranked = influence(monte_carlo)
    names = [i.parameter for i in ranked]
    assert names[0] == "arm.payload_mass"
    assert "arm.m2" not in names                      # constant: cannot explain anything
    assert set(names) == {"arm.payload_mass", "sensor.stiffness", "arm.m1"}
    assert ranked[0].spearman > 0.9                   # heavier payload, closer to the bound
    assert all(i.score < 0.2 for i in ranked[1:])
    assert all(i.n == 298 for i in ranked)            # the two failed-to-run rows left out
    assert influence(monte_carlo) == ranked           # deterministic


def test_influence_still_ranks_when_every_run_passes() -> None:
    rng = np.random.default_rng(1)
    payload, noise = rng.uniform(0, 3, 200), rng.uniform(0, 1, 200)
    table = results({"noise": noise, "arm.payload_mass": payload}, 0.2 + 0.3 * payload)
    assert pass_rate(table).k == 200
    assert [i.parameter for i in influence(table)] == ["arm.payload_mass", "noise"]


# --- sweeps ----------------------------------------------------------------------------------

def test_sweep_finds_the_grid_inputs_and_the_best_tuning(sweep: pa.Table) -> None:
    assert grid_parameters(sweep) == ["controller.rho", "controller.boundary_layer_margin"]
    points = tunings(sweep)
    assert list(points) == list(range(6))
    assert all(t.rate.n == 40 for t in points.values())
    plants = sweep.column("in.arm.payload_mass").to_numpy()[:40]
    for t, ((r, b), limit) in zip(points.values(), THRESHOLDS.items()):
        assert t.inputs == {"controller.rho": r, "controller.boundary_layer_margin": b}
        assert t.rate.k == int((plants <= limit).sum())
    best = best_tuning(points)
    assert best.inputs == {"controller.rho": 2.0, "controller.boundary_layer_margin": 0.2}


def _tuning(g: int, k: int, n: int, rms: float) -> Tuning:
    return Tuning(g, {"controller.rho": float(g)}, PassRate(n, k, *wilson(k, n), 0.95), rms)


@pytest.mark.parametrize("points, best", [
    # same rate: more samples behind it (higher lower bound) wins
    ([_tuning(0, 5, 10, 0.5), _tuning(1, 50, 100, 0.9)], 1),
    # same rate and interval: lower force rms wins; a NaN rms never wins
    ([_tuning(0, 8, 10, 0.9), _tuning(1, 8, 10, 0.7), _tuning(2, 8, 10, math.nan)], 1),
    # the rate comes first, whatever the rms
    ([_tuning(0, 7, 10, 0.1), _tuning(1, 8, 10, 1.5)], 1),
    # a full tie: the lower grid index, whatever the order given
    ([_tuning(3, 8, 10, 0.7), _tuning(2, 8, 10, 0.7)], 2),
])
def test_best_tuning_breaks_ties(points: list[Tuning], best: int) -> None:
    assert best_tuning({t.grid_index: t for t in points}).grid_index == best


# --- figures ---------------------------------------------------------------------------------

def _pngs(paths: list[Path]) -> list[str]:
    for p in paths:
        assert p.is_file() and p.stat().st_size > 5000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return [p.name for p in paths]


def test_monte_carlo_figures(monte_carlo: pa.Table, tmp_path: Path,
                             monkeypatch: pytest.MonkeyPatch) -> None:
    drawn: list[tuple[str, str]] = []
    real: Callable[..., Path] = figures.pass_fail_map

    def spy(table: pa.Table, x: str, y: str, path: Path, title: str) -> Path:
        drawn.append((x, y))
        assert "n = 300" in title and "95 % CI" in title and "paper_robustness" in title
        return real(table, x, y, path, title)
    monkeypatch.setattr(figures, "pass_fail_map", spy)
    paths = campaign_figures(monte_carlo, "paper_robustness", tmp_path / "fig")
    assert _pngs(paths) == ["pass_fail_map.png", "metric_histograms.png"]
    assert drawn[0][0] == "arm.payload_mass"          # the most influential input on x
    assert sorted(p.name for p in (tmp_path / "fig").iterdir()) == sorted(_pngs(paths))


def test_sweep_figures(sweep: pa.Table, tmp_path: Path) -> None:
    paths = campaign_figures(sweep, "tuning_sweep", tmp_path)
    assert _pngs(paths) == ["pass_rate_map.png", "metric_histograms.png"]


def test_one_input_gives_a_strip_and_one_grid_input_a_rate_curve(tmp_path: Path) -> None:
    table = results({"arm.payload_mass": np.linspace(0, 3, 30)}, np.linspace(1, 2, 30))
    assert _pngs(campaign_figures(table, "strip", tmp_path / "a")) == [
        "pass_fail_strip.png", "metric_histograms.png"]
    gi = np.repeat(np.arange(3, dtype=np.int64), 10)
    table = results({"controller.rho": np.repeat([1.0, 2.0, 3.0], 10),
                     "arm.payload_mass": np.tile(np.linspace(0, 3, 10), 3)},
                    np.tile(np.linspace(1, 2, 10), 3) + np.repeat([0.3, 0.0, 0.2], 10),
                    grid_index=gi, replicate=np.tile(np.arange(10, dtype=np.int64), 3))
    assert _pngs(campaign_figures(table, "rho", tmp_path / "b")) == [
        "pass_rate_by_tuning.png", "metric_histograms.png"]


def test_figures_of_an_empty_table_are_refused(monte_carlo: pa.Table, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="empty"):
        campaign_figures(monte_carlo.slice(0, 0), "x", tmp_path)


# --- worst cases and summary -----------------------------------------------------------------

def test_replay_command_text() -> None:
    assert replay_command(TOML, "paper_robustness", 17) == (
        "python -m hil.campaign replay hil/campaigns/paper_robustness.toml --sample 17 "
        "--out out/replay/paper_robustness-17")
    assert "'my campaigns/a.toml'" in replay_command("my campaigns/a.toml", "a", 1)


def test_worst_cases_failed_to_run_first_then_by_margin(monte_carlo: pa.Table) -> None:
    worst = worst_cases(monte_carlo, TOML, "paper_robustness", count=8)
    assert len(worst) == 8
    assert [(w.sample_id, w.status) for w in worst[:2]] == [(3, "failed"), (11, "failed")]
    assert "plant diverged in sample 3" in worst[0].error
    ms = [w.margin for w in worst[2:]]
    assert ms == sorted(ms, reverse=True)
    all_ok = margins(monte_carlo)[monte_carlo.column("status").to_numpy() == "ok"]
    assert ms[0] == all_ok.max()
    payload = monte_carlo.column("in.arm.payload_mass").to_numpy()
    assert worst[2].inputs["arm.payload_mass"] == payload[worst[2].sample_id]
    assert "force.rms_error_N" in worst[2].violations
    assert worst[2].replay == replay_command(TOML, "paper_robustness", worst[2].sample_id)


def test_failed_to_run_comes_before_a_run_that_never_settled() -> None:
    """Both have no finite margin; the sample that raised is the bigger finding."""
    table = results({"arm.m1": np.linspace(0.7, 1.3, 6)}, np.linspace(0.5, 1.9, 6),
                    failed=(4,), overrides={1: {"force.settle_samples": math.nan}})
    worst = worst_cases(table, TOML, "c", count=6)
    assert [w.sample_id for w in worst] == [4, 1, 5, 3, 2, 0]
    assert worst[1].status == "ok" and math.isinf(worst[1].margin)
    assert "force.settle_samples = None" in worst[1].violations


def test_metric_percentiles_against_the_bounds(monte_carlo: pa.Table) -> None:
    rows = {m["metric"]: m for m in metric_percentiles(monte_carlo, PAPER_BOUNDS)}
    assert list(rows) == [p for p, _ in PAPER_BOUNDS]
    rms = monte_carlo.column("m.force.rms_error_N").to_numpy()
    finite = rms[np.isfinite(rms)]
    assert rows["force.rms_error_N"]["p50"] == pytest.approx(np.median(finite))
    assert rows["force.rms_error_N"]["max"] == finite.max()
    assert rows["force.rms_error_N"]["beyond"] == int((finite > 1.6).sum())
    assert rows["force.rms_error_N"]["missing"] == 0      # the failed rows are not "missing"
    assert rows["contact_lost_s"]["beyond"] == 0


def test_summary_counts_and_lists_failed_to_run_samples(monte_carlo: pa.Table,
                                                        tmp_path: Path) -> None:
    facts = summary_facts(monte_carlo, "paper_robustness", TOML, worst=5, elapsed_s=60.0)
    assert (facts["samples"], facts["ran"], facts["failed_to_run"]) == (300, 298, 2)
    assert facts["pass_rate"]["n"] == 300
    assert facts["tunings"] == [] and facts["best_tuning"] is None
    assert [w["sample_id"] for w in facts["worst_cases"][:2]] == [3, 11]
    assert facts["influence"][0]["parameter"] == "arm.payload_mass"
    assert facts["throughput"]["runs_per_hour"] == pytest.approx(300 * 60)
    md, js = write_summary(facts, tmp_path)
    assert json.loads(js.read_text()) == facts          # valid JSON (no NaN), the same facts
    text = md.read_text()
    assert text == summary_markdown(facts)
    r = facts["pass_rate"]
    assert f"{r['rate']:.1%}" in text and f"{r['low']:.1%} to {r['high']:.1%}" in text
    assert "2 failed to run" in text and "plant diverged in sample 11" in text
    assert replay_command(TOML, "paper_robustness", 3) in text
    assert "arm.payload_mass" in text.split("## Influence")[1]


def test_sweep_summary_has_the_tuning_table_and_the_best(sweep: pa.Table, tmp_path: Path) -> None:
    facts = summary_facts(sweep, "tuning_sweep", TOML)
    assert len(facts["tunings"]) == 6
    assert facts["best_tuning"]["inputs"] == {"controller.rho": 2.0,
                                              "controller.boundary_layer_margin": 0.2}
    text = summary_markdown(facts)
    assert "## Pass rate per tuning" in text and "**best**" in text
    best_row = next(line for line in text.splitlines() if "**best**" in line)
    assert best_row.startswith("| 3 **best** | 2 | 0.2 |")
    json.dumps(facts, allow_nan=False)
