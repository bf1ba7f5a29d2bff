"""Figures of merit of a run, with exactly the meanings the paper task specifies (issue 3):
force and velocity errors sampled at Ts, step overshoot and settling in samples of Ts, torque
peaks and time in saturation, contact loss, and what the bus carried.

Contact loss is the plant's: the time its contact constraint was open (lambda = 0), counted at
every integration step (RunRecord.contact_open_s). The spring's reading once per joint cycle
cannot see a lift-off between two samples, and off the surface it still reads the proof mass's
own inertia and weight (issue 13: a 6 ms lift-off read 0.01-0.5 N at every sample)."""
from __future__ import annotations

from typing import Any

import numpy as np

from protocol.bus_budget import worst_case_bits

from hil.bench.lockstep import RunRecord

FORCE_STEP = (0.4, 1.0, 10.0, 20.0, 1.0)     # t_step, window end, from, to, band (N)
VELOCITY_STEP = (1.0, 1.5, 0.2, 0.4, 0.02)   # t_step, window end, from, to, band (m/s)
RMS_WINDOW = (0.1, 1.5)
BITRATE = 1_000_000


def _sampled(rec: RunRecord) -> np.ndarray:
    """Indices of the records at the task sampling instants k Ts."""
    ratio = int(round(rec.task_period / rec.joint_period))
    return np.arange(0, len(rec.t), ratio)


def step_response(t: np.ndarray, y: np.ndarray, step: tuple[float, ...]) -> dict[str, Any]:
    """Overshoot (% of the step) and settling (samples until y stays inside the band) of one
    sampled step y0 -> y1 at t_step, judged until t_end; step = (t_step, t_end, y0, y1, band).
    Settling is None when y leaves the band again before t_end."""
    t_step, t_end, y0, y1, band = step
    eps = 1e-9
    win = (t >= t_step - eps) & (t < t_end - eps)
    ys = y[win]
    overshoot = float(np.max((ys - y1) / (y1 - y0)) * 100.0) if ys.size else None
    outside = np.nonzero(np.abs(ys - y1) > band)[0]
    if ys.size == 0 or (outside.size and outside[-1] == ys.size - 1):
        settle = None   # never stays inside the band before the window ends
    else:
        settle = int(outside[-1] + 1) if outside.size else 0
    return {"step_overshoot_pct": overshoot, "settle_samples": settle}


def contact_lost_s(rec: RunRecord) -> float | None:
    """Time out of contact over the run (s); None when the record did not measure it (a
    metric that is None breaks its bound: unknown is not "never lost")."""
    if rec.contact_open_s is None:
        return None
    return float(np.sum(rec.contact_open_s))


def run_metrics(rec: RunRecord) -> dict[str, Any]:
    idx = _sampled(rec)
    t = rec.t[idx]
    eps = 1e-9
    rms_win = (t >= RMS_WINDOW[0] - eps) & (t <= RMS_WINDOW[1] + eps)

    f_c, f_d = rec.force_normal[idx], rec.force_desired[idx]
    v, v_d = rec.velocity_tangential[idx], rec.velocity_desired[idx]
    force = {"rms_error_N": float(np.sqrt(np.mean((f_d - f_c)[rms_win] ** 2)))}
    force.update(step_response(t, f_c, FORCE_STEP))
    velocity = {"rms_error_mps": float(np.sqrt(np.mean((v_d - v)[rms_win] ** 2)))}
    velocity.update(step_response(t, v, VELOCITY_STEP))

    tau = rec.tau_cmd
    saturated = np.abs(tau) >= rec.torque_limit - 0.02  # one wire LSB (0.02 N m) below
    torque = {
        "peak_Nm": [float(x) for x in np.max(np.abs(tau), axis=0)],
        "saturated_s": [float(x) for x in saturated.sum(axis=0) * rec.joint_period],
    }
    bits = sum(worst_case_bits(f.msg.dlc) for f in rec.frames)
    span = (rec.frames[-1].timestamp - rec.frames[0].timestamp) if len(rec.frames) > 1 else 0.0
    span = max(span, rec.joint_period)
    return {
        "force": force,
        "velocity": velocity,
        "torque": torque,
        "contact_lost_s": contact_lost_s(rec),
        "bus": {
            "frames": len(rec.frames),
            "e2e_errors": int(rec.bench_e2e_errors + rec.drive_e2e_errors),
            "load_pct": float(100.0 * bits / (BITRATE * span)),
        },
        "stop_reason": rec.stop_reason,
    }
