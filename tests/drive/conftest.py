"""A drive (firmware/drive) on the bench's side of a function call: frames in, frames out,
encoded and checked with protocol.codec, so both ends of the protocol are the product's."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import can
import pytest

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config, start_configuration
from hil.bench.in_process_drive import InProcessDrive
from hil.scenario import load_scenario
from protocol.codec import Protocol


class _NoBus:
    def recv(self, timeout: float | None = None) -> None:
        return None

    def send(self, msg: can.Message) -> None:  # pragma: no cover - not used
        raise AssertionError("the harness calls handle() directly")


@dataclass
class DriveHarness:
    drive: InProcessDrive
    host: Protocol = field(default_factory=Protocol)   # plays plant, host and cycle master
    cycle: int = 0
    sent: list[can.Message] = field(default_factory=list)
    q0: Any = None

    @property
    def lib(self) -> Any:
        return self.drive.fw.lib

    @property
    def state(self) -> int:
        return int(self.drive.drive.state)

    def send(self, name: str, **signals: float) -> list[Any]:
        msg = self.host.encode(name, signals)
        return self.send_raw(msg)

    def send_raw(self, msg: can.Message) -> list[Any]:
        out = self.drive.handle(msg)
        self.sent.extend(out)
        return [self.host.decode(m) for m in out]

    def cycle_frames(self, *, joints: tuple[int, ...] = (0, 1), force: bool | None = None,
                     f_d: float = 10.0, v_d: float = 0.2) -> list[Any]:
        """One joint cycle: measurements (and task frames on task cycles, each carrying the
        cycle: they are cycle-bound), then SYNC."""
        ratio = int(self.drive.drive.cfg.joint_ratio)
        task_cycle = self.cycle % ratio == 0
        self.host.open_cycle(self.cycle % 60000)
        if force if force is not None else task_cycle:
            self.send("FORCE_MEAS", fx=0.0, fy=10.0)
        if task_cycle:
            self.send("TASK_SETPOINT", force_axes=2, f_d=f_d, v_d=v_d)
        for j in joints:
            self.send(f"JOINT{j + 1}_MEAS", position=float(self.q0[j]), velocity=0.0)
        replies = self.send("SYNC", cycle=self.cycle % 60000)
        self.cycle += 1
        return replies

    def torque(self, replies: list[Any]) -> Any:
        (t,) = [r for r in replies if r.name == "TORQUE_CMD"]
        return t

    def run_until_running(self) -> None:
        for _ in range(25):
            self.cycle_frames()
        self.send("DRIVE_COMMAND", command=1, sequence=0)
        assert self.state == self.lib.HDC_DRIVE_ARMED
        self.send("DRIVE_COMMAND", command=2, sequence=0)
        for _ in range(10):
            replies = self.cycle_frames()
            if self.state == self.lib.HDC_DRIVE_RUNNING:
                return
        raise AssertionError("drive did not start")


@pytest.fixture
def harness() -> DriveHarness:
    sc = load_scenario()
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, sc, RunVariant("deadbeat"))
    return DriveHarness(drive=InProcessDrive(_NoBus(), cfg, fw), q0=start_configuration(sc))
