"""Planar 2R kinematics and nominal dynamics of the core against finite differences."""
import numpy as np

from .conftest import paper_config


def forward(fw, cfg, q, qd):
    kin = fw.ffi.new("hdc_arm_kinematics *")
    fw.lib.hdc_arm_forward(fw.ffi.addressof(cfg.arm), list(q) + [0.0] * 4, list(qd) + [0.0] * 4, kin)
    tip = np.array([kin.tip[0], kin.tip[1]])
    jac = np.array([[kin.jac.e[i][j] for j in range(2)] for i in range(2)])
    jdqd = np.array([kin.jdot_qdot[0], kin.jdot_qdot[1]])
    return tip, jac, jdqd


def test_forward_kinematics_matches_geometry(fw64):
    cfg = paper_config(fw64)
    q = np.array([0.7, -1.2])
    tip, _, _ = forward(fw64, cfg, q, [0, 0])
    expected = 0.5 * np.array([np.cos(q[0]) + np.cos(q.sum()), np.sin(q[0]) + np.sin(q.sum())])
    assert np.allclose(tip, expected, atol=1e-14)


def test_jacobian_and_jdot_qdot_match_finite_differences(fw64):
    cfg = paper_config(fw64)
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 2)
        qd = rng.uniform(-3, 3, 2)
        tip, jac, jdqd = forward(fw64, cfg, q, qd)
        num_j = np.column_stack([(forward(fw64, cfg, q + h * e, qd)[0]
                                  - forward(fw64, cfg, q - h * e, qd)[0]) / (2 * h)
                                 for e in np.eye(2)])
        assert np.allclose(jac, num_j, atol=1e-8)
        # J-dot q-dot = d/dt (J(q(t)) q-dot) along q(t) = q + t q-dot at fixed q-dot
        num_jdqd = (forward(fw64, cfg, q + h * qd, qd)[1] @ qd
                    - forward(fw64, cfg, q - h * qd, qd)[1] @ qd) / (2 * h)
        assert np.allclose(jdqd, num_jdqd, atol=1e-6)


def dynamics(fw, cfg, q, qd):
    b = fw.ffi.new("hdc_mat *")
    n = fw.ffi.new("real_t[6]")
    fw.lib.hdc_arm_dynamics(fw.ffi.addressof(cfg.arm), list(q) + [0.0] * 4, list(qd) + [0.0] * 4, b, n)
    return np.array([[b.e[i][j] for j in range(2)] for i in range(2)]), np.array([n[0], n[1]])


def test_nominal_model_matches_lagrangian(fw64):
    """B(q) and n(q, q-dot) against the energy of the arm: B from the kinetic energy's Hessian,
    gravity from the potential's gradient, Coriolis from d/dt(dT/dq-dot) - dT/dq."""
    cfg = paper_config(fw64)
    cfg.arm.payload_mass = 2.0
    l1 = l2 = 0.5
    m1, m2, mp, g = 25.0, 13.6, 2.0, 9.81

    def points(q):
        e = np.array([l1 * np.cos(q[0]), l1 * np.sin(q[0])])
        t = e + np.array([l2 * np.cos(q[0] + q[1]), l2 * np.sin(q[0] + q[1])])
        return e, t

    def potential(q):
        e, t = points(q)
        return g * (m1 * e[1] / 2 + m2 * (e[1] + t[1]) / 2 + mp * t[1])

    def kinetic(q, qd):
        h = 1e-7
        # rods: translational KE of the COM plus rotation about it
        def com(qq):
            e, t = points(qq)
            return e / 2, (e + t) / 2, t
        c0 = com(q)
        c1 = com(q + h * qd)
        v = [(b - a) / h for a, b in zip(c0, c1)]
        w1, w2 = qd[0], qd[0] + qd[1]
        return 0.5 * (m1 * v[0] @ v[0] + m2 * v[1] @ v[1] + mp * v[2] @ v[2]
                      + m1 * l1**2 / 12 * w1**2 + m2 * l2**2 / 12 * w2**2)

    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 2)
        qd = rng.uniform(-2, 2, 2)
        b, n = dynamics(fw64, cfg, q, qd)
        assert np.allclose(b, b.T) and np.all(np.linalg.eigvalsh(b) > 0)
        # B: q-dot^T B q-dot = 2 T
        assert abs(qd @ b @ qd - 2 * kinetic(q, qd)) < 1e-4
        h = 1e-6
        grav = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(2)])
        _, n_static = dynamics(fw64, cfg, q, [0, 0])
        assert np.allclose(n_static, grav, atol=1e-6)
        # Coriolis/centrifugal: c = B-dot q-dot - 1/2 d(q-dot^T B q-dot)/dq
        bdot = (dynamics(fw64, cfg, q + h * qd, qd)[0] - dynamics(fw64, cfg, q - h * qd, qd)[0]) / (2 * h)
        dq_quad = np.array([(qd @ dynamics(fw64, cfg, q + h * e, qd)[0] @ qd
                             - qd @ dynamics(fw64, cfg, q - h * e, qd)[0] @ qd) / (2 * h)
                            for e in np.eye(2)])
        coriolis = bdot @ qd - 0.5 * dq_quad
        assert np.allclose(n - n_static, coriolis, atol=1e-5)
