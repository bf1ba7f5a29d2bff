"""The live monitor of the tuning console: a telemetry snapshot and its fixed text layout.

    tracker = TelemetryTracker()
    for msg in bus:                       # the console's receive loop
        tracker.handle(proto, msg)        # decode, count host E2E rejects, keep the latest
    lines = render_monitor(tracker.snapshot())   # ~10 times per second, redrawn with ANSI

``render_monitor`` is pure: the same Telemetry always gives the same MONITOR_LINES lines of
exactly ``width`` characters. The drive-state name comes from the DBC's value table, the fault
names from the core's hdc_drive_fault enum (host.bus_log), both at run time.

What "F" and "v" are: as in host.run_summary, force_magnitude |F| and tip_speed |v| (against
|v_d|) without a surface, force_normal and velocity_tangential with one; every label is the
signal's name in protocol/signals.toml, and its unit comes from there. The tracker samples its history deques (force,
F_d, velocity, v_d, tau1, tau2) once per FORCE_MEAS, i.e. at the task rate.
"""
from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import can
import numpy as np

from hil.plant.surface import Surface
from host.bus_log import drive_state_names, fault_bit_names, fault_names, state_name
from protocol import signals
from protocol.codec import FrameRejected, Protocol, ProtocolError, Received, load_database
from host.run_summary import Arm, tip_kinematics
from host.terminal_plot import sparkline

__all__ = ["Telemetry", "TelemetryTracker", "render_monitor", "MONITOR_WIDTH", "MONITOR_LINES",
           "STALE_STATUS_S", "HISTORY_KEYS"]

MONITOR_WIDTH = 78
MONITOR_LINES = 9
STALE_STATUS_S = 0.1       # DRIVE_STATUS is 10 ms; ten periods without one is stale
HISTORY_KEYS = ("force", "force_desired", "velocity", "velocity_desired", "tau1", "tau2")


@dataclass(frozen=True)
class Telemetry:
    """One snapshot of what the monitor shows; None where nothing has been received yet."""

    drive_state: str | None = None
    fault_names: tuple[str, ...] = ()
    cycle: int | None = None
    force: float | None = None
    force_desired: float | None = None
    velocity: float | None = None
    velocity_desired: float | None = None
    tau1: float | None = None
    tau2: float | None = None
    drive_e2e_errors: int | None = None    # DRIVE_STATUS.e2e_errors
    host_e2e_errors: int = 0               # frames the host rejected
    deadline_misses: int | None = None
    joint_tick_time_us: float | None = None
    frames_per_s: float = 0.0
    status_age_s: float | None = None      # since the last DRIVE_STATUS
    force_label: str = "force_magnitude"      # the signal `force` is (protocol/signals.toml)
    velocity_label: str = "tip_speed"
    force_history: tuple[float, ...] = ()


def _num(x: float | None, fmt: str, width: int) -> str:
    if x is None or not math.isfinite(x):
        return "--".rjust(width)
    return format(x, fmt).rjust(width)


def _fit(text: str, width: int) -> str:
    return text[:width].ljust(width)


def _quantity(name: str, x: float | None, fmt: str, name_w: int = 20) -> str:
    """One signal as the table names it: `force_normal      20.000 N  `."""
    u = signals.unit(name)
    return f"{name:<{name_w}}{_num(x, fmt, 9)} {u:<4}"


