"""The TOML scenario loader: the shipped file, refusals with clear messages, overrides."""
from __future__ import annotations

import copy
import re
import tomllib

import numpy as np
import pytest

from hil.plant.arm_dynamics import ArmParams
from hil.plant.contact_plant import ContactPlant
from hil.scenario import DEFAULT_SCENARIO, ScenarioError, load_scenario, parse_scenario
from hil.plant.surface import CircleSurface, LineSurface


@pytest.fixture
def doc() -> dict:
    with DEFAULT_SCENARIO.open("rb") as fh:
        return tomllib.load(fh)


def test_shipped_scenario_loads_with_the_paper_values():
    s = load_scenario()
    assert s.arm == ArmParams(l1=0.5, l2=0.5, m1=25.0, m2=13.6)
    assert (s.sensor.mass, s.sensor.stiffness, s.sensor.damping) == (0.025, 1e4, 22.13)
    assert s.sensor.damping_ratio == pytest.approx(0.7, abs=1e-3)
    assert s.surface == CircleSurface((0.5, 0.0), 0.3, "outside")
    assert (s.friction.coefficient, s.friction.v_eps) == (0.2, 1e-3)
    assert s.simulation.dt == 1e-4
    t = s.task
    assert (t.duration, t.start_point, t.direction, t.elbow) == (1.5, (0.5, 0.3), "ccw", "up")
    assert [t.force_desired_at(x) for x in (0.0, 0.39, 0.4, 1.5)] == [10.0, 10.0, 20.0, 20.0]
    assert [t.velocity_desired_at(x) for x in (0.0, 0.99, 1.0, 1.5)] == [0.2, 0.2, 0.4, 0.4]
    c = s.controller
    assert (c.ts, c.joint_ratio, c.task_delay, c.rho, c.tau_max, c.k_star) == (
        0.01, 10, 0.01, (100.0, 100.0), (500.0, 500.0), 1e4)
    assert c.b0 is None                                    # the drive computes B0 at the start
    assert (c.curvature_compensation, c.force_integral, c.nominal_model) == (False, True, "paper")
    assert c.joint_period == pytest.approx(1e-3)
    assert s.nominal_arm == s.arm                          # defaults to the plant's
    assert s.imperfections.encoder_counts_per_rev == 0 and s.imperfections.force_noise_std == 0.0


def test_plant_from_scenario_starts_in_contact_at_10N():
    plant = ContactPlant.from_scenario(load_scenario())
    o = plant.outputs()
    assert o.in_contact and o.normal_force == pytest.approx(10.0)
    np.testing.assert_allclose(o.sensor_position, [0.5, 0.3], atol=1e-15)
    assert plant.dt == 1e-4


@pytest.mark.parametrize("section, key", [("arm", "mass1"), ("sensor", "spring"), ("task", "speed"),
                                          ("controller", "kstar"), ("imperfections", "noise")])
def test_unknown_key_is_refused_naming_it_and_the_valid_keys(doc, section, key):
    doc[section][key] = 1.0
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "bad.toml")
    msg = str(err.value)
    assert "bad.toml" in msg and f"[{section}]" in msg and repr(key) in msg and "valid keys" in msg


def test_unknown_section_is_refused(doc):
    doc["plant"] = {"dt": 1e-4}
    with pytest.raises(ScenarioError, match=r"unknown section or key 'plant'.*valid sections"):
        parse_scenario(doc)


@pytest.mark.parametrize("section, key, value, expected", [
    ("arm", "m1", -25.0, r"\[arm\] m1 = -25.0 is out of range; valid: 0 < m1 <= 10000 kg"),
    ("friction", "coefficient", 3.0, r"\[friction\] coefficient = 3.0 is out of range; valid: 0 <= coefficient <= 2"),
    ("simulation", "dt", 1e-3, r"\[simulation\] dt = 0.001 is out of range; valid: 1e-06 <= dt <= 0.0001 s"),
    ("simulation", "dt", 1e-9, r"\[simulation\] dt = 1e-09 is out of range; valid: 1e-06 <= dt <= 0.0001 s"),
    ("controller", "rho2", 0.0, r"\[controller\] rho2 = 0.0 is out of range; valid: 0 < rho2 <= 100000 N m"),
    ("sensor", "stiffness", 0.0, r"\[sensor\] stiffness = 0.0 is out of range"),
    ("surface", "side", "under", r"\[surface\] side = 'under' is not allowed; valid: one of 'outside', 'inside'"),
    ("task", "force_desired_steps", [[0.0, 10.0], [0.4, -5.0]], r"\[task\] force_desired_steps\[1\] value -5.0"),
    ("controller", "joint_ratio", 0, r"\[controller\] joint_ratio = 0 is out of range; valid: 1 <="),
])
def test_out_of_range_value_is_refused_with_its_range(doc, section, key, value, expected):
    doc[section][key] = value
    with pytest.raises(ScenarioError, match=expected):
        parse_scenario(doc)


