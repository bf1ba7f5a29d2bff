"""Campaign files and samples: what a file may say, how draws are made, and that a sample is
the run it claims to be (the plant varied, the controller's model kept)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hil.campaign.drive_setup import drive_configuration, read_parameter, run_lockstep
from hil.campaign.inputs import build_run
from hil.campaign.sample import run_sample, sample_inputs
from hil.campaign.spec import CAMPAIGNS_DIR, CampaignError, load_campaign
from hil.experiments.paper import VARIANTS, run_loopback
from hil.experiments.robustness import plant_cases
from hil.scenario import DEFAULT_SCENARIO, load_scenario
from tests.campaign.campaign_files import campaign_file


@pytest.mark.parametrize("name", ["paper_robustness", "tuning_sweep"])
def test_the_shipped_campaigns_load(name):
    c = load_campaign(CAMPAIGNS_DIR / f"{name}.toml")
    assert c.name == name and c.total_samples >= 1000


def test_the_sweep_compares_every_tuning_on_the_same_plants():
    c = load_campaign(CAMPAIGNS_DIR / "tuning_sweep.toml")
    plants = [i.name for i in c.random_inputs]
    a, b = sample_inputs(c, 3), sample_inputs(c, 3 + c.samples)   # replicate 3, two tunings
    assert [a[p] for p in plants] == [b[p] for p in plants]
    assert a["param.boundary_layer_margin"] != b["param.boundary_layer_margin"] or \
        a["controller.rho"] != b["controller.rho"]
    assert sample_inputs(c, 4)["arm.m1"] != a["arm.m1"]


def test_a_draw_does_not_depend_on_the_order_samples_run_in(tmp_path):
    c = campaign_file(tmp_path, "order", 50)
    forward = [sample_inputs(c, i) for i in range(50)]
    backward = [sample_inputs(c, i) for i in reversed(range(50))][::-1]
    assert forward == backward
    m2 = np.array([s["arm.m2"] for s in forward])
    assert 13.6 * 0.7 <= m2.min() and m2.max() <= 13.6 * 1.3 and m2.std() > 1.0


def test_a_sample_is_the_robustness_run_it_names():
    """The sample builder keeps the controller's nominal arm while the plant's changes:
    a 2 kg payload gives the record hil.experiments.robustness gives, array for array."""
    run = build_run(DEFAULT_SCENARIO, {"arm.payload_mass": 2.0}, seed=0)
    assert run.scenario.controller.nominal_arm.payload_mass == 0.0
    assert run.scenario.arm.payload_mass == 2.0
    campaign = dataclasses.replace(load_campaign(CAMPAIGNS_DIR / "paper_robustness.toml"))
    rec, injected = run_lockstep(campaign, run)
    ref = run_loopback(plant_cases(load_scenario())["payload 2 kg"], VARIANTS[0])
    assert injected == 0
    for name, a in ref.arrays().items():
        assert np.array_equal(a, rec.arrays()[name]), name


def test_a_parameter_write_goes_through_the_drive_and_changes_the_run(tmp_path):
    c = campaign_file(tmp_path, "param", 1)
    base = build_run(DEFAULT_SCENARIO, {}, seed=0)
    low = build_run(DEFAULT_SCENARIO, {"param.boundary_layer_margin": 0.0}, seed=0)
    cfg, _ = drive_configuration(c, low)
    assert cfg.boundary_layer_margin == 0.0
    assert read_parameter(c, "boundary_layer_margin") == pytest.approx(1.5)
    a, _ = run_lockstep(c, base)
    b, _ = run_lockstep(c, low)
    assert not np.array_equal(a.tau_cmd, b.tau_cmd)


def test_a_moved_surface_is_unknown_to_the_controller():
    run = build_run(DEFAULT_SCENARIO, {"surface.radius": 0.31, "surface.centre_offset_x": 0.005}, 0)
    assert run.scenario.surface.radius == 0.31 and run.model_scenario.surface.radius == 0.3
    assert run.scenario.surface.centre[0] == pytest.approx(0.505)
    sp = np.array(run.scenario.task.start_point)
    assert abs(run.scenario.surface.signed_distance(sp)) < 1e-9


def test_wire_faults_of_a_sample_are_injected_and_seeded(tmp_path):
    c = campaign_file(tmp_path, "wire", 2, extra="""
