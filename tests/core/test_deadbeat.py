"""The discrete task laws against the paper's claims, on the ideal plants they were designed for."""
import numpy as np
import pytest

TS = 0.01


def velocity_loop(fw, v_desired, steps, kvi=0.0):
    """Integrator alpha-dot_{k+1} = alpha-dot_k + Ts a_k (18) with the one-step delay: the value
    computed at k is the one applied over [k+1, k+2)."""
    g = fw.ffi.new("hdc_deadbeat_velocity_gains *")
    st = fw.ffi.new("hdc_deadbeat_velocity_state *")
    fw.lib.hdc_deadbeat_velocity_gains_derive(TS, g)
    g.kvi = kvi
    g.integral_limit = 1e9
    fw.lib.hdc_deadbeat_velocity_reset(st)
    v, a_applied, out = 0.0, 0.0, []
    for k in range(steps):
        out.append(v)
        a_next = fw.lib.hdc_deadbeat_velocity_step(g, st, TS, v_desired(k) - v)
        v += TS * a_applied
        a_applied = a_next
    return np.array(out)


def test_velocity_gains_are_eq_19(fw):
    g = fw.ffi.new("hdc_deadbeat_velocity_gains *")
    fw.lib.hdc_deadbeat_velocity_gains_derive(TS, g)
    assert g.kv1 == pytest.approx(1 / TS) and g.kv2 == -1.0


def test_velocity_dead_beat_in_two_samples(fw):
    v = velocity_loop(fw, lambda k: 0.2 if k < 10 else 0.4, 30)
    assert np.allclose(v[2:10], 0.2, atol=1e-6)          # zero error from the 2nd sample on
    assert abs(v[1] - 0.2) > 0.1                         # ... and not before: two poles at z=0
    assert np.allclose(v[12:], 0.4, atol=1e-6)
    assert abs(v[11] - 0.4) > 0.1


def test_velocity_integral_removes_constant_disturbance(fw):
    """Without integral action a constant acceleration disturbance leaves a velocity error;
    the optional integral (position) action removes it."""
    def run(kvi):
        g = fw.ffi.new("hdc_deadbeat_velocity_gains *")
        st = fw.ffi.new("hdc_deadbeat_velocity_state *")
        fw.lib.hdc_deadbeat_velocity_gains_derive(TS, g)
        g.kvi, g.integral_limit = kvi, 1e9
        fw.lib.hdc_deadbeat_velocity_reset(st)
        v, a_applied = 0.0, 0.0
        for _ in range(300):
            a_next = fw.lib.hdc_deadbeat_velocity_step(g, st, TS, 0.3 - v)
            v += TS * (a_applied - 0.5)
            a_applied = a_next
        return v
    assert abs(run(0.0) - 0.3) > 1e-3
    assert abs(run(0.1 / TS**2) - 0.3) < 1e-5


def force_loop(fw, f_desired, steps, k_star_true=1e4, k_star_model=1e4, weight=0.0,
               mode=0, disturbance=0.0):
    """Double integrator beta-ddot = a (20), exact ZOH discretisation (24), F_c = -k beta,
    one-step delay; the controller believes k* = k_star_model."""
    g = fw.ffi.new("hdc_deadbeat_force_gains *")
    st = fw.ffi.new("hdc_deadbeat_force_state *")
    fw.lib.hdc_deadbeat_force_gains_derive(TS, weight, g)
    g.k_star, g.integral_limit, g.integral_mode = k_star_model, 1e9, mode
    fw.lib.hdc_deadbeat_force_reset(st)
    beta = -f_desired(0) / k_star_true
    beta_dot, a_applied, out = 0.0, 0.0, []
    for k in range(steps):
        fc = -k_star_true * beta
        out.append(fc)
        a_next = fw.lib.hdc_deadbeat_force_step(g, st, TS, f_desired(k), fc, beta_dot)
        acc = a_applied + disturbance
        beta += TS * beta_dot + 0.5 * TS * TS * acc
        beta_dot += TS * acc
        a_applied = a_next
    return np.array(out)


def test_force_gains_are_eq_26(fw):
    g = fw.ffi.new("hdc_deadbeat_force_gains *")
    fw.lib.hdc_deadbeat_force_gains_derive(TS, 0.0, g)
    assert g.kf1 == pytest.approx(1 / TS**2)
    assert g.kf2 == pytest.approx(-5 / (2 * TS))
    assert g.kf3 == -2.0 and g.kf4 == 0.0


