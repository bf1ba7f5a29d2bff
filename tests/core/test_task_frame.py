"""Task frame (3), errors (4)-(5) and the mapping (9) with its singularity handling."""
import numpy as np
import pytest

from .conftest import paper_config


def frame(fw, surface, tip):
    f = fw.ffi.new("hdc_task_frame *")
    st = fw.lib.hdc_task_frame_compute(surface, tip, f)
    return st, f


def test_circle_outside_frame_at_the_top(fw64):
    cfg = paper_config(fw64)
    st, f = frame(fw64, fw64.ffi.addressof(cfg.surface), [0.5, 0.299])
    assert st == 0
    assert list(f.normal) == pytest.approx([0.0, 1.0])       # towards the arm
    assert list(f.tangent) == pytest.approx([-1.0, 0.0])     # counter-clockwise: towards the base
    assert list(f.contact) == pytest.approx([0.5, 0.3])
    assert f.gap == pytest.approx(-0.001)                    # pressed 1 mm in
    assert f.curvature == pytest.approx(1 / 0.299)


def test_circle_inside_and_line(fw64):
    cfg = paper_config(fw64)
    cfg.surface.side = fw64.lib.HDC_SIDE_INSIDE
    _, f = frame(fw64, fw64.ffi.addressof(cfg.surface), [0.8, 0.0])
    assert list(f.normal) == pytest.approx([-1.0, 0.0]) and f.curvature < 0
    cfg.surface.kind = fw64.lib.HDC_SURFACE_LINE
    cfg.surface.point = [0.0, 0.2]
    cfg.surface.normal = [0.0, 2.0]
    _, f = frame(fw64, fw64.ffi.addressof(cfg.surface), [0.4, 0.25])
    assert list(f.normal) == pytest.approx([0.0, 1.0]) and f.curvature == 0.0
    assert f.gap == pytest.approx(0.05) and list(f.contact) == pytest.approx([0.4, 0.2])


def test_tip_at_the_centre_has_no_frame(fw64):
    cfg = paper_config(fw64)
    st, _ = frame(fw64, fw64.ffi.addressof(cfg.surface), [0.5, 0.0])
    assert st == fw64.lib.HDC_E_SURFACE


def test_rotation_rate_term_is_the_centripetal_acceleration(fw64):
    """Moving tangentially at v on a circle of radius r, n-dot . v = v^2/r: the term eq. (9)
    subtracts when curvature is known, and what K_f4 must absorb when it is not."""
    cfg = paper_config(fw64)
    _, f = frame(fw64, fw64.ffi.addressof(cfg.surface), [0.5, 0.3])
    term = fw64.ffi.new("real_t[2]")
    fw64.lib.hdc_task_frame_rotation_rate_term(f, [-0.4, 0.0], term)
    assert term[1] == pytest.approx(0.4**2 / 0.3) and term[0] == pytest.approx(0.0)


def test_errors_select_force_and_velocity_axes(fw64):
    fe = fw64.ffi.new("real_t[2]")
    ve = fw64.ffi.new("real_t[2]")
    fw64.lib.hdc_task_errors(0b10, 2, [0.0, 20.0], [1.0, 18.0], [0.2, 0.0], [0.15, 0.01], fe, ve)
    assert list(fe) == pytest.approx([0.0, 2.0]) and list(ve) == pytest.approx([0.05, 0.0])


def kinematics(fw, cfg, q, qd):
    kin = fw.ffi.new("hdc_arm_kinematics *")
    fw.lib.hdc_arm_forward(fw.ffi.addressof(cfg.arm), list(q) + [0.0] * 4, list(qd) + [0.0] * 4, kin)
    return kin


def test_task_to_joint_realises_the_task_acceleration(fw64):
    """Away from singularities eq. (9) is exact: J q-ddot + J-dot q-dot = R^T (a_d - R-dot r-dot)."""
    cfg = paper_config(fw64)
    q, qd = np.array([1.2, -1.9]), np.array([0.4, -0.7])
    kin = kinematics(fw64, cfg, q, qd)
    _, f = frame(fw64, fw64.ffi.addressof(cfg.surface), [kin.tip[0], kin.tip[1]])
    jac = np.array([[kin.jac.e[i][j] for j in range(2)] for i in range(2)])
    v = jac @ qd
    qdd = fw64.ffi.new("real_t[6]")
    a = [0.3, -2.0]
    damped = fw64.lib.hdc_task_to_joint(2, kin, f, a, list(v), True,
                                        fw64.ffi.addressof(cfg.singularity), qdd)
    assert not damped
    r = np.array([list(f.tangent), list(f.normal)])
    term = fw64.ffi.new("real_t[2]")
    fw64.lib.hdc_task_frame_rotation_rate_term(f, list(v), term)
    cart = jac @ np.array([qdd[0], qdd[1]]) + np.array([kin.jdot_qdot[0], kin.jdot_qdot[1]])
    assert np.allclose(r @ cart, np.array(a) - np.array([term[0], term[1]]), atol=1e-10)


def test_near_singularity_the_inverse_is_damped_and_bounded(fw):
    """Stretched arm (q2 -> 0): the plain inverse grows like 1/sin q2; the damped one stays
    bounded and continuous, and says it was used."""
    cfg = paper_config(fw)
    qdd = fw.ffi.new("real_t[6]")
    peak = 0.0
    flags = []
    for q2 in np.linspace(-0.2, 0.2, 401):
        kin = kinematics(fw, cfg, [0.3, q2], [0.0, 0.0])
        _, f = frame(fw, fw.ffi.addressof(cfg.surface), [kin.tip[0], kin.tip[1]])
        flags.append(fw.lib.hdc_task_to_joint(2, kin, f, [1.0, 1.0], [0.0, 0.0], False,
                                              fw.ffi.addressof(cfg.singularity), qdd))
        assert np.isfinite(qdd[0]) and np.isfinite(qdd[1])
        peak = max(peak, abs(qdd[0]), abs(qdd[1]))
    assert any(flags) and not all(flags)
    # |q-ddot| <= |J^T| |w| / lambda^2-ish; for this arm and a 1.4 m/s^2 demand, well below 1e3
    assert peak < 1e3