[[vary]]
name = "wire.drop.FORCE_MEAS"
uniform = [0.01, 0.02]
""")
    a, b = run_sample(c, 0), run_sample(c, 0)
    assert a["status"] == "ok" and a["wire_injected"] > 0
    assert a["wire_injected"] == b["wire_injected"] and a["m.force.rms_error_N"] == b["m.force.rms_error_N"]


@pytest.mark.parametrize("body, says", [
    ("[campaign]\nname='x'\nsamples=0\nseed=1\n[[vary]]\nname='arm.m1'\nscale=[0.9,1.1]", "samples = 0"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1\n[[vary]]\nname='arm.mass'\nscale=[0.9,1.1]", "arm.<key> takes"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1\n[[vary]]\nname='param.nope'\nuniform=[0,1]", "writable parameter"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1\n[[vary]]\nname='arm.m1'\nuniform=[2,1]", "low must not exceed"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1\n[[vary]]\nname='arm.m1'\nuniform=[1,2]\nnormal=[1,1]", "exactly one of"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1\nvariant='fast'\n[[vary]]\nname='arm.m1'\nuniform=[1,2]", "variant"),
    ("[campaign]\nname='x y'\nsamples=5\nseed=1\n[[vary]]\nname='arm.m1'\nuniform=[1,2]", "name"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1", "at least one [[vary]]"),
    ("[campaign]\nname='x'\nsamples=5\nseed=1\n[[vary]]\nname='wire.drop.NOPE'\nuniform=[0,1]", "wire.<fault>"),
])
def test_a_bad_campaign_file_is_refused_naming_the_key(tmp_path, body, says):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(CampaignError) as e:
        load_campaign(path)
    assert says in str(e.value) and "bad.toml" in str(e.value)


def test_sample_ids_outside_the_campaign_are_refused(tmp_path):
    c = campaign_file(tmp_path, "ids", 3)
    with pytest.raises(CampaignError, match="samples 0 to 2"):
        c.plan(3)
    assert math.isfinite(sample_inputs(c, 2)["arm.m2"])


def test_a_campaign_of_the_paper_literal_run_gets_its_laws(tmp_path):
    c = campaign_file(tmp_path, "literal", 1, extra="")
    literal = dataclasses.replace(c, variant="paper_literal")
    run = build_run(DEFAULT_SCENARIO, {}, seed=0)
    cfg, _ = drive_configuration(literal, run)
    assert cfg.boundary_layer_margin == 0.0
    assert float(cfg.force_integral_weight) == pytest.approx(0.05)
    default_cfg, _ = drive_configuration(c, run)
    assert default_cfg.boundary_layer_margin == pytest.approx(1.5)


def test_controller_inputs_take_the_parameter_names_and_refuse_the_earlier_ones():
    """controller.rho sets both joints' rho1 and rho2 (the scenario's keys, named as the drive's
    parameters); controller.rho_1 and controller.torque_saturation were the earlier names."""
    from hil.campaign.inputs import check_input_name
    run = build_run(DEFAULT_SCENARIO, {"controller.rho": 150.0, "controller.tau_max2": 400.0}, 0)
    c = run.scenario.controller
    assert (c.rho1, c.rho2, c.tau_max1, c.tau_max2) == (150.0, 150.0, 500.0, 400.0)
    for old, new in (("rho_1", "rho1"), ("torque_saturation", "tau_max")):
        with pytest.raises(ValueError, match=rf"'controller.{old}' is now controller.{new}\b"):
            check_input_name(f"controller.{old}")
