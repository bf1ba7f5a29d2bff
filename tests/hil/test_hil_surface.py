"""Surface geometry: normal = grad phi, Hessian = grad n, the dH[v]v formula, sensor gap."""
from __future__ import annotations

import numpy as np
import pytest

from hil.plant.surface import CircleSurface, LineSurface

SURFACES = [
    CircleSurface((0.5, 0.0), 0.3, "outside"),
    CircleSurface((0.2, -0.1), 0.8, "inside"),
    LineSurface((0.1, 0.2), (1.0, 2.0)),
]


def _points(rng, surface, n=10):
    pts = []
    while len(pts) < n:
        p = rng.uniform(-0.8, 0.9, 2)
        if isinstance(surface, CircleSurface) and np.hypot(*(p - surface.centre)) < 0.05:
            continue
        pts.append(p)
    return pts


@pytest.mark.parametrize("surface", SURFACES)
def test_normal_is_gradient_and_hessian_is_its_jacobian(surface, rng):
    h = 1e-6
    for p in _points(rng, surface):
        grad = np.array([(surface.signed_distance(p + h * e) - surface.signed_distance(p - h * e)) / (2 * h)
                         for e in np.eye(2)])
        np.testing.assert_allclose(surface.normal(p), grad, atol=1e-8)
        assert np.linalg.norm(surface.normal(p)) == pytest.approx(1.0, abs=1e-14)
        jac = np.column_stack([(surface.normal(p + h * e) - surface.normal(p - h * e)) / (2 * h) for e in np.eye(2)])
        np.testing.assert_allclose(surface.hessian(p), jac, atol=1e-7)
        n, t = surface.normal(p), surface.tangent(p)
        assert t @ n == pytest.approx(0.0, abs=1e-15) and n[0] * t[1] - n[1] * t[0] == pytest.approx(1.0)


@pytest.mark.parametrize("surface", SURFACES)
def test_hessian_directional_derivative_formula(surface, rng):
    # d^2/ds^2 n(p + s v) = dH[v] v = -k^2 (2 (n.v)(t.v) t + (t.v)^2 n)
    h = 1e-4
    for p in _points(rng, surface):
        v = rng.normal(size=2)
        fd = (surface.normal(p + h * v) - 2 * surface.normal(p) + surface.normal(p - h * v)) / h**2
        n, t, k = surface.normal(p), surface.tangent(p), surface.level_curvature(p)
        formula = -k * k * (2 * (n @ v) * (t @ v) * t + (t @ v) ** 2 * n)
        np.testing.assert_allclose(formula, fd, atol=1e-5 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("surface", SURFACES)
def test_sensor_gap_along_the_normal_line(surface, rng):
    for p in _points(rng, surface):
        for eta in (-0.01, 0.0, 0.003):
            ps = p + eta * surface.normal(p)
            assert surface.gap(ps) == pytest.approx(surface.signed_distance(p) + eta, abs=1e-14)
        assert surface.signed_distance(surface.closest_point(p)) == pytest.approx(0.0, abs=1e-14)


def test_circle_sides_and_curvature_signs():
    out = CircleSurface((0.5, 0.0), 0.3, "outside")
    inside = CircleSurface((0.5, 0.0), 0.3, "inside")
    top = np.array([0.5, 0.3])
    np.testing.assert_allclose(out.normal(top), [0.0, 1.0])
    np.testing.assert_allclose(inside.normal(top), [0.0, -1.0])
    np.testing.assert_allclose(out.tangent(top), [-1.0, 0.0])     # counter-clockwise at the top
    assert out.signed_distance((0.5, 0.4)) == pytest.approx(0.1)
    assert inside.signed_distance((0.5, 0.2)) == pytest.approx(0.1)
    assert out.surface_curvature() == pytest.approx(1 / 0.3)
    assert inside.surface_curvature() == pytest.approx(-1 / 0.3)
    assert LineSurface().surface_curvature() == 0.0


def test_degenerate_geometry_is_refused():
    with pytest.raises(ValueError, match="centre"):
        CircleSurface((0.5, 0.0), 0.3).normal((0.5, 0.0))
    with pytest.raises(ValueError, match="radius"):
        CircleSurface((0.0, 0.0), -1.0)
    with pytest.raises(ValueError, match="non-zero"):
        LineSurface((0.0, 0.0), (0.0, 0.0))
