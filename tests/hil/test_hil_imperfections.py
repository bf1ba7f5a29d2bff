"""Encoder quantisation, velocity differencing, seeded force noise and offsets."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.plant.contact_plant import ContactPlant
from hil.plant.sensor_imperfections import ImperfectionParams, SensorImperfections


def test_ideal_by_default(plant):
    m, o = plant.measure(), plant.outputs()
    assert np.array_equal(m.q, o.q) and np.array_equal(m.qdot, o.qdot)
    assert np.array_equal(m.force, o.force) and m.normal_force == o.normal_force


def test_encoder_quantisation_is_within_half_a_count(rng):
    imp = SensorImperfections(ImperfectionParams(encoder_counts_per_rev=1000))
    quantum = 2 * math.pi / 1000
    for k in range(200):
        q = tuple(rng.uniform(-3, 3, 2))
        qm, _ = imp.joints(k * 1e-3, q, (0.0, 0.0))
        for a, b in zip(qm, q):
            assert abs(a - b) <= quantum / 2 + 1e-15
            assert abs(a / quantum - round(a / quantum)) < 1e-9


def test_encoder_difference_velocity():
    imp = SensorImperfections(ImperfectionParams(encoder_counts_per_rev=2**20,
                                                 velocity_measurement="encoder_difference"))
    _, qd0 = imp.joints(0.0, (0.1, 0.2), (9.0, 9.0))
    assert qd0 == (0.0, 0.0)                                  # no history yet
    _, qd1 = imp.joints(1e-3, (0.1 + 1e-3, 0.2 - 2e-3), (9.0, 9.0))
    quantum = 2 * math.pi / 2**20
    assert qd1[0] == pytest.approx(1.0, abs=quantum / 1e-3) and qd1[1] == pytest.approx(-2.0, abs=quantum / 1e-3)
    _, qd2 = imp.joints(1e-3, (0.5, 0.5), (9.0, 9.0))         # same time: previous estimate
    assert qd2 == qd1
    imp2 = SensorImperfections(ImperfectionParams(velocity_quantum=0.01))
    assert imp2.joints(0.0, (0.0, 0.0), (0.1234, -0.0049))[1] == pytest.approx((0.12, -0.0))


def test_force_noise_is_seeded_and_offset_applied():
    params = ImperfectionParams(force_noise_std=0.5, force_offset=(1.0, -0.3), seed=3)
    a, b = SensorImperfections(params), SensorImperfections(params)
    ra = np.array([a.forces(10.0, 2.0) for _ in range(4000)])
    rb = np.array([b.forces(10.0, 2.0) for _ in range(4000)])
    assert np.array_equal(ra, rb)
    np.testing.assert_allclose(ra.mean(axis=0), [11.0, 1.7], atol=0.05)
    np.testing.assert_allclose(ra.std(axis=0), [0.5, 0.5], rtol=0.05)
    c = SensorImperfections(ImperfectionParams(force_noise_std=0.5, seed=4))
    assert not np.array_equal(ra[:, 0] - 1.0, np.array([c.forces(10.0, 2.0)[0] for _ in range(4000)]))


def test_plant_measurement_applies_imperfections_on_sensor_axes(arm, sensor, circle, start_state):
    imp = ImperfectionParams(encoder_counts_per_rev=4096, force_offset=(0.5, 0.25))
    plant = ContactPlant(arm, sensor, circle, state=start_state, imperfections=imp)
    m, o = plant.measure(), plant.outputs()
    assert m.normal_force == pytest.approx(o.normal_force + 0.5)
    assert m.tangential_force == pytest.approx(0.25)
    np.testing.assert_allclose(m.force, (o.normal_force + 0.5) * o.normal + 0.25 * o.tangent)
    assert np.all(np.abs(m.q - o.q) <= math.pi / 4096 + 1e-15) and not np.array_equal(m.q, o.q)
    plant.reset(start_state)                                 # reset reseeds/clears the history
    assert np.array_equal(plant.measure().q, m.q)


def test_invalid_imperfections_are_refused():
    with pytest.raises(ValueError, match="encoder_counts_per_rev"):
        ImperfectionParams(encoder_counts_per_rev=-1)
    with pytest.raises(ValueError, match="velocity_measurement"):
        ImperfectionParams(velocity_measurement="tacho")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="force_noise_std"):
        ImperfectionParams(force_noise_std=-0.1)
