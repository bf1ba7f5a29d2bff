"""The metrics mean exactly what the task specifies, on synthetic records with known answers."""
from __future__ import annotations

import numpy as np
import pytest

from hil.bench.lockstep import LoggedFrame, RunRecord
from hil.experiments.metrics import run_metrics

TJ, TS = 1e-3, 1e-2


def record(force, velocity, tau=None, contact_open=None):
    n = len(force)
    t = np.arange(n) * TJ
    return RunRecord(
        t=t, q=np.zeros((n, 2)), qdot=np.zeros((n, 2)),
        tau_cmd=np.zeros((n, 2)) if tau is None else tau, tau_applied=np.zeros((n, 2)),
        drive_state=np.full(n, 2), force_normal=np.asarray(force, float),
        force_desired=np.where(t >= 0.4, 20.0, 10.0), velocity_tangential=np.asarray(velocity, float),
        velocity_desired=np.where(t >= 1.0, 0.4, 0.2), contact_force=np.zeros(n),
        in_contact=np.ones(n, bool), tip=np.zeros((n, 2)), joint_period=TJ, task_period=TS,
        torque_limit=500.0, frames=[], stop_reason="completed",
        contact_open_s=np.zeros(n) if contact_open is None else np.asarray(contact_open, float))


def ideal(n=1500):
    """F and v follow the dead-beat responses: force 0, 0, 1/2, 1 of the step in samples of Ts."""
    t = np.arange(n) * TJ
    k = np.floor((t - 0.4) / TS + 1e-9)
    f = np.where(t < 0.4, 10.0, np.select([k < 2, k < 3], [10.0, 15.0], 20.0))
    kv = np.floor((t - 1.0) / TS + 1e-9)
    v = np.where(t < 1.0, 0.2, np.where(kv < 2, 0.2, 0.4))
    return f, v


def test_settle_and_overshoot_of_dead_beat_responses():
    f, v = ideal()
    m = run_metrics(record(f, v))
    assert m["force"]["settle_samples"] == 3
    assert m["force"]["step_overshoot_pct"] == pytest.approx(0.0)
    assert m["velocity"]["settle_samples"] == 2
    assert m["contact_lost_s"] == 0.0


def test_rms_is_over_the_stated_window_at_ts():
    f, v = ideal()
    f = f.copy()
    f[:100] = 0.0                       # before 0.1 s: outside the window, ignored
    m = run_metrics(record(f, v))
    # three samples of error 10, 10, 5 N among the 140 samples 0.10, 0.11, ..., 1.49 s
    assert m["force"]["rms_error_N"] == pytest.approx(np.sqrt((100 + 100 + 25) / 140), rel=1e-9)
    assert m["contact_lost_s"] == 0.0   # a reading of 0 N is not a lost contact: the plant's state is


def test_contact_lost_is_the_plants_open_time_summed():
    f, v = ideal()
    open_s = np.zeros(len(f))
    open_s[700:706] = 1e-3             # a 6 ms lift-off while the readings stay at the set-point
    open_s[900] = 3e-4                 # and 0.3 ms inside one joint period
    m = run_metrics(record(f, v, contact_open=open_s))
    assert m["contact_lost_s"] == pytest.approx(6.3e-3, abs=1e-12)


def test_overshoot_and_a_response_that_never_settles():
    f, v = ideal()
    f = f.copy()
    f[(np.arange(len(f)) * TJ >= 0.45) & (np.arange(len(f)) * TJ < 0.46)] = 23.0
    f[-600:-500] = 25.0                 # leaves the band at the end of the window
    m = run_metrics(record(f, v))
    assert m["force"]["step_overshoot_pct"] == pytest.approx(50.0)
    assert m["force"]["settle_samples"] is None


def test_torque_peak_and_saturation_time():
    f, v = ideal()
    tau = np.zeros((len(f), 2))
    tau[100:150, 0] = 500.0
    tau[200, 1] = -321.0
    m = run_metrics(record(f, v, tau))
    assert m["torque"]["peak_Nm"] == [500.0, 321.0]
    assert m["torque"]["saturated_s"] == pytest.approx([0.05, 0.0])
