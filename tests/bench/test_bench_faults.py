"""The bench's own safety: a drive that stops answering gets the plant held, and what the
bench logs is what python-can reads back."""
from __future__ import annotations

import can
import numpy as np

import drivecore
from hil.bench.lockstep import Bench, BenchTiming
from hil.bench.firmware_config import firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.sync_bus import SynchronousBus
from hil.experiments.paper import VARIANTS, run_loopback
from hil.experiments.records import save_bus_log
from hil.scenario import load_scenario
from protocol.codec import Protocol, load_database


class DyingDrive(InProcessDrive):
    """Answers normally, then goes silent after a number of SYNCs (a crashed firmware)."""

    def __init__(self, *args, syncs: int, **kw) -> None:
        super().__init__(*args, **kw)
        self.syncs_left = syncs

    def handle(self, msg: can.Message) -> list[can.Message]:
        if self.syncs_left <= 0:
            return []
        if msg.arbitration_id == 0x080:
            self.syncs_left -= 1
        return super().handle(msg)


def test_silent_drive_gets_the_plant_held():
    sc = load_scenario()
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, sc, VARIANTS[0])
    # generous: a loaded machine must not lose a reply before the drive dies
    timing = BenchTiming(reply_timeout_s=0.25, heartbeat_lost_cycles=5)
    with can.Bus(interface="virtual", channel="dying") as bench_bus, \
            can.Bus(interface="virtual", channel="dying") as fw_bus, \
            DyingDrive(fw_bus, cfg, fw, syncs=300):
        bench = Bench(sc, bench_bus, timing=timing)
        rec = bench.run()
    assert "stopped answering" in rec.stop_reason
    assert rec.t[-1] < 0.5 * sc.task.duration          # the run ended at the loss
    assert np.all(rec.drive_state == 2)                # it was running until then
    # over the lost frames the power stage kept the last command, then the plant was held
    assert np.all(rec.tau_applied[-6:-1] == rec.tau_applied[-7])
    assert np.all(rec.tau_applied[-1] == 0.0)
    # brakes on: the plant did not integrate past the last recorded cycle
    assert bench.plant.time <= rec.t[-1] + 1e-12
    assert rec.lost_replies == 6


def test_bus_log_reads_back_frame_for_frame(tmp_path):
    rec = run_loopback(load_scenario(), VARIANTS[0])
    path = tmp_path / "bus.log"
    save_bus_log(rec, path)
    back = list(can.LogReader(path))
    assert len(back) == len(rec.frames)
    for a, b in zip(back, rec.frames):
        assert a.arbitration_id == b.msg.arbitration_id
        assert bytes(a.data) == bytes(b.msg.data)
        assert abs(a.timestamp - b.timestamp) < 1e-6


class StopBeforeSyncDrive(InProcessDrive):
    """An E-stop from another node that the drive reads just before a task cycle's SYNC: its
    at-once answer (a zero TORQUE_CMD and an ESTOP DRIVE_STATUS) comes before the SYNC's
    answer and heartbeat. Keeps the bus as it was: each frame, then the frames sent for it."""

    def __init__(self, *args, stop_at: int, **kw) -> None:
        super().__init__(*args, **kw)
        self.stop_at = stop_at
        self.wire: list[can.Message] = []
        self.sync = load_database().get_message_by_name("SYNC")

    def handle(self, msg: can.Message) -> list[can.Message]:
        self.wire.append(msg)
        out = []
        if (msg.arbitration_id == self.sync.frame_id
                and self.sync.decode(msg.data)["cycle"] == self.stop_at):
            out += super().handle(Protocol().encode("EMERGENCY_STOP", {"reason": 1}))
        out += super().handle(msg)
        self.wire.extend(out)
        return out


def test_a_stop_answered_before_the_sync_leaves_the_heartbeat_in_its_cycle():
    """The bench logs each cycle's frames in bus order: the heartbeat that follows the
    SYNC's torque, not the stop's status read before it, closes the cycle (the vcan suite
    caught the heartbeat logged after the next cycle's frames)."""
    sc = load_scenario()
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, sc, VARIANTS[0])
    ratio = sc.controller.joint_ratio
    drive = StopBeforeSyncDrive(None, cfg, fw, stop_at=40 * ratio)   # a task cycle
    with SynchronousBus(drive, channel="stop-before-sync") as bus:
        bench = Bench(sc, bus)
        rec = bench.run()
    assert "ESTOP" in rec.stop_reason
    benched = [(f.msg.arbitration_id, bytes(f.msg.data)) for f in rec.frames]
    wire = [(m.arbitration_id, bytes(m.data)) for m in drive.wire]
    assert benched == wire[:len(benched)]
    assert bench.lost_heartbeats == 0
