"""host.run_summary on the synthetic run (known answers) and on a real bench run."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.plant.arm_dynamics import ArmParams, forward_kinematics, jacobian
from hil.experiments.metrics import step_response
from hil.plant.surface import LineSurface
from host.bus_log import decode_messages, drive_state_names, read_bus_log
from host.run_summary import (Arm, compare, compare_rows, format_table, render_summary,
                              summarize, task_signals, tip_kinematics)

from .conftest import synthetic_frames, t_rel, write_log

# the synthetic tip is at (0.5, 0.5) moving along +x; the force is -F along y:
# a line whose normal (towards the arm) is -y has tangent t = (-n_y, n_x) = +x
SURFACE = LineSurface(point=(0.0, 0.6), normal_vector=(0.0, -1.0))


@pytest.fixture(scope="module")
def summary(synthetic):
    return summarize(decode_messages(synthetic.messages), surface=SURFACE)


def test_kinematics_equal_hil_arm_dynamics():
    rng = np.random.default_rng(1)
    q = rng.uniform(-3, 3, (50, 2))
    dq = rng.uniform(-2, 2, (50, 2))
    arm = ArmParams(l1=0.7, l2=0.4)
    p, v = tip_kinematics(q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], Arm(0.7, 0.4))
    for i in range(50):
        np.testing.assert_allclose(p[i], forward_kinematics(arm, q[i]), atol=1e-12)
        np.testing.assert_allclose(v[i], jacobian(arm, q[i]) @ dq[i], atol=1e-12)


def test_segments_start_at_each_set_point_step(summary):
    segs = summary.segments
    assert len(segs) == 3
    assert [s.t_start for s in segs] == pytest.approx([0.0, t_rel(200, "FORCE_MEAS"),
                                                       t_rel(400, "FORCE_MEAS")], abs=1e-9)
    assert [s.samples for s in segs] == [20, 20, 20]
    assert (segs[1].f_d_from, segs[1].f_d_to) == pytest.approx((10.0, 20.0))
    assert (segs[2].v_d_from, segs[2].v_d_to) == pytest.approx((0.2, 0.3))
    assert segs[0].force_overshoot_pct is None and segs[0].velocity_settle_samples is None
    assert segs[1].velocity_overshoot_pct is None       # only the force stepped there
    assert segs[2].force_overshoot_pct is None          # only the speed stepped there


def test_force_step_figures(summary):
    s = summary.segments[1]
    assert s.force_overshoot_pct == pytest.approx(30.0, abs=0.01)   # 23 N on a 10 -> 20 step
    assert s.force_settle_samples == 4                              # 10, 15, 23, 21.5 outside 1 N
    errors = np.array([10.0, 5.0, -3.0, -1.5, -0.5] + [0.0] * 15)
    assert s.force_rms_N == pytest.approx(np.sqrt(np.mean(errors ** 2)), abs=1e-4)
    assert summary.segments[0].force_rms_N == pytest.approx(0.0, abs=1e-4)


def test_velocity_step_figures(summary):
    s = summary.segments[2]
    assert s.velocity_overshoot_pct == pytest.approx(30.0, abs=0.05)   # 0.33 on 0.2 -> 0.3
    assert s.velocity_settle_samples == 2
    errors = np.array([0.1, -0.03] + [0.0] * 18)
    assert s.velocity_rms_mps == pytest.approx(np.sqrt(np.mean(errors ** 2)), abs=1e-5)


def test_the_step_figures_are_hil_metrics_own(summary, synthetic):
    """Same numbers as hil.experiments.metrics' step rule on the same samples, with another band."""
    log = decode_messages(synthetic.messages)
    sig = task_signals(log, surface=SURFACE)
    t0 = t_rel(200, "FORCE_MEAS")
    m = step_response(sig.force_t, sig.force, (t0, t_rel(400, "FORCE_MEAS"), 10.0, 20.0, 2.0))
    s = summarize(log, surface=SURFACE, force_band_N=2.0).segments[1]
    assert s.force_overshoot_pct == pytest.approx(m["step_overshoot_pct"])
    assert s.force_settle_samples == m["settle_samples"] == 3     # 21.5 is inside 2 N


def test_peaks_states_and_counters(summary):
    assert summary.peak_tau_Nm == pytest.approx((123.46, 77.7), abs=0.01)
    assert summary.segments[1].peak_tau_Nm == pytest.approx((123.46, 0.0), abs=0.01)
    assert summary.segments[2].peak_tau_Nm == pytest.approx((0.0, 77.7), abs=0.01)
    names = drive_state_names()
    tis = summary.time_in_state_s
    assert list(tis) == [names[v] for v in (0, 1, 2, 3)]
    assert tis[names[0]] == pytest.approx(0.05, abs=1e-6)
    assert tis[names[1]] == pytest.approx(0.05, abs=1e-6)
    assert tis[names[2]] == pytest.approx(0.40, abs=1e-6)
    assert tis[names[3]] == pytest.approx(t_rel(599, "TORQUE_CMD") - t_rel(500, "TORQUE_CMD"),
                                          abs=1e-6)
    assert summary.drive_e2e_errors == 3 and summary.deadline_misses == 2
    assert summary.joint_tick_time_max_us == pytest.approx(15.5)
    assert summary.host_e2e_rejects == {}