def render_monitor(tel: Telemetry, width: int = MONITOR_WIDTH) -> list[str]:
    """The monitor frame: MONITOR_LINES lines of exactly `width` characters. Every value is
    labelled with its name and unit in protocol/signals.toml."""
    state = tel.drive_state or "--"
    faults = ", ".join(tel.fault_names) if tel.fault_names else (
        "none" if tel.status_age_s is not None else "--")     # no DRIVE_STATUS yet: unknown
    cycle = str(tel.cycle) if tel.cycle is not None else "--"

    def err(x: float | None, xd: float | None, fmt: str) -> str:
        return _num(xd - x if x is not None and xd is not None else None, fmt, 8)

    if tel.status_age_s is None:
        age = "status   never"
    else:
        stale = "  STALE" if tel.status_age_s > STALE_STATUS_S else ""
        age = f"status age {tel.status_age_s:6.2f} s{stale}"
    e2e_drive = str(tel.drive_e2e_errors) if tel.drive_e2e_errors is not None else "--"
    misses = str(tel.deadline_misses) if tel.deadline_misses is not None else "--"
    label = f"{tel.force_label} "
    spark_w = max(1, width - len(label) - 2)
    hist = tel.force_history
    finite = [x for x in hist if math.isfinite(x)]
    span = f"{min(finite):.4g} .. {max(finite):.4g} {signals.unit(tel.force_label)}" \
        if finite else "--"

    rows = [
        f"HDC drive monitor{'cycle ' + cycle:>{width - 17}}",
        f"state  {state:<10}  faults {faults}",
        f"{_quantity(tel.force_label, tel.force, '9.3f')} "
        f"{_quantity('force_desired', tel.force_desired, '9.3f', 17)}"
        f"err {err(tel.force, tel.force_desired, '+8.3f')}",
        f"{_quantity(tel.velocity_label, tel.velocity, '9.4f')} "
        f"{_quantity('velocity_desired', tel.velocity_desired, '9.4f', 17)}"
        f"err {err(tel.velocity, tel.velocity_desired, '+8.4f')}",
        f"{_quantity('tau1', tel.tau1, '+9.2f')} {_quantity('tau2', tel.tau2, '+9.2f', 17)}",
        f"E2E    drive {e2e_drive:>5}   host {tel.host_e2e_errors:>5}   deadline misses {misses:>5}",
        f"tick max{_num(tel.joint_tick_time_us, '7.1f', 7)} us  bus {tel.frames_per_s:7.0f} frames/s   {age}",
        f"{tel.force_label} history ({len(hist)} samples at the task rate): {span}",
        f"{label}[{sparkline(hist, spark_w)}]",
    ]
    return [_fit(r, width) for r in rows]


@dataclass
class _Latest:
    values: dict[str, float] = field(default_factory=dict)
    t: float | None = None


