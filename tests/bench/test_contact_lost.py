"""Issue 13: contact loss is the plant's contact state at every integration step, not the
spring's reading once per joint cycle. A lift-off between two joint samples is counted even
though the sensor reads > 0 at every sample (off the surface it still reads the proof mass's
own dynamics)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import drivecore
from hil.bench.firmware_config import firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.lockstep import Bench, RunRecord
from hil.bench.sync_bus import SynchronousBus
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS
from hil.plant.arm_dynamics import jacobian
from hil.plant.contact_plant import ContactPlant, PlantState
from hil.scenario import Scenario, load_scenario

TJ = 1e-3


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario()


def test_a_gap_that_closes_within_one_joint_period_is_counted(scenario):
    """The proof mass starts 20 um off the surface with its spring compressed to 10 N: the
    spring closes the gap in 0.2 ms. Both samples, at 0 and 1 ms, read 10 N and find the
    sensor in contact; the steps in between did not."""
    plant = ContactPlant.from_scenario(scenario)
    s = plant.state
    gap = 20e-6
    plant.reset(PlantState(0.0, s.q, s.qdot, s.eta + gap, 0.0))   # gap = phi(tip) + eta
    assert not plant.outputs().in_contact and plant.measure().normal_force > 9.0
    hold = plant.holding_torque()
    plant.step(hold, TJ)
    assert plant.outputs().in_contact and plant.measure().normal_force > 0.0
    assert 1 <= plant.open_steps < round(TJ / plant.dt)             # part of the period only
    # the same period in ten calls counts the same steps: a running count, not a last-call one
    again = ContactPlant.from_scenario(scenario)
    again.reset(PlantState(0.0, s.q, s.qdot, s.eta + gap, 0.0))
    for _ in range(10):
        again.step(hold, plant.dt)
    assert again.open_steps == plant.open_steps


def test_a_plant_that_stays_pressed_has_no_open_step(scenario):
    plant = ContactPlant.from_scenario(scenario)
    for _ in range(50):
        plant.step(plant.holding_torque(), TJ)
    assert plant.open_steps == 0 and plant.outputs().in_contact


def _pull_off_plant(t0: float, pull: float, duration: float) -> type[ContactPlant]:
    """The plant with a force pulling the tip off the surface (along n) for `duration` from t0,
    added to the drive's torques: a knock the controller does not know about."""
    class PulledOff(ContactPlant):
        def step(self, tau, duration_s):   # type: ignore[no-untyped-def]
            if t0 - 1e-9 <= self.time < t0 + duration - 1e-9:
                o = self.outputs()
                tau = np.asarray(tau, dtype=float) + jacobian(self.arm, o.q).T @ (pull * o.normal)
            super().step(tau, duration_s)
    return PulledOff


def _run_pulled_off(scenario: Scenario) -> RunRecord:
    fw = drivecore.load("f32")
    drive = InProcessDrive(None, firmware_config(fw, scenario, VARIANTS[0]), fw)
    with SynchronousBus(drive, channel="hdc-contact-lost") as bus:
        bench = Bench(scenario, bus)
        bench.plant = _pull_off_plant(0.2, 1600.0, TJ).from_scenario(scenario)
        return bench.run()


def test_a_lift_off_between_joint_samples_is_contact_lost(scenario):
    """A 1 ms pull-off of 1600 N at t = 0.2 s lifts the sensor off for a few ms, while its
    spring still reads 0.4-4 N at every 1 ms sample: counting readings <= 0 (the metric before
    issue 13) finds no contact lost; the plant's contact state finds it."""
    short = dataclasses.replace(scenario, task=dataclasses.replace(scenario.task, duration=0.3))
    rec = _run_pulled_off(short)
    m = run_metrics(rec)
    assert m["stop_reason"] == "completed"
    assert np.all(rec.force_normal > 0.0), "the pulse should leave the spring reading > 0"
    assert int(np.sum(rec.force_normal <= 0.0)) == 0          # what the old metric counted
    assert m["contact_lost_s"] is not None and m["contact_lost_s"] >= 2 * TJ
    # it is the periods around the pulse, each at most one period, whole plant steps
    open_s = rec.contact_open_s
    assert open_s is not None and np.all((open_s >= 0.0) & (open_s <= TJ + 1e-12))
    lost = rec.t[open_s > 0.0]
    assert lost.min() >= 0.2 - 1e-9 and lost.max() < 0.2 + 0.02
    steps = open_s / short.simulation.dt
    assert np.allclose(steps, np.round(steps), atol=1e-6)


def test_a_record_that_did_not_measure_contact_says_so():
    """A record built without contact_open_s (no per-step contact state) reports None, which
    breaks the contact bound (hil.experiments.task_bounds), rather than 0 s."""
    n = 300
    rec = RunRecord(
        t=np.arange(n) * TJ, q=np.zeros((n, 2)), qdot=np.zeros((n, 2)), tau_cmd=np.zeros((n, 2)),
        tau_applied=np.zeros((n, 2)), drive_state=np.full(n, 2), force_normal=np.full(n, 10.0),
        force_desired=np.full(n, 10.0), velocity_tangential=np.zeros(n),
        velocity_desired=np.zeros(n), contact_force=np.full(n, 10.0), in_contact=np.ones(n, bool),
        tip=np.zeros((n, 2)), joint_period=TJ, task_period=10 * TJ, torque_limit=500.0)
    assert run_metrics(rec)["contact_lost_s"] is None
    from hil.experiments.task_bounds import bound_violations
    assert any(v.startswith("contact_lost_s") for v in bound_violations(run_metrics(rec)))
