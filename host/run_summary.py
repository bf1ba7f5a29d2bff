"""Figures of merit of a recorded run (a host.bus_log.RunLog), per set-point segment, and a
side-by-side comparison of two runs, rendered as aligned plain-text tables.

    s = summarize(read_bus_log("run.blf"), surface=CircleSurface((0.5, 0.0), 0.3))
    print(render_summary(s)); print(compare(s_before, s_after, labels=("before", "after")))

What is measured. FORCE_MEAS carries the force in the base frame. Without a surface the
measured force is |F| = hypot(fx, fy) and the measured velocity the tip speed |v|, compared
with |v_d|. With a surface (anything with hil.plant.surface.Surface's ``local(px, py) -> (phi, nx,
ny, k)``, e.g. hil.plant.surface.CircleSurface) the force is its normal component F.n and the
velocity its tangential component v.t, t = (-n_y, n_x), at the tip, compared with the signed
v_d, as the bench measures them. The tip comes from the joint measurements through the 2R
forward kinematics (link lengths Arm.l1, Arm.l2, 0.5 m each by default), with JOINT2_MEAS
and the force taken at the nearest JOINT1_MEAS (one cycle's measurements are one instant).

Sampling. The figures are taken at the task sampling instants: the FORCE_MEAS timestamps.
Set-points, joint values and velocities are taken from the frame nearest in time (the bench sends a cycle's
FORCE_MEAS, TASK_SETPOINT and joint frames 20 us apart). A segment starts at the first sample
whose f_d or v_d differs from the previous one by more than half its DBC resolution; its
overshoot and settling (in samples of Ts) are hil.experiments.metrics' step figures for the quantity that
stepped, with a band of ``band_fraction`` of the step (10 %, as the bench's 1 N for 10 N and
0.02 m/s for 0.2 m/s) unless an absolute band is given. The first segment has no step.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hil.experiments.metrics import step_response  # the bench's overshoot / settling rule, reused
from hil.plant.surface import Surface
from host.bus_log import RunLog

__all__ = ["Arm", "TaskSignals", "Segment", "RunSummary", "tip_kinematics", "task_signals",
           "summarize", "render_summary", "compare_rows", "compare", "format_table"]


@dataclass(frozen=True)
class Arm:
    """Link lengths of the 2R arm [m]."""

    l1: float = 0.5
    l2: float = 0.5


def tip_kinematics(q1: np.ndarray, q2: np.ndarray, dq1: np.ndarray, dq2: np.ndarray,
                   arm: Arm = Arm()) -> tuple[np.ndarray, np.ndarray]:
    """Tip position p(q) and velocity J(q) dq of the 2R arm, vectorised: two (n, 2) arrays
    (the same formulas as hil.plant.arm_dynamics.forward_kinematics and jacobian)."""
    q1, q2, dq1, dq2 = (np.asarray(a, dtype=float) for a in (q1, q2, dq1, dq2))
    c1, s1 = np.cos(q1), np.sin(q1)
    c12, s12 = np.cos(q1 + q2), np.sin(q1 + q2)
    p = np.column_stack([arm.l1 * c1 + arm.l2 * c12, arm.l1 * s1 + arm.l2 * s12])
    v = np.column_stack([(-arm.l1 * s1 - arm.l2 * s12) * dq1 - arm.l2 * s12 * dq2,
                         (arm.l1 * c1 + arm.l2 * c12) * dq1 + arm.l2 * c12 * dq2])
    return p, v


def _normals(surface: Surface, p: np.ndarray) -> np.ndarray:
    out = np.empty_like(p)
    for i, (x, y) in enumerate(p):
        _, nx, ny, _ = surface.local(float(x), float(y))
        out[i] = (nx, ny)
    return out


# A cycle's frames all come before the SYNC that closes it, well within one joint period.
CYCLE_WINDOW_S = 0.4e-3


def _held(t_src: np.ndarray, y_src: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The set-point the drive used at each task sample: the latest one sent before that
    cycle closed (zero-order hold, as the drive holds it). Nearest-in-time would be wrong for
    a host that sends the next set-point in mid period: it is as near the previous sample."""
    if t_src.size == 0:
        return np.full(t.shape, np.nan)
    i = np.searchsorted(t_src, t + CYCLE_WINDOW_S, side="right") - 1
    out = y_src[np.clip(i, 0, None)].astype(float)
    out[i < 0] = np.nan
    return out