class TelemetryTracker:
    """Keeps the latest Telemetry from decoded frames, and short histories for the plots.

    `clock` gives the time of a frame when feed() is not told it (monotonic seconds)."""

    def __init__(self, *, history: int = 200, surface: Surface | None = None,
                 arm: Arm = Arm(), state_names: Mapping[int, str] | None = None,
                 fault_table: Mapping[int, str] | None = None,
                 clock: Callable[[], float] = time.monotonic, rate_window_s: float = 1.0) -> None:
        self.surface = surface
        self.arm = arm
        self.state_names = dict(state_names) if state_names is not None \
            else drive_state_names(load_database())
        self.fault_table = dict(fault_table) if fault_table is not None else fault_bit_names()
        self.clock = clock
        self.rate_window_s = rate_window_s
        self.history: dict[str, deque[float]] = {k: deque(maxlen=history) for k in HISTORY_KEYS}
        self._latest: dict[str, _Latest] = {}
        self._frame_times: deque[float] = deque()
        self.host_e2e_errors = 0

    # ----------------------------------------------------------------- input
    def _tick(self, t: float) -> None:
        self._frame_times.append(t)
        while self._frame_times and self._frame_times[0] < t - self.rate_window_s:
            self._frame_times.popleft()

    def feed(self, rx: Received, t: float | None = None) -> None:
        """One accepted frame."""
        t = self.clock() if t is None else t
        self._tick(t)
        self._latest[rx.name] = _Latest(dict(rx.signals), t)
        if rx.name == "FORCE_MEAS":
            f, fd, v, vd = self._force(), self._value("TASK_SETPOINT", "f_d"), *self._velocity()
            tau1, tau2 = self._value("TORQUE_CMD", "tau1"), self._value("TORQUE_CMD", "tau2")
            for key, x in zip(HISTORY_KEYS, (f, fd, v, vd, tau1, tau2)):
                self.history[key].append(x if x is not None else math.nan)

    def reject(self, exc: FrameRejected | None = None, t: float | None = None) -> None:
        """One frame the host's E2E check rejected."""
        self._tick(self.clock() if t is None else t)
        self.host_e2e_errors += 1

    def handle(self, protocol: Protocol, msg: can.Message, t: float | None = None
               ) -> Received | None:
        """Decode a received frame and feed it; None for a rejected or foreign frame."""
        try:
            rx = protocol.decode(msg)
        except FrameRejected as exc:
            self.reject(exc, t)
            return None
        except ProtocolError:
            self._tick(self.clock() if t is None else t)
            return None
        self.feed(rx, t)
        return rx

    # ----------------------------------------------------------------- derived
    def _value(self, message: str, signal: str) -> float | None:
        latest = self._latest.get(message)
        return latest.values.get(signal) if latest is not None else None

    def _tip(self) -> tuple[np.ndarray, np.ndarray] | None:
        j1, j2 = self._latest.get("JOINT1_MEAS"), self._latest.get("JOINT2_MEAS")
        if j1 is None or j2 is None:
            return None
        p, v = tip_kinematics(np.array([j1.values["position"]]), np.array([j2.values["position"]]),
                              np.array([j1.values["velocity"]]), np.array([j2.values["velocity"]]),
                              self.arm)
        return p[0], v[0]

    def _normal(self, p: np.ndarray) -> tuple[float, float] | None:
        if self.surface is None:
            return None
        _, nx, ny, _ = self.surface.local(float(p[0]), float(p[1]))
        return nx, ny

    def _force(self) -> float | None:
        fx, fy = self._value("FORCE_MEAS", "fx"), self._value("FORCE_MEAS", "fy")
        if fx is None or fy is None:
            return None
        if self.surface is None:
            return math.hypot(fx, fy)
        tip = self._tip()
        if tip is None:
            return None
        n = self._normal(tip[0])
        assert n is not None
        return fx * n[0] + fy * n[1]

    def _velocity(self) -> tuple[float | None, float | None]:
        vd = self._value("TASK_SETPOINT", "v_d")
        tip = self._tip()
        if self.surface is None:
            return (math.hypot(*tip[1]) if tip is not None else None,
                    abs(vd) if vd is not None else None)
        if tip is None:
            return None, vd
        n = self._normal(tip[0])
        assert n is not None
        return float(-n[1] * tip[1][0] + n[0] * tip[1][1]), vd

    def snapshot(self, now: float | None = None) -> Telemetry:
        """The latest Telemetry; `now` (default clock()) gives the status age and frames/s."""
        now = self.clock() if now is None else now
        status = self._latest.get("DRIVE_STATUS")
        torque = self._latest.get("TORQUE_CMD")
        # the drive state: whichever of DRIVE_STATUS and TORQUE_CMD came last
        carriers = [x for x in (status, torque) if x is not None and "drive_state" in x.values]
        state = None
        if carriers:
            newest = max(carriers, key=lambda x: x.t if x.t is not None else -math.inf)
            state = state_name(int(newest.values["drive_state"]), self.state_names)
        bits = int(status.values.get("fault_bits", 0)) if status is not None else 0
        recent = [t for t in self._frame_times if t >= now - self.rate_window_s]
        velocity, velocity_desired = self._velocity()

        def status_int(name: str) -> int | None:
            return int(status.values[name]) if status is not None and name in status.values \
                else None
        return Telemetry(
            drive_state=state, fault_names=fault_names(bits, self.fault_table),
            cycle=int(torque.values["cycle"]) if torque is not None else None,
            force=self._force(), force_desired=self._value("TASK_SETPOINT", "f_d"),
            velocity=velocity, velocity_desired=velocity_desired,
            tau1=self._value("TORQUE_CMD", "tau1"), tau2=self._value("TORQUE_CMD", "tau2"),
            drive_e2e_errors=status_int("e2e_errors"), host_e2e_errors=self.host_e2e_errors,
            deadline_misses=status_int("deadline_misses"),
            joint_tick_time_us=status.values.get("joint_tick_time") if status else None,
            frames_per_s=len(recent) / self.rate_window_s,
            status_age_s=(now - status.t) if status is not None and status.t is not None else None,
            force_label="force_normal" if self.surface is not None else "force_magnitude",
            velocity_label="velocity_tangential" if self.surface is not None else "tip_speed",
            force_history=tuple(self.history["force"]))
