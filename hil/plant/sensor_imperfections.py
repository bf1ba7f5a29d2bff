"""Optional non-idealities of the joint encoders and the tip force sensor (all off by default).

* Encoder resolution: ``counts_per_rev`` > 0 quantises each joint angle to the nearest multiple
  of ``2 pi / counts_per_rev`` (the centre of the count, so the static error is zero-mean and
  bounded by half a count).
* Joint velocity: ``velocity_measurement = "exact"`` passes the true qdot through;
  ``"encoder_difference"`` differences the quantised angles between successive measurements
  (``(q_k - q_{k-1}) / (t_k - t_{k-1})``; 0 at the first measurement, and the previous value
  if the time has not advanced).  ``velocity_quantum`` > 0 then rounds the velocity to that
  quantum (rad/s).
* Force: per sensor axis (normal, tangential), ``reading = true + offset + noise`` with
  ``noise ~ N(0, force_noise_std^2)`` drawn from ``numpy.random.default_rng(seed)``, two draws
  per measurement (normal first).  With zero std no draws happen.  Runs are deterministic for
  a given seed and call sequence.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

VelocityMeasurement = Literal["exact", "encoder_difference"]

__all__ = ["ImperfectionParams", "SensorImperfections", "VelocityMeasurement"]


@dataclass(frozen=True)
class ImperfectionParams:
    """Sensor non-idealities; the defaults are an ideal sensor set."""

    encoder_counts_per_rev: int = 0
    velocity_measurement: VelocityMeasurement = "exact"
    velocity_quantum: float = 0.0
    force_noise_std: float = 0.0
    force_offset: tuple[float, float] = (0.0, 0.0)
    seed: int = 0

    def __post_init__(self) -> None:
        if int(self.encoder_counts_per_rev) != self.encoder_counts_per_rev or self.encoder_counts_per_rev < 0:
            raise ValueError("encoder_counts_per_rev must be an integer >= 0 (0 = ideal encoder)")
        if self.velocity_measurement not in ("exact", "encoder_difference"):
            raise ValueError("velocity_measurement must be 'exact' or 'encoder_difference'")
        for name in ("velocity_quantum", "force_noise_std"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        offset = tuple(float(v) for v in self.force_offset)
        if len(offset) != 2 or not all(math.isfinite(v) for v in offset):
            raise ValueError("force_offset must be two finite numbers [normal, tangential] in N")
        object.__setattr__(self, "force_offset", offset)

    @property
    def encoder_quantum(self) -> float:
        """Angle quantum of the encoders (rad), 0 if ideal."""
        n = self.encoder_counts_per_rev
        return 2.0 * math.pi / n if n > 0 else 0.0


def _quantise(value: float, quantum: float) -> float:
    return round(value / quantum) * quantum if quantum > 0.0 else value


class SensorImperfections:
    """Applies ImperfectionParams to true joint and force values; holds the differencing and
    random-number state."""

    def __init__(self, params: ImperfectionParams | None = None) -> None:
        self.params = params if params is not None else ImperfectionParams()
        self.reset()

    def reset(self) -> None:
        """Forget the differencing history and reseed the noise generator."""
        p = self.params
        # ideal encoders pass (q, qdot) through: joints() is called every joint period
        self._ideal_joints = (p.encoder_quantum == 0.0 and p.velocity_measurement == "exact"
                              and p.velocity_quantum == 0.0)
        self._rng = np.random.default_rng(self.params.seed)
        self._prev_t: float | None = None
        self._prev_q: tuple[float, float] = (0.0, 0.0)
        self._prev_qd: tuple[float, float] = (0.0, 0.0)

    def joints(self, t: float, q: tuple[float, float], qdot: tuple[float, float]
               ) -> tuple[tuple[float, float], tuple[float, float]]:
        """Measured (q, qdot) from the true ones at time t."""
        if self._ideal_joints:
            return q, qdot
        p = self.params
        dq = p.encoder_quantum
        qm = (_quantise(q[0], dq), _quantise(q[1], dq))
        if p.velocity_measurement == "exact":
            qdm = qdot
        elif self._prev_t is None:
            qdm = (0.0, 0.0)
        elif t > self._prev_t:
            h = t - self._prev_t
            qdm = ((qm[0] - self._prev_q[0]) / h, (qm[1] - self._prev_q[1]) / h)
        else:
            qdm = self._prev_qd
        if self._prev_t is None or t > self._prev_t:
            self._prev_t, self._prev_q, self._prev_qd = t, qm, qdm
        vq = p.velocity_quantum
        return qm, (_quantise(qdm[0], vq), _quantise(qdm[1], vq))

    def forces(self, normal: float, tangential: float) -> tuple[float, float]:
        """Measured (normal, tangential) force components along the sensor axes (n, t)."""
        p = self.params
        fn = normal + p.force_offset[0]
        ft = tangential + p.force_offset[1]
        if p.force_noise_std > 0.0:
            noise = self._rng.normal(0.0, p.force_noise_std, size=2)
            fn += float(noise[0])
            ft += float(noise[1])
        return fn, ft