def _nearest(t_src: np.ndarray, y_src: np.ndarray, t: np.ndarray) -> np.ndarray:
    """y_src at the sample of t_src nearest to each t (NaN where t_src is empty)."""
    if len(t_src) == 0:
        return np.full(len(t), np.nan)
    i = np.clip(np.searchsorted(t_src, t), 1, max(len(t_src) - 1, 1))
    if len(t_src) == 1:
        return np.full(len(t), y_src[0])
    left_closer = (t - t_src[i - 1]) <= (t_src[i] - t)
    return np.where(left_closer, y_src[i - 1], y_src[i])


@dataclass(frozen=True)
class TaskSignals:
    """The task-space signals of a run. Force arrays at force_t (the FORCE_MEAS instants),
    velocity arrays at joint_t (the JOINT1_MEAS instants), set-points at setpoint_t."""

    force_t: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    f_abs: np.ndarray
    f_normal: np.ndarray | None       # F.n, with a surface
    f_tangential: np.ndarray | None   # F.t, with a surface
    joint_t: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    v_abs: np.ndarray
    v_tangential: np.ndarray | None   # v.t, with a surface
    v_normal: np.ndarray | None       # v.n, with a surface
    setpoint_t: np.ndarray
    f_d: np.ndarray
    v_d: np.ndarray

    @property
    def has_surface(self) -> bool:
        return self.f_normal is not None

    @property
    def force(self) -> np.ndarray:
        """The force compared with F_d: F.n with a surface, else |F|."""
        return self.f_normal if self.f_normal is not None else self.f_abs

    @property
    def velocity(self) -> np.ndarray:
        """The velocity compared with v_d: v.t with a surface, else |v|."""
        return self.v_tangential if self.v_tangential is not None else self.v_abs

    @property
    def velocity_desired(self) -> np.ndarray:
        """v_d as compared: signed with a surface, |v_d| without."""
        return self.v_d if self.has_surface else np.abs(self.v_d)

    @property
    def force_label(self) -> str:
        """The name of `force` in protocol/signals.toml."""
        return "force_normal" if self.has_surface else "force_magnitude"

    @property
    def velocity_label(self) -> str:
        """The name of `velocity` in protocol/signals.toml."""
        return "velocity_tangential" if self.has_surface else "tip_speed"


def task_signals(log: RunLog, *, surface: Surface | None = None, arm: Arm = Arm()) -> TaskSignals:
    """Force and tip velocity of a run (see the module docstring for what is measured)."""
    tf, fx = log.series("FORCE_MEAS", "fx")
    fy = log.series("FORCE_MEAS", "fy").y
    tj1, q1 = log.series("JOINT1_MEAS", "position")
    dq1 = log.series("JOINT1_MEAS", "velocity").y
    tj2, q2 = log.series("JOINT2_MEAS", "position")
    dq2 = log.series("JOINT2_MEAS", "velocity").y
    ts, f_d = log.series("TASK_SETPOINT", "f_d")
    v_d = log.series("TASK_SETPOINT", "v_d").y

    # the joint grid: JOINT1 instants, JOINT2 interpolated onto them
    q2j, dq2j = _nearest(tj2, q2, tj1), _nearest(tj2, dq2, tj1)
    pj, v = tip_kinematics(q1, q2j, dq1, dq2j, arm)
    f_normal = f_tangential = v_tangential = v_normal = None
    if surface is not None:
        nj = _normals(surface, pj) if len(pj) else np.empty((0, 2))
        v_normal = np.sum(v * nj, axis=1)
        v_tangential = -nj[:, 1] * v[:, 0] + nj[:, 0] * v[:, 1]
        # the tip at the force instants
        qf = [_nearest(tj1, q1, tf), _nearest(tj2, q2, tf)]
        pf, _ = tip_kinematics(qf[0], qf[1], np.zeros(len(tf)), np.zeros(len(tf)), arm)
        if len(tj1) == 0 or len(tj2) == 0:
            f_normal = f_tangential = np.full(len(tf), np.nan)
        else:
            nf = _normals(surface, pf)
            f_normal = fx * nf[:, 0] + fy * nf[:, 1]
            f_tangential = -fx * nf[:, 1] + fy * nf[:, 0]
    return TaskSignals(force_t=tf, fx=fx, fy=fy, f_abs=np.hypot(fx, fy), f_normal=f_normal,
                       f_tangential=f_tangential, joint_t=tj1, vx=v[:, 0], vy=v[:, 1],
                       v_abs=np.hypot(v[:, 0], v[:, 1]), v_tangential=v_tangential,
                       v_normal=v_normal, setpoint_t=ts, f_d=f_d, v_d=v_d)