@pytest.mark.parametrize("section, key, value, expected", [
    ("arm", "m1", "heavy", "must be a number"),
    ("arm", "m1", True, "must be a number"),
    ("controller", "joint_ratio", 10.0, "must be an integer"),
    ("controller", "force_integral", 1, "must be true or false"),
    ("task", "start_point", [0.5], "must be a list of 2 numbers"),
    ("task", "velocity_desired_steps", [[0.5, 0.2]], "must start at 0"),
])
def test_wrong_types_are_refused(doc, section, key, value, expected):
    doc[section][key] = value
    with pytest.raises(ScenarioError, match=expected):
        parse_scenario(doc)


def test_cross_checks(doc):
    bad = copy.deepcopy(doc)
    bad["task"]["start_point"] = [0.5, 0.35]
    with pytest.raises(ScenarioError, match=r"\[task\] start_point .* off the surface"):
        parse_scenario(bad)
    bad = copy.deepcopy(doc)
    bad["controller"]["ts"] = 0.00105
    with pytest.raises(ScenarioError, match=r"ts / joint_ratio .* integer multiple of \[simulation\] dt"):
        parse_scenario(bad)
    bad = copy.deepcopy(doc)
    bad["surface"] = {"type": "circle", "centre": [3.0, 0.0], "radius": 1.5}
    bad["task"]["start_point"] = [1.5, 0.0]
    with pytest.raises(ScenarioError, match="out of reach"):
        parse_scenario(bad)
    bad = copy.deepcopy(doc)
    bad["task"]["force_desired_steps"] = [[0.0, 10.0], [2.0, 20.0]]
    with pytest.raises(ScenarioError, match="after duration"):
        parse_scenario(bad)


def test_nominal_arm_overrides_only_what_it_names(doc):
    doc["arm"]["payload_mass"] = 2.0                         # the robustness case: plant carries 2 kg
    doc["controller"]["nominal_arm"] = {"payload_mass": 0.0}  # ... the controller does not know
    s = parse_scenario(doc)
    assert s.arm.payload_mass == 2.0 and s.nominal_arm.payload_mass == 0.0
    assert s.nominal_arm.m1 == s.arm.m1
    doc["controller"]["nominal_arm"] = {"payload": 0.0}
    with pytest.raises(ScenarioError, match=r"\[controller.nominal_arm\]: unknown key 'payload'"):
        parse_scenario(doc)


def test_other_geometries_are_configuration(doc):
    doc["surface"] = {"type": "line", "point": [0.0, 0.2], "normal": [0.0, 2.0]}
    doc["task"]["start_point"] = [0.6, 0.2]
    s = parse_scenario(doc)
    assert s.surface == LineSurface((0.0, 0.2), (0.0, 1.0))
    plant = ContactPlant.from_scenario(s)
    assert plant.outputs().normal_force == pytest.approx(10.0)
    doc["surface"] = {"type": "circle", "centre": [0.5, 0.2], "radius": 0.5, "side": "inside"}
    doc["task"]["start_point"] = [0.5, -0.3]
    assert parse_scenario(doc).surface.side == "inside"


