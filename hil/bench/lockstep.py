"""The HIL bench's run loop: the emulated arm, force sensor and contact on one side of a CAN
bus, the drive on the other, in lockstep.

Per joint cycle k the bench (playing plant, force sensor, host and cycle master) sends the
measurements of cycle k (JOINT1/2_MEAS; in task cycles also FORCE_MEAS and TASK_SETPOINT),
then SYNC(k), waits for the drive's TORQUE_CMD(k), and integrates the plant over one joint
period with the torque the timing model says is applied: TORQUE_CMD(k) during cycle k+1
(the next period), plus BenchTiming.torque_delay_cycles, configurable. Simulated time only: no wall clock enters the result, so a run is
deterministic and faster than real time. The loop only knows its python-can Bus; whether the
firmware is in this process or another is not its business.

Before the task the plant is held (brakes on) while the drive is enabled and started; the
drive becomes RUNNING on a task cycle k0, which is t = 0, and the brakes release then: from
that instant the drive alone holds the arm against gravity. A drive that stops answering, faults or is emergency
stopped gets the plant held again: the bench never integrates an arm with no drive."""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import can
import numpy as np

from protocol.codec import EncodeError, FrameRejected, Protocol, ProtocolError, choices

from hil.plant.contact_plant import ContactPlant, SensorReading
from hil.scenario import Scenario, TaskSpec

DRIVE_STATES = choices("DRIVE_STATUS", "drive_state")
RUNNING = 2
SYNC_MODULUS = 60000  # the SYNC cycle counter wraps here (protocol/README.md)


def measurement_frames(m: SensorReading, task: TaskSpec, t_task: float, sign: float,
                       task_frames: bool) -> list[tuple[str, dict[str, float]]]:
    """The frames the plant side sends for one cycle, in order: in task cycles the force
    reading and the set-point (the normal axis is force controlled, Section 5), then one
    measurement per joint. Shared by the lockstep and the real-time bench."""
    frames: list[tuple[str, dict[str, float]]] = []
    if task_frames:
        frames.append(("FORCE_MEAS", {"fx": float(m.force[0]), "fy": float(m.force[1])}))
        frames.append(("TASK_SETPOINT", {"force_axes": 2, "f_d": task.normal_force_at(t_task),
                                         "v_d": sign * task.tangential_speed_at(t_task)}))
    for j, name in enumerate(("JOINT1_MEAS", "JOINT2_MEAS")):
        frames.append((name, {"position": float(m.q[j]), "velocity": float(m.qdot[j])}))
    return frames


class BenchError(RuntimeError):
    """The bench could not run the task; the message says what happened and what to check."""


@dataclass(frozen=True)
class BenchTiming:
    # TORQUE_CMD(k) answers the measurements that close cycle k and drives the plant during
    # cycle k+1 (the next joint period: the drive's computation takes a small part of it),
    # plus this many further periods of transport or computation delay.
    torque_delay_cycles: int = 0
    reply_timeout_s: float = 2.0      # wall-clock wait for one TORQUE_CMD before counting it lost
    heartbeat_lost_cycles: int = 5    # consecutive lost TORQUE_CMDs before the plant is held
    max_preroll_cycles: int = 200     # cycles to get the drive RUNNING before giving up


@dataclass
class LoggedFrame:
    timestamp: float   # simulated bus time, s
    direction: str     # "tx" (sent by the bench) or "rx"
    msg: can.Message


@dataclass
class RunRecord:
    """Everything a run produced, sampled once per joint cycle from t = 0."""

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tau_cmd: np.ndarray
    tau_applied: np.ndarray
    drive_state: np.ndarray
    force_normal: np.ndarray       # F_c: the force sensor's normal reading sent to the drive
    force_desired: np.ndarray
    velocity_tangential: np.ndarray  # true tip velocity along the surface tangent
    velocity_desired: np.ndarray
    contact_force: np.ndarray      # lambda, surface on the sensor mass
    in_contact: np.ndarray
    tip: np.ndarray
    joint_period: float
    task_period: float
    torque_limit: float
    frames: list[LoggedFrame] = field(default_factory=list)
    bench_e2e_errors: int = 0
    drive_e2e_errors: int = 0
    lost_replies: int = 0
    stop_reason: str = ""
    wall_time_s: float = 0.0

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}