# ----------------------------------------------------------------------------- summary
@dataclass(frozen=True)
class Segment:
    """One set-point segment [t_start, t_end) of the task-rate samples."""

    index: int
    t_start: float
    t_end: float
    samples: int
    f_d_from: float
    f_d_to: float
    v_d_from: float
    v_d_to: float
    force_rms_N: float | None
    force_overshoot_pct: float | None      # only when f_d stepped at the segment's start
    force_settle_samples: int | None
    velocity_rms_mps: float | None
    velocity_overshoot_pct: float | None   # only when v_d stepped at the segment's start
    velocity_settle_samples: int | None
    peak_tau_Nm: tuple[float | None, float | None]

    @property
    def force_step(self) -> bool:
        return self.f_d_from != self.f_d_to

    @property
    def velocity_step(self) -> bool:
        return self.v_d_from != self.v_d_to


@dataclass(frozen=True)
class RunSummary:
    source: str
    duration_s: float
    force_label: str
    velocity_label: str
    segments: tuple[Segment, ...]
    peak_tau_Nm: tuple[float | None, float | None]
    time_in_state_s: dict[str, float]           # in order of first appearance
    host_e2e_rejects: dict[str, int]            # E2E status name -> frames the host rejected
    drive_e2e_errors: int | None                # the drive's count, last DRIVE_STATUS
    deadline_misses: int | None                 # last DRIVE_STATUS
    joint_tick_time_max_us: float | None
    bus_load_pct: float | None
    frames_by_message: dict[str, int] = field(default_factory=dict)
    faults_seen: tuple[str, ...] = ()

    @property
    def host_e2e_total(self) -> int:
        return sum(self.host_e2e_rejects.values())


def _rms(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x ** 2))) if x.size else None


def _peak(x: np.ndarray) -> float | None:
    return float(np.max(np.abs(x))) if x.size else None


def _half_lsb(signal: str) -> float:
    """Half the DBC resolution of a TASK_SETPOINT signal: a smaller change is not a step."""
    from protocol.codec import load_database
    try:
        sig = load_database().get_message_by_name("TASK_SETPOINT").get_signal_by_name(signal)
        return 0.5 * float(sig.scale)
    except KeyError:
        return 1e-9


def _step(t: np.ndarray, y: np.ndarray, t0: float, t1: float, y0: float, y1: float,
          band_fraction: float, band: float | None) -> tuple[float | None, int | None]:
    b = band if band is not None else band_fraction * abs(y1 - y0)
    m = step_response(t, y, (t0, t1, y0, y1, b))
    settle = m["settle_samples"]
    return m["step_overshoot_pct"], (int(settle) if settle is not None else None)


def _time_in_state(log: RunLog) -> dict[str, float]:
    out: dict[str, float] = {}
    changes = log.state_changes
    for i, c in enumerate(changes):
        end = changes[i + 1].t if i + 1 < len(changes) else log.t_end
        out[c.name] = out.get(c.name, 0.0) + max(0.0, end - c.t)
    return out