def test_load_errors_name_the_file(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "broken.toml"
    bad.write_text("[arm\nl1 = 0.5\n")
    with pytest.raises(ScenarioError, match="broken.toml: not valid TOML"):
        load_scenario(bad)
    minimal = tmp_path / "minimal.toml"
    minimal.write_text('[arm]\npayload_mass = 2.0\n')
    s = load_scenario(minimal)                               # everything else: the paper's values
    assert s.arm.payload_mass == 2.0 and s.surface.radius == 0.3


def test_a_run_too_long_to_finish_is_refused_up_front(doc):
    doc["simulation"]["dt"] = 1e-6                      # allowed, for a short task
    doc["task"]["duration"] = 36.0
    assert parse_scenario(doc).task.duration == 36.0    # 36e6 plant steps: the most taken
    doc["task"]["duration"] = 100.0
    with pytest.raises(ScenarioError, match=r"duration = 100.0 s at \[simulation\] dt = 1e-06 s "
                       r"is 1e\+08 plant steps; at most 36,000,000 .*<= 36 s or raise dt"):
        parse_scenario(doc)


def test_files_that_are_not_scenarios_are_refused_clearly(tmp_path):
    latin = tmp_path / "latin1.toml"
    latin.write_bytes('title = "Versuch f\xfcr Kraft"\n'.encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"latin1.toml: not a text file "
                       r"\(the byte at offset 18 is not UTF-8\)"):
        load_scenario(latin)
    with pytest.raises(ScenarioError, match="is a directory: give a scenario .toml file"):
        load_scenario(tmp_path)


def _paper_main(tmp_path, capsys, text: str | bytes) -> tuple[int, str]:
    from hil.experiments.paper import main
    scenario = tmp_path / "bad.toml"
    scenario.write_bytes(text if isinstance(text, bytes) else text.encode())
    code = main(["--scenario", str(scenario), "--out", str(tmp_path / "out")])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("edit, says", [
    (("dt = 1.0e-4", "dt = 1.0e-9"), r"dt = 1e-09 is out of range; valid: 1e-06 <= dt <= 0.0001 s"),
    (("task_delay = 0.01 ", "task_delay = 0.015 "), r"task delay|task_delay"),   # the firmware's
    (("title = ", "titel = "), r"unknown section or key 'titel'"),
])
def test_the_paper_entry_point_refuses_a_bad_scenario_with_a_message(tmp_path, capsys, edit, says):
    """`python -m hil.experiments.paper --scenario BAD`: what is wrong, exit code 2, no
    traceback and nothing run or written, whoever refuses it (the loader or the firmware)."""
    text = DEFAULT_SCENARIO.read_text()
    assert edit[0] in text
    code, err = _paper_main(tmp_path, capsys, text.replace(edit[0], edit[1]))
    assert code == 2
    assert "bad.toml" in err and re.search(says, err), err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_the_paper_entry_point_refuses_a_file_that_is_not_text(tmp_path, capsys):
    code, err = _paper_main(tmp_path, capsys, b"title = \"\xff\"\n")
    assert code == 2 and "bad.toml: not a text file" in err, err


def test_command_lines_refuse_a_bad_scenario_in_one_line_with_exit_code_2(tmp_path, capsys):
    """Every bench entry point (follower, drive_timer, plant_node, vcan) loads its --scenario
    through load_scenario_for: a bad file is a message naming it, not a traceback."""
    import pytest
    from hil.scenario import load_scenario_for
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe not text")
    with pytest.raises(SystemExit) as exit_info:
        load_scenario_for("python -m hil.bench.follower", bad)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("python -m hil.bench.follower: ") and str(bad) in err
    assert "Traceback" not in err


@pytest.mark.parametrize("section, old, value, new", [
    ("controller", "Ts", 0.01, "ts"),
    ("controller", "rho", [100.0, 100.0], "rho1 = <N m> and rho2"),
    ("controller", "torque_saturation", 500.0, "tau_max1 = <N m> and tau_max2"),
    ("controller", "b0_diagonal", [5.5, 1.1], "b0_1 = <kg m^2> and b0_2"),
    ("controller", "continuous_velocity_gain", 33.0, "cont_velocity_k_p"),
    ("task", "normal_force_steps", [[0.0, 10.0]], "force_desired_steps"),
    ("task", "initial_normal_force", 10.0, "initial_force_normal"),
])
def test_an_earlier_key_name_is_refused_naming_the_new_one(doc, section, old, value, new):
    """A scenario file written before the keys took the parameters' and signals' names fails
    with the name to use, not with a list of every valid key."""
    doc[section][old] = value
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "old.toml")
    msg = str(err.value)
    assert f"[{section}]: {old!r} is now called {new}" in msg and "rename it" in msg, msg


def test_b0_1_and_b0_2_go_together(doc):
    doc["controller"]["b0_1"] = 5.5
    with pytest.raises(ScenarioError, match="b0_1 and b0_2 go together"):
        parse_scenario(doc)
    doc["controller"]["b0_2"] = 1.1
    assert parse_scenario(doc).controller.b0 == (5.5, 1.1)


def test_with_controller_refuses_an_earlier_name(doc):
    from hil.scenario import with_controller
    with pytest.raises(ScenarioError, match="'torque_saturation' is now called tau_max1"):
        with_controller(parse_scenario(doc), {"torque_saturation": 400.0})
