"""The HIL bench's run loop: the emulated arm, force sensor and contact on one side of a CAN
bus, the drive on the other, in lockstep.

Per joint cycle k the bench (playing plant, force sensor, host and cycle master) sends the
measurements of cycle k (JOINT1/2_MEAS; in task cycles also FORCE_MEAS and TASK_SETPOINT),
each carrying k (the protocol's cycle-bound rule: Protocol.open_cycle), then SYNC(k), waits for the drive's TORQUE_CMD(k), and integrates the plant over one joint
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

from protocol.codec import (RUNNING, SYNC_MODULUS, EncodeError, FrameRejected, Protocol,
                            ProtocolError, SignalValue, choices)

from hil.bench.bench_frames import DriveCommands, PlantFrames
from hil.plant.contact_plant import ContactPlant, SensorReading
from hil.scenario import Scenario, joint_ratio_refusal

DRIVE_STATES = choices("DRIVE_STATUS", "drive_state")
__all__ = ["RUNNING", "SYNC_MODULUS", "Bench", "BenchError", "BenchTiming", "LoggedFrame",
           "RunRecord"]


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
    # task cycles (joint_ratio joint cycles each) to get the drive RUNNING before giving up:
    # enabling waits 2 task cycles and the drive starts on a task cycle, so the pre-roll takes
    # a number of task cycles whatever the ratio
    max_preroll_task_cycles: int = 20


@dataclass(slots=True)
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
    torque_limit: float            # N m: the lower of [controller] tau_max1, tau_max2
    frames: list[LoggedFrame] = field(default_factory=list)
    bench_e2e_errors: int = 0
    drive_e2e_errors: int = 0
    lost_replies: int = 0
    stop_reason: str = ""
    wall_time_s: float = 0.0
    # host wall time of each joint cycle of the run, ns (everything this process did for it:
    # plant, codec, bus and, on the loopback, the firmware call); a timing fact, not a result
    cycle_cost_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    # time the contact was open (lambda = 0) in the joint period that starts at t, s: from the
    # plant's contact state at every integration step, not from the once-per-cycle spring
    # reading. None: the record's builder did not measure it (then contact loss is unknown).
    contact_open_s: np.ndarray | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The run's signals (what is saved and compared; the timing figures are not)."""
        return {k: v for k, v in self.__dict__.items()
                if isinstance(v, np.ndarray) and k != "cycle_cost_ns"}