def summarize(log: RunLog, *, surface: Surface | None = None, arm: Arm = Arm(),
              band_fraction: float = 0.1, force_band_N: float | None = None,
              velocity_band_mps: float | None = None) -> RunSummary:
    """The figures of merit of a run; see the module docstring for the definitions."""
    sig = task_signals(log, surface=surface, arm=arm)
    t = sig.force_t
    f = sig.force
    f_d = _held(sig.setpoint_t, sig.f_d, t)
    v_d_raw = _held(sig.setpoint_t, sig.v_d, t)
    v_d = v_d_raw if sig.has_surface else np.abs(v_d_raw)
    v = _nearest(sig.joint_t, sig.velocity, t)
    tq, tau1 = log.series("TORQUE_CMD", "tau1")
    tau2 = log.series("TORQUE_CMD", "tau2").y

    segments: list[Segment] = []
    if len(t) and len(sig.setpoint_t):
        ts = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
        jf = np.abs(np.diff(f_d)) > _half_lsb("f_d")
        jv = np.abs(np.diff(v_d_raw)) > _half_lsb("v_d")
        starts = [0] + [int(i) + 1 for i in np.nonzero(jf | jv)[0]]
        for n, i0 in enumerate(starts):
            i1 = starts[n + 1] if n + 1 < len(starts) else len(t)
            t0 = float(t[i0])
            t1 = float(t[i1]) if i1 < len(t) else float(t[-1]) + max(ts, 1e-9)
            sl = slice(i0, i1)
            f0 = float(f_d[i0 - 1]) if i0 > 0 else float(f_d[i0])
            v0 = float(v_d[i0 - 1]) if i0 > 0 else float(v_d[i0])
            f1, v1 = float(f_d[i0]), float(v_d[i0])
            fo = fs = vo = vs = None
            if i0 > 0 and abs(f1 - f0) > _half_lsb("f_d"):
                fo, fs = _step(t, f, t0, t1, f0, f1, band_fraction, force_band_N)
            if i0 > 0 and abs(v1 - v0) > _half_lsb("v_d"):
                vo, vs = _step(t, v, t0, t1, v0, v1, band_fraction, velocity_band_mps)
            in_seg = (tq >= t0) & (tq < t1)
            segments.append(Segment(
                index=n, t_start=t0, t_end=t1, samples=i1 - i0,
                f_d_from=f0 if i0 > 0 else f1, f_d_to=f1,
                v_d_from=v0 if i0 > 0 else v1, v_d_to=v1,
                force_rms_N=_rms((f_d - f)[sl]), force_overshoot_pct=fo,
                force_settle_samples=fs, velocity_rms_mps=_rms((v_d - v)[sl]),
                velocity_overshoot_pct=vo, velocity_settle_samples=vs,
                peak_tau_Nm=(_peak(tau1[in_seg]), _peak(tau2[in_seg]))))

    status = log.signals.get("DRIVE_STATUS", {})

    def last(name: str) -> int | None:
        s = status.get(name)
        return int(s.y[-1]) if s is not None and len(s) else None

    tick = status.get("joint_tick_time")
    load = log.bus_load.fraction
    return RunSummary(
        source=log.source, duration_s=log.duration_s, force_label=sig.force_label,
        velocity_label=sig.velocity_label, segments=tuple(segments),
        peak_tau_Nm=(_peak(tau1), _peak(tau2)), time_in_state_s=_time_in_state(log),
        host_e2e_rejects=log.rejects_by_status, drive_e2e_errors=last("e2e_errors"),
        deadline_misses=last("deadline_misses"),
        joint_tick_time_max_us=float(np.max(tick.y)) if tick is not None and len(tick) else None,
        bus_load_pct=100.0 * load if load is not None else None,
        frames_by_message=dict(log.frames_by_message), faults_seen=log.fault_names_seen)


