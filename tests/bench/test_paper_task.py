"""The paper's Section 5 experiment through CAN frames (loopback), against the acceptance
bounds, the robustness cases, and the Fig. 9 comparison."""
from __future__ import annotations

import numpy as np
import pytest

from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.experiments.robustness import plant_cases
from hil.scenario import load_scenario


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


@pytest.fixture(scope="module")
def deadbeat(scenario):
    return run_loopback(scenario, VARIANTS[0])


@pytest.fixture(scope="module")
def deadbeat_metrics(deadbeat):
    return run_metrics(deadbeat)


def test_deadbeat_meets_the_paper_task_bounds(deadbeat_metrics):
    m = deadbeat_metrics
    assert m["stop_reason"] == "completed"
    assert m["force"]["settle_samples"] is not None and m["force"]["settle_samples"] <= 15
    assert m["force"]["step_overshoot_pct"] <= 25
    assert m["force"]["rms_error_N"] <= 1.6
    assert m["velocity"]["settle_samples"] is not None and m["velocity"]["settle_samples"] <= 5
    assert m["velocity"]["step_overshoot_pct"] <= 10
    assert m["contact_lost_s"] == 0
    assert m["bus"]["e2e_errors"] == 0
    assert m["bus"]["load_pct"] < 60


def test_force_step_is_dead_beat_through_the_bus(deadbeat):
    """Through the real plant (sensor dynamics, friction, the sliding loop) the force step
    still lands in three samples of Ts, as (27) predicts: 0, 0, ~1/2, ~1 of the step."""
    idx = np.arange(0, len(deadbeat.t), 10)
    t, f = deadbeat.t[idx], deadbeat.force_normal[idx]
    k = int(np.argmin(np.abs(t - 0.4)))
    resp = (f[k:k + 6] - 10.0) / 10.0
    assert abs(resp[0]) < 0.05 and abs(resp[1]) < 0.05      # the one-step delay, then ...
    assert 0.3 < resp[2] < 0.7                              # z^-2 / 2
    assert np.all(np.abs(resp[3:] - 1.0) < 0.1)             # ... there after three samples


def test_continuous_law_degrades_as_in_fig_9(scenario, deadbeat_metrics):
    cont = run_metrics(run_loopback(scenario, VARIANTS[1]))
    db = deadbeat_metrics["force"]
    assert cont["stop_reason"] == "completed"
    assert cont["force"]["step_overshoot_pct"] > db["step_overshoot_pct"] + 10
    settle = cont["force"]["settle_samples"]
    assert settle is None or settle > db["settle_samples"]


@pytest.mark.parametrize("case", ["masses +30 %", "masses -30 %", "payload 2 kg"])
def test_robust_to_the_plant_differing_from_the_nominal_model(scenario, deadbeat_metrics, case):
    m = run_metrics(run_loopback(plant_cases(scenario)[case], VARIANTS[0]))
    assert m["stop_reason"] == "completed"
    assert m["contact_lost_s"] == 0
    assert m["force"]["rms_error_N"] <= 2 * deadbeat_metrics["force"]["rms_error_N"]
    assert m["force"]["settle_samples"] is not None and m["force"]["settle_samples"] <= 20


def test_two_runs_are_bit_identical(scenario, deadbeat):
    again = run_loopback(scenario, VARIANTS[0])
    for name, a in deadbeat.arrays().items():
        assert np.array_equal(a, again.arrays()[name]), name
    assert [(f.msg.arbitration_id, bytes(f.msg.data)) for f in deadbeat.frames] == \
           [(f.msg.arbitration_id, bytes(f.msg.data)) for f in again.frames]
