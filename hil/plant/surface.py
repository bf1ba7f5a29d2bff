"""Rigid planar surfaces the sensor touches: circle (arm outside or inside) and straight line.

Every surface is described by its signed distance ``phi(p)`` (positive on the arm's side,
zero on the surface).  The fields the plant needs at a point ``p`` are

* ``n(p) = grad phi`` -- the unit normal, pointing from the surface towards the arm side;
* ``t(p) = R(+90 deg) n = (-n_y, n_x)`` -- the unit tangent (for a circle with the arm outside
  this is the counter-clockwise direction about the centre, for the inside case clockwise);
* ``k(p)`` -- the curvature of the level set of ``phi`` through ``p``, so that the Hessian of
  ``phi`` is ``H = k (I - n n^T)``.  For the circle outside ``k = 1/|p - c|``, inside
  ``k = -1/|p - c|``, for the line ``k = 0``.  On the surface itself ``k`` is the surface
  curvature seen from the arm (positive = convex towards the arm).

Because these are constant-curvature curves, the level-set curvature satisfies
``grad k = -k^2 n`` and the directional derivative of the Hessian is
``dH[v] v = -k^2 (2 (n.v) (t.v) t + (t.v)^2 n)``; the plant uses it for the sensor mass's
velocity-product acceleration.

``local(px, py) -> (phi, nx, ny, k)`` works on plain floats (the plant's inner loop); the other
methods are numpy conveniences.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec = NDArray[np.float64]
CircleSide = Literal["outside", "inside"]

__all__ = ["Surface", "SurfaceBase", "CircleSurface", "LineSurface", "CircleSide"]


@runtime_checkable
class Surface(Protocol):
    """What the contact plant needs from a surface."""

    def local(self, px: float, py: float) -> tuple[float, float, float, float]:
        """(signed distance, normal x, normal y, level-set curvature) at the point (px, py)."""
        ...


def _point(p: ArrayLike) -> tuple[float, float]:
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.shape != (2,):
        raise ValueError(f"expected a 2-D point, got shape {np.shape(p)}")
    return float(arr[0]), float(arr[1])


class SurfaceBase:
    """numpy conveniences built on ``local``."""

    def local(self, px: float, py: float) -> tuple[float, float, float, float]:  # pragma: no cover
        raise NotImplementedError

    def signed_distance(self, p: ArrayLike) -> float:
        """phi(p): distance to the surface, positive on the arm's side."""
        return self.local(*_point(p))[0]

    def gap(self, sensor_position: ArrayLike) -> float:
        """Gap of the sensor mass (its signed distance; <= 0 means touching/penetrating)."""
        return self.signed_distance(sensor_position)

    def normal(self, p: ArrayLike) -> Vec:
        """Unit normal n(p), from the surface towards the arm side."""
        _, nx, ny, _ = self.local(*_point(p))
        return np.array([nx, ny])

    def tangent(self, p: ArrayLike) -> Vec:
        """Unit tangent t(p) = (-n_y, n_x)."""
        _, nx, ny, _ = self.local(*_point(p))
        return np.array([-ny, nx])

    def level_curvature(self, p: ArrayLike) -> float:
        """Curvature k(p) of the level set of phi through p (Hessian of phi = k (I - n n^T))."""
        return self.local(*_point(p))[3]

    def hessian(self, p: ArrayLike) -> Vec:
        """Hessian of phi at p, i.e. the Jacobian of the normal field."""
        _, nx, ny, k = self.local(*_point(p))
        n = np.array([nx, ny])
        return k * (np.eye(2) - np.outer(n, n))

    def closest_point(self, p: ArrayLike) -> Vec:
        """Foot point of p on the surface, p - phi(p) n(p)."""
        x, y = _point(p)
        phi, nx, ny, _ = self.local(x, y)
        return np.array([x - phi * nx, y - phi * ny])

    def surface_curvature(self) -> float:  # pragma: no cover - overridden
        """Curvature of the surface seen from the arm (positive = convex towards the arm)."""
        raise NotImplementedError


@dataclass(frozen=True)
class CircleSurface(SurfaceBase):
    """Circle of given centre and radius; the arm is ``outside`` (pushing towards the centre)
    or ``inside`` (pushing away from it)."""

    centre: tuple[float, float] = (0.5, 0.0)
    radius: float = 0.3
    side: CircleSide = "outside"

    def __post_init__(self) -> None:
        cx, cy = _point(self.centre)
        object.__setattr__(self, "centre", (cx, cy))
        r = float(self.radius)
        if not (math.isfinite(r) and r > 0.0):
            raise ValueError(f"CircleSurface.radius = {self.radius!r}: must be finite and > 0")
        object.__setattr__(self, "radius", r)
        if self.side not in ("outside", "inside"):
            raise ValueError(f"CircleSurface.side = {self.side!r}: must be 'outside' or 'inside'")

    def local(self, px: float, py: float) -> tuple[float, float, float, float]:
        dx = px - self.centre[0]
        dy = py - self.centre[1]
        r = math.hypot(dx, dy)
        if r < 1e-9:
            raise ValueError(
                f"point ({px:.6g}, {py:.6g}) is at the circle centre: the surface normal is "
                "undefined there; keep the tip away from the centre"
            )
        if self.side == "outside":
            return r - self.radius, dx / r, dy / r, 1.0 / r
        return self.radius - r, -dx / r, -dy / r, -1.0 / r

    def surface_curvature(self) -> float:
        return 1.0 / self.radius if self.side == "outside" else -1.0 / self.radius

    def point_at_angle(self, angle: float) -> Vec:
        """Point of the circle at the polar angle ``angle`` (rad) about the centre."""
        return np.array(
            [self.centre[0] + self.radius * math.cos(angle),
             self.centre[1] + self.radius * math.sin(angle)]
        )


@dataclass(frozen=True)
class LineSurface(SurfaceBase):
    """Straight line through ``point`` with unit ``normal`` (normalised on construction),
    the normal pointing towards the arm's side."""

    point: tuple[float, float] = (0.0, 0.0)
    normal_vector: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _point(self.point))
        nx, ny = _point(self.normal_vector)
        norm = math.hypot(nx, ny)
        if not (math.isfinite(norm) and norm > 1e-12):
            raise ValueError(f"LineSurface.normal_vector = {self.normal_vector!r}: must be non-zero")
        object.__setattr__(self, "normal_vector", (nx / norm, ny / norm))

    def local(self, px: float, py: float) -> tuple[float, float, float, float]:
        nx, ny = self.normal_vector
        return nx * (px - self.point[0]) + ny * (py - self.point[1]), nx, ny, 0.0

    def surface_curvature(self) -> float:
        return 0.0