def test_force_step_follows_eq_27(fw):
    """F_c/F_d = (z+1)/(2 z^3) = z^-2/2 + z^-3/2: the step response is 0, 0, 1/2, 1, 1, ..."""
    tol = 1e-4 if fw.precision == "f32" else 1e-9
    f = force_loop(fw, lambda k: 10.0 if k < 5 else 20.0, 20)
    resp = (f[5:] - 10.0) / 10.0
    assert np.allclose(resp[:4], [0.0, 0.0, 0.5, 1.0], atol=tol)
    assert np.allclose(resp[3:], 1.0, atol=tol)   # exact after three samples


@pytest.mark.parametrize("factor", [0.5, 1.5])
def test_force_wrong_k_star_changes_only_the_transient(fw, factor):
    """The paper's remark after (22): F_c is measured, so a wrong k* leaves no steady error."""
    f = force_loop(fw, lambda k: 10.0 if k < 5 else 20.0, 200, k_star_true=1e4 * factor)
    nominal = force_loop(fw, lambda k: 10.0 if k < 5 else 20.0, 200)
    assert abs(f[-1] - 20.0) < 1e-3
    assert np.max(np.abs(f[5:15] - nominal[5:15])) > 0.5   # the transient did change


def test_force_constant_disturbance_needs_the_integral(fw):
    """A constant acceleration disturbance (the missing centripetal term v^2/r) leaves a
    steady force error 3 Ts^2 d k* without K_f4; with either integral mode it vanishes."""
    d = 0.4**2 / 0.3
    plain = force_loop(fw, lambda k: 20.0, 300, disturbance=d)
    assert abs(plain[-1] - (20.0 - 3 * TS**2 * d * 1e4)) < 0.05   # F_c < F_d, as in Section 5
    for mode in (0, 1):
        integ = force_loop(fw, lambda k: 20.0, 300, disturbance=d, weight=0.2, mode=mode)
        assert abs(integ[-1] - 20.0) < 1e-3


def test_model_error_integral_keeps_the_dead_beat_step(fw):
    """The model-error integral leaves the nominal step response exactly (27); the plain
    error integral overshoots on the same step."""
    tol = 1e-4 if fw.precision == "f32" else 1e-9
    step = lambda k: 10.0 if k < 5 else 20.0
    model = force_loop(fw, step, 40, weight=0.2, mode=1)
    assert np.allclose((model[5:] - 10) / 10, [0, 0, 0.5] + [1.0] * 32, atol=tol)
    plain = force_loop(fw, step, 40, weight=0.2, mode=0)
    assert np.max(plain) > 23.0


def continuous_force(fw, steps, m_d, d_d, delay_fraction):
    """The discretised law (23) on the same contact, with the output applied after a
    fraction of Ts (the paper's Tr = 5 ms on Ts = 10 ms)."""
    g = fw.ffi.new("hdc_continuous_force_gains *")
    st = fw.ffi.new("hdc_continuous_state *")
    g.m_d, g.d_d, g.k_i, g.integral_limit = m_d, d_d, 0.0, 1e9
    st.integral = 0.0
    k_star, beta, beta_dot, a_old = 1e4, -1e-3, 0.0, 0.0
    out = []
    for k in range(steps):
        fc = -k_star * beta
        out.append(fc)
        a_new = fw.lib.hdc_continuous_force_step(g, st, TS, 10.0 if k < 5 else 20.0, fc, beta_dot)
        for a, dt in ((a_old, delay_fraction * TS), (a_new, (1 - delay_fraction) * TS)):
            beta += dt * beta_dot + 0.5 * dt * dt * a
            beta_dot += dt * a
        a_old = a_new
    return np.array(out)


def test_continuous_law_matches_its_model_when_sampled_fast(fw64):
    """With a slow design (omega_n Ts << 1) the discretised (23) behaves as (21): the step of
    a 0.7-damped second order system overshoots about 4.6 %."""
    m_d = 1e4 / 10.0**2                     # omega_n = 10 rad/s
    d_d = 2 * 0.7 * np.sqrt(1e4 * m_d)
    f = continuous_force(fw64, 200, m_d, d_d, 0.0)
    overshoot = (f.max() - 20.0) / 10.0
    assert 0.02 < overshoot < 0.08
    assert abs(f[-1] - 20.0) < 0.05
