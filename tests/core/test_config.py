"""The configuration: paper defaults, derived gains, and rejection of invalid values."""
import math

import pytest

from .conftest import paper_config


def status(fw, name):
    return getattr(fw.lib, name)


def test_paper_defaults_are_valid_and_derived(fw):
    cfg = paper_config(fw)
    assert fw.lib.hdc_config_validate(cfg) == fw.lib.HDC_OK
    assert cfg.velocity.kv1 == pytest.approx(100.0) and cfg.velocity.kv2 == -1.0
    assert cfg.force.kf1 == pytest.approx(1e4) and cfg.force.kf2 == pytest.approx(-250.0)
    assert cfg.force.kf3 == -2.0
    assert cfg.force.kf4 == pytest.approx(cfg.force_integral_weight / 0.01**3, rel=1e-6)
    assert list(cfg.sliding.rho)[:2] == [100.0, 100.0]
    assert list(cfg.sliding.tau_max)[:2] == [500.0, 500.0]
    # phi_i = margin rho_i T_joint / B0_ii
    for i in range(2):
        assert cfg.sliding.phi[i] == pytest.approx(
            cfg.boundary_layer_margin * 100.0 * 1e-3 / cfg.sliding.b0[i], rel=1e-6)


def test_gains_follow_ts_when_rederived(fw):
    cfg = paper_config(fw)
    cfg.ts = 0.005
    fw.lib.hdc_config_derive_gains(cfg)
    assert cfg.velocity.kv1 == pytest.approx(200.0)
    assert cfg.force.kf1 == pytest.approx(4e4, rel=1e-6)
    assert cfg.force.kf2 == pytest.approx(-500.0, rel=1e-6)


def test_b0_from_model_is_the_inertia_diagonal(fw64):
    cfg = paper_config(fw64)
    assert fw64.lib.hdc_config_b0_from_model(cfg, [1.4877, -1.8965] + [0.0] * 4) == 0
    # B22 = I2 + m2 lc2^2 = 13.6 * 0.25 / 3, independent of q
    assert cfg.sliding.b0[1] == pytest.approx(13.6 * 0.25 / 3)
    assert 5.0 < cfg.sliding.b0[0] < 6.0


INVALID = [
    ("ts", 0.0, "HDC_E_TS"),
    ("ts", -0.01, "HDC_E_TS"),
    ("ts", math.nan, "HDC_E_NOT_FINITE"),
    ("ts", math.inf, "HDC_E_NOT_FINITE"),
    ("joint_ratio", 0, "HDC_E_JOINT_RATIO"),
    ("task_delay_ticks", 11, "HDC_E_TASK_DELAY"),
    ("force_axes", 4, "HDC_E_SELECTION"),
    ("force.k_star", 0.0, "HDC_E_K_STAR"),
    ("force.k_star", math.nan, "HDC_E_NOT_FINITE"),
    ("force.kf1", math.nan, "HDC_E_NOT_FINITE"),
    ("continuous_force.m_d", 0.0, "HDC_E_FORCE_GAINS"),
    ("continuous_force.d_d", -1.0, "HDC_E_FORCE_GAINS"),
    ("velocity.kvi", -1.0, "HDC_E_VELOCITY_GAINS"),
    ("force.integral_limit", -1.0, "HDC_E_INTEGRAL_LIMIT"),
    ("sliding.rho[0]", -1.0, "HDC_E_RHO"),
    ("sliding.rho[1]", math.nan, "HDC_E_NOT_FINITE"),
    ("sliding.phi[1]", -0.1, "HDC_E_BOUNDARY_LAYER"),
    ("sliding.b0[0]", 0.0, "HDC_E_B0"),
    ("sliding.tau_max[1]", 0.0, "HDC_E_TORQUE_LIMIT"),
    ("nominal", 7, "HDC_E_NOMINAL_MODEL"),
    ("law", 9, "HDC_E_LAW"),
    ("arm.kind", 3, "HDC_E_ARM"),
    ("arm.length[0]", 0.0, "HDC_E_ARM"),
    ("arm.mass[1]", math.inf, "HDC_E_NOT_FINITE"),
    ("surface.radius", 0.0, "HDC_E_SURFACE"),
    ("surface.kind", 5, "HDC_E_SURFACE"),
    ("singularity.damping_max", 0.0, "HDC_E_SINGULARITY"),
]


def assign(cfg, path, value):
    obj = cfg
    parts = path.split(".")
    for p in parts[:-1]:
        obj = getattr(obj, p)
    last = parts[-1]
    if last.endswith("]"):
        name, idx = last[:-1].split("[")
        getattr(obj, name)[int(idx)] = value
    else:
        setattr(obj, last, value)


@pytest.mark.parametrize("path,value,code", INVALID, ids=[f"{p}={v}" for p, v, _ in INVALID])
def test_invalid_configuration_is_rejected_with_its_reason(fw, path, value, code):
    cfg = paper_config(fw)
    assign(cfg, path, value)
    got = fw.lib.hdc_config_validate(cfg)
    assert got == getattr(fw.lib, code), fw.ffi.string(fw.lib.hdc_status_name(got)).decode()


def test_controller_refuses_an_invalid_config_and_says_why(fw):
    cfg = paper_config(fw)
    cfg.ts = -1.0
    ctl = fw.ffi.new("hdc_controller *")
    meas = fw.ffi.new("hdc_measurement *")
    meas.q[0], meas.q[1] = 1.5, -1.9
    st = fw.lib.hdc_controller_init(ctl, cfg, meas)
    assert st == fw.lib.HDC_E_TS
    assert "Ts" in fw.ffi.string(fw.lib.hdc_status_name(st)).decode()


def test_line_surface_with_zero_normal_is_rejected(fw):
    cfg = paper_config(fw)
    cfg.surface.kind = fw.lib.HDC_SURFACE_LINE
    cfg.surface.normal[0] = cfg.surface.normal[1] = 0.0
    assert fw.lib.hdc_config_validate(cfg) == fw.lib.HDC_E_SURFACE
