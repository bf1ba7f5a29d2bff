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

The geometry is one compiled function, ``surface_local(kind, params, px, py) -> (phi, nx, ny,
k)`` (hil.plant.jit): every surface describes itself as ``(kind, params)``, the plant's compiled
kernel calls ``surface_local`` per substep and the Python method ``local(px, py)`` calls the same
function; the other methods are numpy conveniences built on ``local``.  Where the normal is
undefined (the centre of a circle) ``surface_local`` returns NaNs and ``local`` raises.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hil.plant.jit import kernel

Vec = NDArray[np.float64]
CircleSide = Literal["outside", "inside"]
SurfaceParams = tuple[float, float, float, float]

__all__ = ["Surface", "SurfaceBase", "CircleSurface", "LineSurface", "CircleSide", "SurfaceParams",
           "surface_local", "cpython_hypot", "normal_undefined", "CIRCLE_OUTSIDE", "CIRCLE_INSIDE", "LINE"]

# surface kinds of surface_local; params: circle (cx, cy, radius, 0), line (x0, y0, nx, ny)
CIRCLE_OUTSIDE = 0
CIRCLE_INSIDE = 1
LINE = 2
_T27 = 134217729.0                  # Veltkamp splitter 2**27 + 1


@kernel
def cpython_hypot(x: float, y: float) -> float:
    """CPython 3.11's ``math.hypot(x, y)`` (Modules/mathmodule.c, vector_norm), operation for
    operation: lossless power-of-two scaling, Dekker-split exact squares, compensated sums and a
    differential correction of the square root.  libm's ``hypot`` (what numba would call) differs
    from it in the last bit for ~0.6 % of arguments, which would break bit-identity with the
    validated plain-Python plant."""
    x = abs(x)
    y = abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    mx = x if x > y else y
    if mx == 0.0:
        return mx
    max_e = math.frexp(mx)[1]
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    frac3 = 0.0
    if max_e >= -1023:
        scale = math.ldexp(1.0, -max_e)
        for v in (x, y):
            v *= scale
            t = v * _T27
            hi = t - (t - v)
            lo = v - hi
            v = hi * hi
            oldcsum = csum
            csum += v
            frac1 += (oldcsum - csum) + v
            v = 2.0 * hi * lo
            oldcsum = csum
            csum += v
            frac2 += (oldcsum - csum) + v
            frac3 += lo * lo
        h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
        t = h * _T27
        hi = t - (t - h)
        lo = h - hi
        v = -hi * hi
        oldcsum = csum
        csum += v
        frac1 += (oldcsum - csum) + v
        v = -2.0 * hi * lo
        oldcsum = csum
        csum += v
        frac2 += (oldcsum - csum) + v
        v = -lo * lo
        oldcsum = csum
        csum += v
        frac3 += (oldcsum - csum) + v
        v = csum - 1.0 + (frac1 + frac2 + frac3)
        return (h + v / (2.0 * h)) / scale
    for v in (x, y):                # subnormal maximum: ldexp(1, -max_e) would overflow
        v /= mx
        v = v * v
        oldcsum = csum
        csum += v
        frac1 += (oldcsum - csum) + v
    return mx * math.sqrt(csum - 1.0 + frac1)


@kernel
def surface_local(kind: int, params: SurfaceParams, px: float, py: float
                  ) -> tuple[float, float, float, float]:
    """(signed distance, normal x, normal y, level-set curvature) at (px, py) of the surface
    ``(kind, params)``; all NaN where the normal is undefined (within 1e-9 m of a circle's
    centre)."""
    if kind == LINE:
        nx = params[2]
        ny = params[3]
        return nx * (px - params[0]) + ny * (py - params[1]), nx, ny, 0.0
    dx = px - params[0]
    dy = py - params[1]
    r = cpython_hypot(dx, dy)
    if r < 1e-9:
        return math.nan, math.nan, math.nan, math.nan
    if kind == CIRCLE_OUTSIDE:
        return r - params[2], dx / r, dy / r, 1.0 / r
    return params[2] - r, -dx / r, -dy / r, -1.0 / r


def normal_undefined(px: float, py: float) -> ValueError:
    """The error for a point where surface_local returned NaNs."""
    return ValueError(f"point ({px:.6g}, {py:.6g}) is at the circle centre: the surface normal is "
                      "undefined there; keep the tip away from the centre")


@runtime_checkable
class Surface(Protocol):
    """What the contact plant needs from a surface: its ``(kind, params)`` for surface_local."""

    @property
    def kind(self) -> int:
        """CIRCLE_OUTSIDE, CIRCLE_INSIDE or LINE."""
        ...

    @property
    def params(self) -> SurfaceParams:
        """The four floats surface_local reads for this kind."""
        ...

    def local(self, px: float, py: float) -> tuple[float, float, float, float]:
        """(signed distance, normal x, normal y, level-set curvature) at the point (px, py)."""
        ...


def _point(p: ArrayLike) -> tuple[float, float]:
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.shape != (2,):
        raise ValueError(f"expected a 2-D point, got shape {np.shape(p)}")
    return float(arr[0]), float(arr[1])


class SurfaceBase:
    """``local`` and numpy conveniences built on it, for a subclass that sets ``kind`` and
    ``params``."""

    kind: int
    params: SurfaceParams

    def local(self, px: float, py: float) -> tuple[float, float, float, float]:
        px, py = float(px), float(py)
        phi, nx, ny, k = surface_local(self.kind, self.params, px, py)
        if phi != phi and math.isfinite(px) and math.isfinite(py):
            raise normal_undefined(px, py)
        return phi, nx, ny, k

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

    @property
    def kind(self) -> int:
        return CIRCLE_OUTSIDE if self.side == "outside" else CIRCLE_INSIDE

    @property
    def params(self) -> SurfaceParams:
        return (self.centre[0], self.centre[1], self.radius, 0.0)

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

    @property
    def kind(self) -> int:
        return LINE

    @property
    def params(self) -> SurfaceParams:
        return (self.point[0], self.point[1], self.normal_vector[0], self.normal_vector[1])

    def surface_curvature(self) -> float:
        return 0.0
