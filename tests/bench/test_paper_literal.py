"""Issue 13: the dead-beat laws read literally (the integral branch K_f4 of Fig. 4 on the force
error F_d - F_c with c = 0.05, and eq. (16)'s plain relay -rho sgn(sigma)) against the default
(the integral of F_model - F_c, a boundary layer of 1.5). Properties of the laws, not
snapshots: each of the two choices, undone alone, makes the force step measurably worse."""
from __future__ import annotations

from typing import Any

import pytest

from hil.bench.firmware_config import BenchConfigError, RunVariant
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import DEMO_VARIANTS, PAPER_LITERAL, VARIANTS, run_loopback
from hil.scenario import load_scenario


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


def _metrics(scenario, variant: RunVariant) -> dict[str, Any]:
    m = run_metrics(run_loopback(scenario, variant))
    assert m["stop_reason"] == "completed"
    return m


@pytest.fixture(scope="module")
def default(scenario):
    return _metrics(scenario, VARIANTS[0])


def _later(settle: int | None, than: int) -> bool:
    return settle is None or settle > than


def test_the_paper_literal_run_is_measurably_worse(scenario, default):
    lit = _metrics(scenario, PAPER_LITERAL)
    f, f0 = lit["force"], default["force"]
    assert f["step_overshoot_pct"] > f0["step_overshoot_pct"] + 10
    assert _later(f["settle_samples"], f0["settle_samples"] + 3)
    assert f["rms_error_N"] > f0["rms_error_N"]
    # the relay's spikes, which the paper expects ("no boundary layer was used")
    assert max(lit["torque"]["peak_Nm"]) > max(default["torque"]["peak_Nm"])
    assert lit["contact_lost_s"] == 0                 # worse, but still pressing


def test_integrating_the_force_error_overshoots_the_step(scenario, default):
    """The boundary layer kept: Fig. 4's integral of F_d - F_c also integrates the designed
    transient of the step (two samples of 10 N error, eq. (27)), so the force overshoots and
    settles later; the model-error integral leaves the dead-beat step alone."""
    m = _metrics(scenario, RunVariant("error_integral", controller=(
        ("force_integral_mode", "error"), ("force_integral_weight", 0.05))))
    assert m["force"]["step_overshoot_pct"] > default["force"]["step_overshoot_pct"] + 5
    assert _later(m["force"]["settle_samples"], default["force"]["settle_samples"])


def test_the_plain_relay_at_the_joint_rate_degrades_both_loops(scenario, default):
    """The model-error integral kept: eq. (16)'s relay at a 1 kHz joint loop (the paper's is
    analog) chatters, and both task loops lose their dead-beat response."""
    m = _metrics(scenario, RunVariant("relay", controller=(("boundary_layer_margin", 0.0),)))
    assert m["force"]["step_overshoot_pct"] > default["force"]["step_overshoot_pct"] + 10
    assert m["velocity"]["rms_error_mps"] > default["velocity"]["rms_error_mps"]
    assert _later(m["velocity"]["settle_samples"], default["velocity"]["settle_samples"])


def test_the_demo_runs_the_paper_two_and_the_literal_one():
    assert [v.name for v in VARIANTS] == ["deadbeat", "continuous"]   # what the VM job runs
    assert [v.name for v in DEMO_VARIANTS] == ["deadbeat", "continuous", "paper_literal"]
    assert dict(PAPER_LITERAL.controller) == {"force_integral_mode": "error",
                                              "force_integral_weight": 0.05,
                                              "boundary_layer_margin": 0.0}


def test_a_variant_cannot_change_what_the_bench_shares_with_the_drive():
    with pytest.raises(ValueError, match="joint_ratio is the bench's"):
        RunVariant("fast", controller=(("joint_ratio", 100),))


def test_a_variant_setting_is_checked_like_a_scenario_key(scenario):
    bad = RunVariant("bad", controller=(("boundary_layer_margin", -1.0),))
    with pytest.raises(BenchConfigError, match=r"run 'bad'.*boundary_layer_margin = -1.0 is out "
                                               r"of range"):
        run_loopback(scenario, bad)
    with pytest.raises(BenchConfigError, match="unknown key 'rho_typo'"):
        run_loopback(scenario, RunVariant("typo", controller={"rho_typo": 1.0}))  # type: ignore[arg-type]
