"""The bench's own safety: a drive that stops answering gets the plant held, and what the
bench logs is what python-can reads back."""
from __future__ import annotations

import can
import numpy as np

import drivecore
from hil.bench.lockstep import Bench, BenchTiming
from hil.bench.firmware_config import firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.experiments.paper import VARIANTS, run_loopback
from hil.experiments.records import save_bus_log
from hil.scenario import load_scenario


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
