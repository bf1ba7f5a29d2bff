"""The sliding-mode joint law (10)-(16) on one joint with an unknown bounded disturbance."""
import numpy as np

RHO = 100.0
B_TRUE = 2.0
B0 = 2.6          # the controller's nominal inertia is 30 % off


def run(fw, disturbance, phi=0.0, dt=1e-4, t_end=0.5, sigma0=0.8):
    p = fw.ffi.new("hdc_sliding_params *")
    p.rho[0], p.phi[0], p.tau_max[0], p.b0[0] = RHO, phi, 1e4, B0
    qd_des = lambda t: 0.5 * np.sin(3 * t)
    qdd_des = lambda t: 1.5 * np.cos(3 * t)
    qd = qd_des(0.0) + sigma0
    sig = fw.ffi.new("real_t[1]")
    us = fw.ffi.new("real_t[1]")
    u0 = fw.ffi.new("real_t[1]")
    tau = fw.ffi.new("real_t[1]")
    ts, sigmas = [], []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        fw.lib.hdc_sliding_surface(1, [qd], [qd_des(t)], sig)          # (11)
        fw.lib.hdc_sliding_switching_term(p, 1, sig, us)               # (16)
        u0[0] = B0 * qdd_des(t)                                        # (13), paper's u0
        fw.lib.hdc_sliding_torque(p, 1, u0, us, fw.ffi.NULL, tau)      # (10)
        qd += dt * (tau[0] + disturbance(t)) / B_TRUE
        ts.append(t)
        sigmas.append(sig[0])
    return np.array(ts), np.abs(np.array(sigmas))


def reaching_bound(dmax, sigma0=0.8):
    """From (15): |d sigma/dt| >= (rho - |Delta|)/B while sliding is not reached, with the
    nominal-model error folded into the disturbance bound."""
    model_error = abs(B0 - B_TRUE) * 1.5  # |Delta B q-ddot_d|
    return sigma0 * B_TRUE / (RHO - dmax - model_error)


def test_relay_reaches_the_surface_in_finite_time(fw):
    dmax = 60.0
    d = lambda t: dmax * np.sin(40 * t)
    t, s = run(fw, d)
    t_reach = reaching_bound(dmax)
    after = s[t > t_reach]
    # chattering band of a relay sampled at dt: one step of (rho + d) dt / B
    assert np.max(after) < (RHO + dmax + 10) * 1e-4 / B_TRUE * 1.5
    assert np.min(s[t < 0.5 * reaching_bound(0.0)]) > 0.1   # and it was not there from the start


def test_boundary_layer_keeps_sigma_inside_the_layer(fw):
    dmax = 60.0
    phi = 0.05
    t, s = run(fw, lambda t: dmax * np.sign(np.sin(25 * t)), phi=phi, dt=1e-3)
    after = s[t > reaching_bound(dmax) + 0.05]
    assert np.max(after) <= phi * (dmax + 10) / RHO * 1.1 + 1e-6   # sat gain balances |d| < rho
    assert np.max(after) > 1e-4                                   # continuous law: not exact


def test_disturbance_above_rho_is_not_rejected(fw):
    t, s = run(fw, lambda t: 1.5 * RHO)
    assert np.min(s[t > 0.1]) > 1.0      # sigma runs away, it never reaches the surface
    assert s[-1] > s[len(s) // 2]


def test_torque_saturates_and_reports_which_joint(fw):
    p = fw.ffi.new("hdc_sliding_params *")
    for i in range(2):
        p.rho[i], p.phi[i], p.tau_max[i], p.b0[i] = 100.0, 0.0, 500.0, 1.0
    tau = fw.ffi.new("real_t[2]")
    mask = fw.lib.hdc_sliding_torque(p, 2, [700.0, 10.0], [-100.0, 50.0], fw.ffi.NULL, tau)
    assert list(tau) == [500.0, 60.0] and mask == 0b01
    mask = fw.lib.hdc_sliding_torque(p, 2, [-450.0, 10.0], [-100.0, 50.0], fw.ffi.NULL, tau)
    assert list(tau) == [-500.0, 60.0] and mask == 0b01