class Bench:
    """One run of a scenario against a drive reachable on `bus`."""

    def __init__(self, scenario: Scenario, bus: can.BusABC, *, timing: BenchTiming | None = None,
                 protocol: Protocol | None = None) -> None:
        self.scenario = scenario
        self.bus = bus
        self.timing = timing or BenchTiming()
        self.proto = protocol or Protocol()
        c = scenario.controller
        self.tj = c.joint_period
        self.ratio = c.joint_ratio
        self.plant = ContactPlant.from_scenario(scenario)
        self.sign = 1.0 if scenario.task.direction == "ccw" else -1.0
        self.frames: list[LoggedFrame] = []
        self.bench_e2e_errors = 0
        self.drive_e2e_errors = 0
        self.lost_replies = 0
        self.lost_heartbeats = 0
        self._cycle = 0           # bench cycle number since the start of the pre-roll
        self._last_status: dict[str, float] = {}
        self.measurement: SensorReading | None = None  # the reading sent in the current cycle

    # ------------------------------------------------------------------ bus
    def _stamp(self) -> float:
        # frames of one cycle get distinct, ordered stamps inside the cycle
        self._in_cycle += 1
        return self._cycle * self.tj + self._in_cycle * 20e-6

    def _send(self, name: str, signals: dict[str, float]) -> None:
        msg = self.proto.encode(name, signals)
        msg.timestamp = self._stamp()
        self.frames.append(LoggedFrame(msg.timestamp, "tx", msg))
        self.bus.send(msg)

    def _await_torque(self, cycle: int) -> dict[str, float] | None:
        """Read the drive's answer to SYNC(cycle): TORQUE_CMD(cycle) and, in task cycles, the
        DRIVE_STATUS heartbeat that follows it, so that the log holds every frame in bus
        order before the next cycle starts. None if the torque did not come in time."""
        want_status = cycle % SYNC_MODULUS % self.ratio == 0
        torque: dict[str, float] | None = None
        deadline = time.monotonic() + self.timing.reply_timeout_s
        while torque is None or want_status:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                break
            msg = self.bus.recv(timeout=remaining)
            if msg is None:
                break
            msg.timestamp = self._stamp()
            self.frames.append(LoggedFrame(msg.timestamp, "rx", msg))
            try:
                rx = self.proto.decode(msg)
            except FrameRejected:
                self.bench_e2e_errors += 1
                continue
            except ProtocolError:
                continue  # not ours (a bus is shared)
            if rx.name == "DRIVE_STATUS":
                self._last_status = rx.signals
                self.drive_e2e_errors = int(rx.signals["e2e_errors"])
                want_status = False
            elif rx.name == "TORQUE_CMD" and int(rx.signals["cycle"]) == cycle % SYNC_MODULUS:
                torque = rx.signals
        if want_status and torque is not None:
            self.lost_heartbeats += 1
        return torque

    # ------------------------------------------------------------- one cycle
    def _cycle_io(self, t_task: float, command: int | None) -> dict[str, float] | None:
        """Send cycle k's frames and get the drive's answer (None: lost)."""
        self._in_cycle = 0
        k = self._cycle % SYNC_MODULUS
        task = self.scenario.task
        # one sensor reading per cycle: what is sent is what is recorded (noise, differencing)
        m = self.measurement = self.plant.measure()
        if command is not None:
            self._send("DRIVE_COMMAND", {"command": command, "argument": 0})
        for name, signals in measurement_frames(m, task, t_task, self.sign,
                                                k % self.ratio == 0):
            self._send(name, signals)
        self._send("SYNC", {"cycle": k})
        reply = self._await_torque(self._cycle)
        if reply is None:
            self.lost_replies += 1
        return reply

    # ------------------------------------------------------------------ run
    def _start_drive(self) -> None:
        """Pre-roll with the plant held: enable once the streams are fresh, start once armed,
        until the drive reports RUNNING (on a task cycle)."""
        enable_at = 2 * self.ratio  # the drive has seen fresh force and set-points by then
        started = False
        for _ in range(self.timing.max_preroll_cycles):
            command = None
            state = None
            if self._cycle == enable_at:
                command = 1  # enable
            elif self._cycle > enable_at and not started and self._state == 1:
                command = 2  # start
                started = True
            reply = self._cycle_io(0.0, command)
            if reply is not None:
                state = int(reply["drive_state"])
                self._state = state
            if state == RUNNING:
                return
            self._cycle += 1
        raise BenchError(
            f"the drive did not reach RUNNING within {self.timing.max_preroll_cycles} cycles "
            f"(last state {DRIVE_STATES.get(self._state, self._state)}, last status "
            f"{self._last_status or 'none'}): check that the firmware is running on this bus "
            "and that its configuration matches the scenario")

    def run(self, progress: Callable[[float], None] | None = None) -> RunRecord:
        wall0 = time.perf_counter()
        task = self.scenario.task
        n = int(round(task.duration / self.tj))
        self._state = 0
        self._start_drive()   # returns with cycle k0 done: the drive is RUNNING, t = 0

        rec = {name: [] for name in ("t", "q", "qdot", "tau_cmd", "tau_applied", "drive_state",
                                     "force_normal", "force_desired", "velocity_tangential",
                                     "velocity_desired", "contact_force", "in_contact", "tip")}
        delay = deque([np.zeros(2)] * self.timing.torque_delay_cycles)  # empty: no extra delay
        held = False
        drive_lost = False
        lost_run = 0
        stop_reason = "completed"
        reply = {"tau1": 0.0, "tau2": 0.0, "drive_state": RUNNING}
        k0 = self._cycle
        for i in range(n):
            t = i * self.tj
            if i > 0:
                self._cycle = k0 + i
                try:
                    got = self._cycle_io(t, None)
                except EncodeError as e:
                    stop_reason = (f"plant left the protocol's range at t = {t:.3f} s (diverged?):"
                                   f" {e}")
                    drive_lost = True
                    break
                # the emulated power stage keeps the last command over a lost frame
                if got is not None:
                    reply = got
                    lost_run = 0
                else:
                    lost_run += 1
            tau_cmd = np.array([reply["tau1"], reply["tau2"]])
            state = int(reply["drive_state"])
            if state != RUNNING and not held:
                held = True
                stop_reason = f"drive left RUNNING for {DRIVE_STATES.get(state, state)} at t = {t:.3f} s"
            drive_lost = lost_run > self.timing.heartbeat_lost_cycles
            if drive_lost and not held:
                held = True
                stop_reason = (f"drive stopped answering at t = {t:.3f} s "
                               f"({lost_run} TORQUE_CMD lost)")
            delay.append(tau_cmd if not held else np.zeros(2))
            tau_applied = delay.popleft()
            out = self.plant.outputs()
            m = self.measurement    # the reading cycle k sent to the drive
            assert m is not None
            rec["t"].append(t)
            rec["q"].append(out.q)
            rec["qdot"].append(out.qdot)
            rec["tau_cmd"].append(tau_cmd)
            rec["tau_applied"].append(tau_applied)
            rec["drive_state"].append(state)
            rec["force_normal"].append(m.normal_force)
            rec["force_desired"].append(task.normal_force_at(t))
            rec["velocity_tangential"].append(self.sign * float(out.tangent @ out.tip_velocity))
            rec["velocity_desired"].append(task.tangential_speed_at(t))
            rec["contact_force"].append(out.contact_force)
            rec["in_contact"].append(out.in_contact)
            rec["tip"].append(out.tip_position)
            # brakes released from the cycle the drive reports RUNNING; held again on loss
            if not held:
                self.plant.step(tau_applied, self.tj)
            if drive_lost:
                break   # plant held; nobody to talk to
            if progress is not None and i % 100 == 0:
                progress(i / n)
        if progress is not None:
            progress(1.0)
        if not drive_lost:   # leave the drive disabled
            self._cycle += 1
            self._cycle_io(task.duration, 0)
        arrays = {k: np.asarray(v) for k, v in rec.items()}
        return RunRecord(
            **arrays, joint_period=self.tj, task_period=self.scenario.controller.Ts,
            torque_limit=self.scenario.controller.torque_saturation, frames=self.frames,
            bench_e2e_errors=self.bench_e2e_errors, drive_e2e_errors=self.drive_e2e_errors,
            lost_replies=self.lost_replies, stop_reason=stop_reason,
            wall_time_s=time.perf_counter() - wall0)