class Bench:
    """One run of a scenario against a drive reachable on `bus`."""

    def __init__(self, scenario: Scenario, bus: can.BusABC, *, timing: BenchTiming | None = None,
                 protocol: Protocol | None = None) -> None:
        self.scenario = scenario
        self.bus = bus
        self.timing = timing or BenchTiming()
        self.proto = protocol or Protocol()
        c = scenario.controller
        why = joint_ratio_refusal(c.joint_ratio)
        if why is not None:   # a scenario built in code skips parse_scenario's check
            raise BenchError(f"{why}: set [controller] joint_ratio to one of them (nothing was "
                             "sent on the bus)")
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
        self._in_cycle = 0
        self._state = 0
        self._last_status: tuple[SignalValue, ...] = ()
        self.measurement: SensorReading | None = None  # the reading sent in the current cycle
        self._plant_frames = PlantFrames(self.proto)
        self._command = DriveCommands(self.proto)
        self._sync = self.proto.encoder("SYNC")
        status = self.proto.layout("DRIVE_STATUS")
        self._status_fields = status.signal_names
        self._e2e_errors_at = status.index["e2e_errors"]
        torque = self.proto.layout("TORQUE_CMD").index
        self._torque_at = tuple(torque[n] for n in ("drive_state", "cycle", "tau1", "tau2"))

    # ------------------------------------------------------------------ bus
    def _stamp(self) -> float:
        # frames of one cycle get distinct, ordered stamps inside the cycle
        self._in_cycle += 1
        return self._cycle * self.tj + self._in_cycle * 20e-6

    def _send(self, msg: can.Message) -> None:
        msg.timestamp = self._stamp()
        self.frames.append(LoggedFrame(msg.timestamp, "tx", msg))
        self.bus.send(msg)

    def _await_torque(self, cycle: int) -> tuple[int, float, float] | None:
        """Read the drive's answer to SYNC(cycle): TORQUE_CMD(cycle) as (drive_state, tau1,
        tau2) and, in task cycles, the DRIVE_STATUS heartbeat that follows it, so that the log
        holds every frame in bus order before the next cycle starts. None if the torque did
        not come in time."""
        want_status = cycle % SYNC_MODULUS % self.ratio == 0
        want_cycle = cycle % SYNC_MODULUS
        torque: tuple[int, float, float] | None = None
        i_state, i_cycle, i_tau1, i_tau2 = self._torque_at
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
                name, values, _, _ = self.proto.decode_values(msg)
            except FrameRejected:
                self.bench_e2e_errors += 1
                continue
            except ProtocolError:
                continue  # not ours (a bus is shared)
            if name == "DRIVE_STATUS":
                self._last_status = values
                self.drive_e2e_errors = int(values[self._e2e_errors_at])
                # the heartbeat is the status after this cycle's torque (the drive sends
                # them in that order); one before it answered something else (an E-stop
                # answered at once), and the heartbeat is still to come
                if torque is not None:
                    want_status = False
            elif name == "TORQUE_CMD" and int(values[i_cycle]) == want_cycle:
                torque = (int(values[i_state]), values[i_tau1], values[i_tau2])
        if want_status and torque is not None:
            self.lost_heartbeats += 1
        return torque

    # ------------------------------------------------------------- one cycle
    def _cycle_io(self, t_task: float, command: int | None) -> tuple[int, float, float] | None:
        """Send cycle k's frames and get the drive's answer (None: lost)."""
        self._in_cycle = 0
        k = self._cycle % SYNC_MODULUS
        # the cycle-bound frames of cycle k carry k (counter, CRC epoch; the set-point whole)
        self.proto.open_cycle(k)
        # one sensor reading per cycle: what is sent is what is recorded (noise, differencing)
        m = self.measurement = self.plant.measure()
        if command is not None:
            self._send(self._command(command))
        for msg in self._plant_frames.frames(m, self.scenario.task, t_task, self.sign,
                                             k % self.ratio == 0):
            self._send(msg)
        self._send(self._sync(k))
        reply = self._await_torque(self._cycle)
        if reply is None:
            self.lost_replies += 1
        return reply

    def _status_text(self) -> str:
        if not self._last_status:
            return "none"
        return str(dict(zip(self._status_fields, self._last_status)))

    # ------------------------------------------------------------------ run
    def _start_drive(self) -> None:
        """Pre-roll with the plant held: enable once the streams are fresh, start once armed,
        until the drive reports RUNNING (on a task cycle)."""
        enable_at = 2 * self.ratio  # the drive has seen fresh force and set-points by then
        started = False
        budget = self.timing.max_preroll_task_cycles * self.ratio   # in joint cycles
        for _ in range(budget):
            command = None
            state = None
            if self._cycle == enable_at:
                command = 1  # enable
            elif self._cycle > enable_at and not started and self._state == 1:
                command = 2  # start
                started = True
            reply = self._cycle_io(0.0, command)
            if reply is not None:
                state = reply[0]
                self._state = state
            if state == RUNNING:
                return
            self._cycle += 1
        raise BenchError(
            f"the drive did not reach RUNNING within {self.timing.max_preroll_task_cycles} task "
            f"cycles ({budget} joint cycles) "
            f"(last state {DRIVE_STATES.get(self._state, self._state)}, last status "
            f"{self._status_text()}): check that the firmware is running on this bus "
            "and that its configuration matches the scenario")

    def run(self, progress: Callable[[float], None] | None = None) -> RunRecord:
        wall0 = time.perf_counter()
        task = self.scenario.task
        n = int(round(task.duration / self.tj))
        self._state = 0
        self._start_drive()   # returns with cycle k0 done: the drive is RUNNING, t = 0

        rec = _Recording()
        delay = deque([(0.0, 0.0)] * self.timing.torque_delay_cycles)  # empty: no extra delay
        held = False
        drive_lost = False
        lost_run = 0
        stop_reason = "completed"
        reply: tuple[int, float, float] = (RUNNING, 0.0, 0.0)
        k0 = self._cycle
        done = 0
        open_seen = self.plant.open_steps    # the plant's running count of open-contact steps
        cost = np.zeros(n, dtype=np.int64)
        clock = time.perf_counter_ns
        for i in range(n):
            c0 = clock()
            t = i * self.tj
            if i > 0:
                self._cycle = k0 + i
                try:
                    got = self._cycle_io(t, None)
                except EncodeError as e:
                    stop_reason = (f"plant left the protocol's range at t = {t:.3f} s (diverged?):"
                                   f" {e}")
                    self._send(self._command(0))   # no readings to send: disarm the drive
                    drive_lost = True
                    break
                # the emulated power stage keeps the last command over a lost frame
                if got is not None:
                    reply = got
                    lost_run = 0
                else:
                    lost_run += 1
            state, tau1, tau2 = reply
            if state != RUNNING and not held:
                held = True
                stop_reason = f"drive left RUNNING for {DRIVE_STATES.get(state, state)} at t = {t:.3f} s"
            drive_lost = lost_run > self.timing.heartbeat_lost_cycles
            if drive_lost and not held:
                held = True
                stop_reason = (f"drive stopped answering at t = {t:.3f} s "
                               f"({lost_run} TORQUE_CMD lost)")
            delay.append((tau1, tau2) if not held else (0.0, 0.0))
            applied = delay.popleft()
            m = self.measurement    # the reading cycle k sent to the drive
            assert m is not None
            values = self.plant.record_values()      # the plant at t, before this period
            # brakes released from the cycle the drive reports RUNNING; held again on loss
            if not held:
                self.plant.step(applied, self.tj)
                open_now = self.plant.open_steps
                open_s = (open_now - open_seen) * self.plant.dt
                open_seen = open_now
            else:                   # a held plant keeps its contact state over the period
                open_s = 0.0 if values[-1] else self.tj
            rec.sample(t, values, m, (tau1, tau2), applied, state, task.force_desired_at(t),
                       task.velocity_desired_at(t), self.sign, open_s)
            done = i + 1
            cost[i] = clock() - c0
            if drive_lost:
                break   # plant held; nobody to talk to
            if progress is not None and i % 100 == 0:
                progress(i / n)
        if progress is not None:
            progress(1.0)
        if not drive_lost:   # leave the drive disabled (the command goes before the readings)
            self._cycle += 1
            try:
                self._cycle_io(task.duration, 0)
            except EncodeError as e:
                stop_reason = ("plant left the protocol's range at the end of the task "
                               f"(diverged?): {e}")
        return RunRecord(
            **rec.arrays(done), joint_period=self.tj, task_period=self.scenario.controller.ts,
            torque_limit=min(self.scenario.controller.tau_max), frames=self.frames,
            bench_e2e_errors=self.bench_e2e_errors, drive_e2e_errors=self.drive_e2e_errors,
            lost_replies=self.lost_replies, stop_reason=stop_reason,
            wall_time_s=time.perf_counter() - wall0, cycle_cost_ns=cost[:done])


