"""The frames the bench sends: the plant side's measurements of one cycle and the host's
drive commands, through the codec's positional encoders (no dict per frame). Shared by the
lockstep bench (hil.bench.lockstep) and the real-time one (hil.bench.realtime)."""
from __future__ import annotations

import can

from protocol.codec import Protocol

from hil.plant.contact_plant import SensorReading
from hil.scenario import TaskSpec


class PlantFrames:
    """The plant side's frames of one cycle, in order: in task cycles the force reading and the
    set-point (the normal axis is force controlled, Section 5), then one measurement per
    joint; through the codec's positional encoders, so the hot loop builds no dict per frame.
    All four are cycle-bound: they carry the protocol's cycle, so the caller opens the cycle
    first (Protocol.open_cycle(k)). Shared by the lockstep and the real-time bench."""

    def __init__(self, proto: Protocol) -> None:
        self._force = proto.encoder("FORCE_MEAS")
        self._setpoint = proto.encoder("TASK_SETPOINT")
        self._joints = (proto.encoder("JOINT1_MEAS"), proto.encoder("JOINT2_MEAS"))

    def frames(self, m: SensorReading, task: TaskSpec, t_task: float, sign: float,
               task_frames: bool) -> list[can.Message]:
        out = []
        if task_frames:
            out.append(self._force(float(m.force[0]), float(m.force[1])))
            out.append(self._setpoint(2, task.force_desired_at(t_task),
                                      sign * task.velocity_desired_at(t_task)))
        q, qd = m.q, m.qdot
        out.append(self._joints[0](float(q[0]), float(qd[0])))
        out.append(self._joints[1](float(q[1]), float(qd[1])))
        return out


class DriveCommands:
    """DRIVE_COMMAND frames, each with the next full request number (hdc.dbc: the `sequence`
    signal and the E2E counter carry it, its epoch is folded into the CRC; the drive takes a
    frame only if its number is newer than the last), set by the E2E sender's own rule. A
    drive that lacks request numbers (no `sequence` signal) gets plain frames."""

    def __init__(self, proto: Protocol) -> None:
        self._encode = proto.encoder("DRIVE_COMMAND")
        self._names = proto.layout("DRIVE_COMMAND").signal_names
        self._sender = proto.sender("DRIVE_COMMAND")
        self._numbered = "sequence" in self._names
        self._next = 0

    def __call__(self, command: int) -> can.Message:
        given = {"command": command, "argument": 0, "sequence": 0}
        if self._numbered:
            given["sequence"] = self._sender.request_number(self._next)
            self._next += 1
        return self._encode(*(given[n] for n in self._names))