# ----------------------------------------------------------------------------- text
def _fmt(x: object, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]],
                 align: str | None = None) -> str:
    """An aligned plain-text table; align has one letter per column, 'l' or 'r' (default:
    the first column left, the others right)."""
    cells = [[_fmt(c) for c in row] for row in rows]
    ncol = len(headers)
    align = align or ("l" + "r" * (ncol - 1))
    widths = [max([len(headers[j])] + [len(r[j]) for r in cells]) for j in range(ncol)]

    def line(row: Sequence[str]) -> str:
        return "  ".join(c.ljust(widths[j]) if align[j] == "l" else c.rjust(widths[j])
                         for j, c in enumerate(row)).rstrip()
    out = [line(list(headers)), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in cells]
    return "\n".join(out)


def _metric_rows(s: RunSummary) -> list[tuple[str, object]]:
    """(label, value) of every figure of a summary, in display order."""
    rows: list[tuple[str, object]] = [("duration [s]", s.duration_s),
                                      ("force measured as", s.force_label),
                                      ("velocity measured as", s.velocity_label)]
    for g in s.segments:
        head = f"seg {g.index} "
        rows.append((head + "t [s]", f"{g.t_start:.3f}..{g.t_end:.3f}"))
        rows.append((head + "F_d [N]", f"{_fmt(g.f_d_from)} -> {_fmt(g.f_d_to)}"))
        rows.append((head + "v_d [m/s]", f"{_fmt(g.v_d_from)} -> {_fmt(g.v_d_to)}"))
        rows.append((head + "force rms err [N]", g.force_rms_N))
        rows.append((head + "force overshoot [%]", g.force_overshoot_pct))
        rows.append((head + "force settle [samples]", g.force_settle_samples))
        rows.append((head + "vel rms err [m/s]", g.velocity_rms_mps))
        rows.append((head + "vel overshoot [%]", g.velocity_overshoot_pct))
        rows.append((head + "vel settle [samples]", g.velocity_settle_samples))
        rows.append((head + "peak |tau1| [N m]", g.peak_tau_Nm[0]))
        rows.append((head + "peak |tau2| [N m]", g.peak_tau_Nm[1]))
    rows.append(("peak |tau1| [N m]", s.peak_tau_Nm[0]))
    rows.append(("peak |tau2| [N m]", s.peak_tau_Nm[1]))
    for name, dt in s.time_in_state_s.items():
        rows.append((f"time {name} [s]", dt))
    rows.append(("E2E rejects host (total)", s.host_e2e_total))
    for status, n in sorted(s.host_e2e_rejects.items()):
        rows.append((f"E2E rejects host {status}", n))
    rows.append(("E2E errors drive", s.drive_e2e_errors))
    rows.append(("deadline misses", s.deadline_misses))
    rows.append(("joint tick max [us]", s.joint_tick_time_max_us))
    rows.append(("bus load [%]", s.bus_load_pct))
    rows.append(("faults seen", ", ".join(s.faults_seen) or "none"))
    return rows


def render_summary(s: RunSummary) -> str:
    """The summary as an aligned two-column plain-text table."""
    return f"run {s.source}\n" + format_table(("figure", "value"), _metric_rows(s))


def compare_rows(a: RunSummary, b: RunSummary) -> list[tuple[str, object, object, object]]:
    """(figure, a, b, b - a) for every figure of either run; the difference is None when
    either side is missing or not a number. Segments are matched by index."""
    ra, rb = dict(_metric_rows(a)), dict(_metric_rows(b))
    labels = list(ra) + [k for k in rb if k not in ra]
    rows: list[tuple[str, object, object, object]] = []
    for k in labels:
        x, y = ra.get(k), rb.get(k)
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y))
        diff = (y - x) if numeric else None  # type: ignore[operator]
        rows.append((k, x, y, diff))
    return rows


def compare(a: RunSummary, b: RunSummary, labels: tuple[str, str] = ("A", "B")) -> str:
    """Two runs side by side with the differences (B - A), as an aligned text table."""
    head = f"{labels[0]} = {a.source}\n{labels[1]} = {b.source}\n"
    return head + format_table(("figure", labels[0], labels[1], f"{labels[1]} - {labels[0]}"),
                               compare_rows(a, b))