class _Recording:
    """The RunRecord's signals, one row of Python numbers per cycle (a list append is the
    cheapest thing per cycle), turned into the record's arrays once at the end."""

    _COLUMNS = (("t", 1, float), ("q", 2, float), ("qdot", 2, float), ("tau_cmd", 2, float),
                ("tau_applied", 2, float), ("drive_state", 1, np.int64),
                ("force_normal", 1, float), ("force_desired", 1, float),
                ("velocity_tangential", 1, float), ("velocity_desired", 1, float),
                ("contact_force", 1, float), ("in_contact", 1, bool), ("tip", 2, float),
                ("contact_open_s", 1, float))
    _WIDTH = sum(width for _, width, _ in _COLUMNS)

    def __init__(self) -> None:
        self.rows: list[tuple[float, ...]] = []

    def sample(self, t: float, plant: tuple[float, float, float, float, float, float, float,
                                            float, bool],
               m: SensorReading, tau_cmd: tuple[float, float], tau_applied: tuple[float, float],
               state: int, f_d: float, v_d: float, sign: float, open_s: float) -> None:
        """One cycle: `plant` is ContactPlant.record_values() (exact quantities at t), `m` the
        reading sent to the drive, `open_s` the time out of contact in the period after t."""
        q1, q2, qd1, qd2, px, py, v_t, lam, contact = plant
        self.rows.append((t, q1, q2, qd1, qd2, tau_cmd[0], tau_cmd[1], tau_applied[0],
                          tau_applied[1], state, m.normal_force, f_d, sign * v_t, v_d, lam,
                          contact, px, py, open_s))

    def arrays(self, n: int) -> dict[str, np.ndarray]:
        """The first n samples (a run cut short has fewer than the task's)."""
        table = np.array(self.rows[:n], dtype=float).reshape(-1, self._WIDTH)
        arrays, col = {}, 0
        for name, width, dtype in self._COLUMNS:
            block = table[:, col:col + width]
            arrays[name] = (block[:, 0] if width == 1 else block.copy()).astype(dtype)
            col += width
        return arrays
