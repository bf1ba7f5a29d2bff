"""Real-time mode: the drive is the cycle master with its own timer (hdc-drive --mode
master) and the plant runs in wall-clock time.

On each SYNC(k) from the drive the bench advances the plant to the present, in steps of the
joint period with the torque last received, samples it and answers with the measurements of
cycle k (and, in task cycles, the force and the set-point). Nothing waits for anything: late
answers are the drive's deadline misses, late torques reach the plant late. The figures are
timing facts of the machine, reported, not asserted (a VM under TCG is slow and jittery)."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import can
import numpy as np

from protocol.codec import EncodeError, FrameRejected, Protocol, ProtocolError

from hil.bench.lockstep import (RUNNING, SYNC_MODULUS, BenchError, LoggedFrame, RunRecord,
                    measurement_frames)
from hil.plant.contact_plant import ContactPlant, SensorReading
from hil.scenario import Scenario


@dataclass
class RealtimeResult:
    record: RunRecord
    sync_to_torque_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    torques_missing: int = 0      # SYNCs of the run without their TORQUE_CMD
    plant_lag_max_s: float = 0.0  # how far the plant fell behind the wall clock
    skipped_syncs: int = 0        # SYNCs the bench let go because a newer one was queued


class RealtimeBench:
    def __init__(self, scenario: Scenario, bus: can.BusABC, *,
                 stop_answering_after: int | None = None, hold_plant: bool = False) -> None:
        self.scenario = scenario
        self.bus = bus
        self.proto = Protocol()
        self.plant = ContactPlant.from_scenario(scenario)
        self.tj = scenario.controller.joint_period
        self.ratio = scenario.controller.joint_ratio
        self.sign = 1.0 if scenario.task.direction == "ccw" else -1.0
        self.stop_answering_after = stop_answering_after
        self.hold_plant = hold_plant  # brakes stay on: timing and fault tests need no motion
        self.torque_log: list[dict[str, float]] = []
        self.skipped_syncs = 0   # SYNCs not answered because a newer one was already queued
        self._since_task_frames = 0

    def _send(self, name: str, signals: dict[str, float]) -> None:
        self.bus.send(self.proto.encode(name, signals))

    def _answer(self, k: int, t_task: float, command: int | None, m: SensorReading) -> None:
        if command is not None:
            self._send("DRIVE_COMMAND", {"command": command, "argument": 0})
        # task frames on task cycles, or as soon as possible when a skipped SYNC missed one
        task_frames = k % self.ratio == 0 or self._since_task_frames >= self.ratio
        self._since_task_frames = 0 if task_frames else self._since_task_frames + 1
        for name, signals in measurement_frames(m, self.scenario.task, t_task, self.sign,
                                                task_frames):
            self._send(name, signals)

    def run(self, timeout_s: float = 120.0) -> RealtimeResult:
        task = self.scenario.task
        n_task = int(round(task.duration / self.tj))
        state = 0
        syncs = 0
        k0: int | None = None
        wall0 = 0.0
        tau = np.zeros(2)
        sync_time: dict[int, float] = {}
        latencies: list[float] = []
        rec: dict[str, list] = {k: [] for k in (
            "t", "q", "qdot", "tau_cmd", "drive_state", "force_normal", "force_desired",
            "velocity_tangential", "velocity_desired", "contact_force", "in_contact", "tip")}
        frames: list[LoggedFrame] = []
        lag_max = 0.0
        answered = 0
        stop_reason = ""
        t_start = time.monotonic()
        backlog: list[can.Message] = []
        while time.monotonic() - t_start < timeout_s:
            msg = backlog.pop(0) if backlog else self.bus.recv(timeout=1.0)
            if msg is None:
                if k0 is not None:
                    break   # the drive stopped talking
                continue
            if msg.arbitration_id == 0x080 and not backlog:
                # a slow bench must not answer SYNCs the drive has already closed: read what
                # is queued, and if a newer SYNC is there, let this one go
                while (more := self.bus.recv(timeout=0)) is not None:
                    backlog.append(more)
                if any(m.arbitration_id == 0x080 for m in backlog):
                    self.skipped_syncs += 1
                    frames.append(LoggedFrame(msg.timestamp, "rx", msg))
                    continue
            frames.append(LoggedFrame(msg.timestamp, "rx", msg))
            try:
                rx = self.proto.decode(msg)
            except (FrameRejected, ProtocolError):
                continue
            if rx.name == "TORQUE_CMD":
                self.torque_log.append(rx.signals)
                state = int(rx.signals["drive_state"])
                cyc = int(rx.signals["cycle"])
                if cyc in sync_time:
                    latencies.append(msg.timestamp - sync_time.pop(cyc))
                if state == RUNNING and k0 is None:
                    k0 = cyc
                    wall0 = time.monotonic()
                tau = np.array([rx.signals["tau1"], rx.signals["tau2"]]) if state == RUNNING \
                    else np.zeros(2)
                continue
            if rx.name != "SYNC":
                continue
            k = int(rx.signals["cycle"])
            syncs += 1
            m: SensorReading | None = None
            if k0 is not None:
                i = (k - k0) % SYNC_MODULUS
                if i > SYNC_MODULUS // 2:
                    continue   # a SYNC from before the start, read late
                if i >= n_task:
                    break
                # plant in wall-clock time: catch up with the torque last received
                elapsed = time.monotonic() - wall0
                while (self.plant.time + self.tj <= elapsed + 1e-12 and state == RUNNING
                       and not self.hold_plant):
                    self.plant.step(tau, self.tj)
                lag_max = max(lag_max, elapsed - self.plant.time)
                t = i * self.tj
                out = self.plant.outputs()
                m = self.plant.measure()   # one reading per SYNC: recorded and sent
                for key, v in (("t", t), ("q", out.q), ("qdot", out.qdot), ("tau_cmd", tau),
                               ("drive_state", state), ("force_normal", m.normal_force),
                               ("force_desired", task.normal_force_at(t)),
                               ("velocity_tangential", self.sign * float(out.tangent @ out.tip_velocity)),
                               ("velocity_desired", task.tangential_speed_at(t)),
                               ("contact_force", out.contact_force),
                               ("in_contact", out.in_contact), ("tip", out.tip_position)):
                    rec[key].append(v)
            command = None
            if k0 is None and syncs >= 3 * self.ratio and syncs % max(self.ratio, 5) == 0:
                # enable once the streams have been fresh for a while, then start (the drive
                # begins on its next task cycle); a late plant makes the drive refuse, so retry
                command = 1 if state == 0 else (2 if state == 1 else None)
            if self.stop_answering_after is not None and answered >= self.stop_answering_after:
                continue
            sync_time[k] = msg.timestamp
            t_task = 0.0 if k0 is None else ((k - k0) % SYNC_MODULUS) * self.tj
            try:
                self._answer(k, t_task, command, m if m is not None else self.plant.measure())
            except EncodeError as e:
                stop_reason = f"plant left the protocol's range at t = {t_task:.3f} s: {e}"
                break
            answered += 1
        if k0 is None and self.stop_answering_after is None:
            raise BenchError("the drive (cycle master) never reached RUNNING: is hdc-drive "
                             "running with --mode master on this bus?")
        self._send("DRIVE_COMMAND", {"command": 0, "argument": 0})
        n = len(rec["t"])
        arrays = {k: np.asarray(v) for k, v in rec.items()}
        record = RunRecord(**arrays, tau_applied=arrays.get("tau_cmd", np.zeros((n, 2))),
                           joint_period=self.tj, task_period=self.scenario.controller.Ts,
                           torque_limit=self.scenario.controller.torque_saturation,
                           frames=frames, stop_reason="completed" if n >= n_task else
                           f"ended after {n} of {n_task} cycles")
        return RealtimeResult(record, np.asarray(latencies), syncs - len(latencies) - len(sync_time),
                              lag_max, self.skipped_syncs)