def test_without_a_surface_force_is_the_norm_and_speed_unsigned(synthetic):
    log = decode_messages(synthetic.messages)
    sig = task_signals(log)
    assert not sig.has_surface and sig.f_normal is None and sig.v_tangential is None
    np.testing.assert_allclose(sig.force, np.hypot(sig.fx, sig.fy))
    s = summarize(log)
    assert s.force_label == "force_magnitude"
    assert s.segments[1].force_overshoot_pct == pytest.approx(30.0, abs=0.01)
    # with the surface the normal of a line along -y is F.n = -fy: a wrong sign would show
    with_surface = task_signals(log, surface=SURFACE)
    np.testing.assert_allclose(with_surface.f_normal, -with_surface.fy, atol=1e-9)
    np.testing.assert_allclose(with_surface.f_tangential, 0.0, atol=1e-9)
    np.testing.assert_allclose(with_surface.v_tangential, with_surface.vx, atol=1e-9)


def test_host_rejects_are_in_the_summary(tmp_path):
    syn = synthetic_frames(corrupt=[("DRIVE_STATUS", 100), ("TORQUE_CMD", 101)])
    s = summarize(read_bus_log(write_log(tmp_path / "bad.asc", syn.messages)))
    assert s.host_e2e_rejects == {"WRONG_CRC": 2} and s.host_e2e_total == 2


def test_bench_run_normal_force_and_tangential_velocity(bench_run):
    """The normal and tangential components computed from the bus (base-frame force, joint
    measurements, kinematics, the scenario's circle) equal what the bench recorded."""
    rec, sc = bench_run.record, bench_run.scenario
    log = read_bus_log(bench_run.log_path)
    sig = task_signals(log, surface=sc.surface, arm=Arm(sc.arm.l1, sc.arm.l2))
    n_task = len(rec.t[::10])
    # FORCE_MEAS: the pre-roll's, then one per task sample of the run, then the final cycle's
    fn_run = sig.f_normal[-(n_task + 1):-1]
    np.testing.assert_allclose(fn_run, rec.force_normal[::10], atol=2e-4)
    n = len(rec.t)
    vt_run = sig.v_tangential[-(n + 1):-1]
    np.testing.assert_allclose(vt_run, rec.velocity_tangential, atol=2e-5)


def test_bench_run_summary(bench_run):
    log = read_bus_log(bench_run.log_path)
    s = summarize(log, surface=bench_run.scenario.surface)
    assert len(s.segments) == 3
    force_seg, speed_seg = s.segments[1], s.segments[2]
    assert force_seg.force_settle_samples is not None and force_seg.force_settle_samples <= 15
    assert 0.0 <= force_seg.force_overshoot_pct <= 25.0
    assert speed_seg.velocity_settle_samples is not None
    assert s.host_e2e_total == 0 and s.drive_e2e_errors == 0
    rec = bench_run.record
    assert max(s.peak_tau_Nm) >= float(np.max(np.abs(rec.tau_cmd))) - 0.02
    assert 0 < s.bus_load_pct < 60


def test_render_is_an_aligned_table(summary):
    text = render_summary(summary)
    lines = text.splitlines()[1:]
    header, rule = lines[0], lines[1]
    value_end = len(rule)            # the right-aligned value column ends with the rule
    for line in lines[2:]:
        assert len(line) == value_end, line
    assert any("seg 1 force overshoot [%]" in ln and ln.endswith("30") for ln in lines)


def test_compare_gives_the_differences(summary, synthetic):
    msgs = synthetic_frames(corrupt=[("TORQUE_CMD", 10)]).messages
    other = summarize(decode_messages(msgs), surface=SURFACE, force_band_N=2.0)
    rows = {r[0]: r for r in compare_rows(summary, other)}
    _, a, b, d = rows["seg 1 force settle [samples]"]
    assert (a, b, d) == (4, 3, -1)
    _, a, b, d = rows["E2E rejects host (total)"]
    assert (a, b, d) == (0, 1, 1)
    assert rows["E2E rejects host WRONG_CRC"][1] is None      # only B has it
    assert rows["E2E rejects host WRONG_CRC"][3] is None
    text = compare(summary, other, labels=("before", "after"))
    assert "after - before" in text
    line = next(ln for ln in text.splitlines() if ln.startswith("seg 1 force settle"))
    assert line.split()[-3:] == ["4", "3", "-1"]


def test_format_table_alignment():
    text = format_table(("name", "x"), [("a", 1.5), ("long name", None), ("b", math.nan)])
    lines = text.splitlines()
    assert lines[0] == "name         x"
    assert lines[2] == "a          1.5"
    assert lines[3] == "long name    -"
    assert lines[4] == "b          nan"
