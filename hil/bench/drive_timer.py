"""The drive as cycle master on its own timer, in its own process: the firmware library
(drivecore, cffi) on any python-can bus, for hosts without SocketCAN.

    python -m hil.bench.drive_timer --interface udp_multicast --channel 239.74.163.2 \
        --port 43113 [--scenario FILE] [--deadline-us 800] [--stats FILE]

It is the master-mode loop of firmware/ports/linux/drive_main.c (`hdc-drive --mode master`),
rule for rule, around the same C functions: at each absolute deadline t_k (clock_nanosleep,
CLOCK_MONOTONIC, TIMER_ABSTIME) hdc_drive_open_cycle queues SYNC(k); frames are handed to
hdc_drive_receive until hdc_drive_cycle_complete or t_k + deadline (a deadline miss: the
cycle closes without them and the drive bridges, as for a lost frame); hdc_drive_close_cycle
sends TORQUE_CMD(k); frames between cycles until 95 % of the period; a cycle that overran by
more than half a period gives up its slots, the grid never shifts. SIGINT/SIGTERM: zero
torque (hdc_drive_shutdown), statistics to --stats (the keys of hdc-drive's, plus per-state
figures), exit 0."""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path
from typing import Any

import can
import numpy as np

import drivecore

from hil.bench.firmware_config import firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.realtime_process import (AbsoluteSleep, LatencyRecord, enter_realtime,
                                        freeze_heap, open_bus)
from hil.scenario import DEFAULT_SCENARIO, load_scenario_for

RUNNING = 2
DRIVE_TAG = "drive"   # on udp_multicast what we send comes back to us: we drop it by this tag


class DriveTimer:
    """The firmware on `bus`, keeping the cycle with its own clock."""

    def __init__(self, bus: can.BusABC, cfg: Any, fw: drivecore.Firmware, *,
                 deadline_us: int = 800, meas_hold_max: int | None = None,
                 capacity: int = 600_000, own_tag: str | None = None) -> None:
        """`own_tag`: the channel tag of what we send, for buses that hand it back to us
        (udp_multicast; a CAN controller never receives its own frames)."""
        ffi, lib = fw.ffi, fw.lib
        limits = ffi.new("hdc_drive_limits *")
        lib.hdc_drive_default_limits(cfg, limits)
        if meas_hold_max is not None:
            limits.meas_hold_max = meas_hold_max
        self.node = InProcessDrive(None, cfg, fw, limits=limits)
        self.fw, self.bus = fw, bus
        self.drive = self.node.drive
        # (long long)(hdc_config_joint_period(&cfg) * 1e9f), as the C port computes it
        self.period_ns = int(np.float32(lib.hdc_config_joint_period(cfg)) * np.float32(1e9))
        self.deadline_ns = deadline_us * 1000
        self.stop_requested = False
        self.own_tag = own_tag
        self._sleep = AbsoluteSleep()
        self._tx = ffi.new("hdc_can_frame *")
        # per-cycle figures, preallocated: the loop appends nothing
        self.latency = LatencyRecord(capacity)           # SYNC sent -> cycle closed, ns
        self.complete = np.zeros(capacity, dtype=np.bool_)
        self.state = np.zeros(capacity, dtype=np.int8)   # drive state after the close
        self.cycles = 0
        self.deadline_misses = 0
        self.late_wakeups = 0
        self.max_wake_late_ns = 0

    # ------------------------------------------------------------------ bus
    def _flush(self) -> None:
        ffi, lib, tx = self.fw.ffi, self.fw.lib, self._tx
        while lib.hdc_drive_pop_tx(self.drive, tx):
            self._send(can.Message(arbitration_id=tx.id, is_extended_id=False, dlc=tx.dlc,
                                   data=ffi.buffer(tx.data, tx.dlc)[:], check=False))

    def _send(self, msg: can.Message) -> None:
        if self.own_tag is not None:
            msg.channel = self.own_tag
        try:
            self.bus.send(msg)
        except can.CanOperationError:
            pass   # a full TX queue: the frame is lost, the peer's E2E sees it (as the C port)

    def _service(self, t_end_ns: int, until_complete: bool) -> None:
        """Frames to the firmware until t_end_ns, or until the open cycle is complete."""
        lib, drive, tag = self.fw.lib, self.drive, self.own_tag
        while not self.stop_requested:
            if until_complete and lib.hdc_drive_cycle_complete(drive):
                return
            left = t_end_ns - time.monotonic_ns()
            if left <= 0:
                return
            msg = self.bus.recv(timeout=left * 1e-9)
            if msg is None or (tag is not None and msg.channel == tag):
                continue   # time is up, or our own frame handed back
            for reply in self.node.handle(msg):
                self._send(reply)

    # ------------------------------------------------------------------ loop
    def run(self, cycles: int = 0) -> None:
        lib, drive, period = self.fw.lib, self.drive, self.period_ns
        t_k = time.monotonic_ns() + period
        while not self.stop_requested and (cycles <= 0 or self.cycles < cycles):
            self._sleep.until(t_k)
            late = time.monotonic_ns() - t_k
            if late > self.max_wake_late_ns:
                self.max_wake_late_ns = late
            if late > period // 2:
                self.late_wakeups += 1
            lib.hdc_drive_open_cycle(drive)
            t_sync = time.monotonic_ns()
            self._flush()
            self._service(t_k + self.deadline_ns, True)
            complete = bool(lib.hdc_drive_cycle_complete(drive))
            if not complete:
                self.deadline_misses += 1
            lib.hdc_drive_close_cycle(drive)
            self._flush()
            self.latency.add(time.monotonic_ns() - t_sync)
            if self.cycles < self.complete.size:
                self.complete[self.cycles] = complete
                self.state[self.cycles] = drive.state
            self.cycles += 1
            # frames between cycles (commands, set-points), then the next absolute deadline
            self._service(t_k + period - period // 20, False)
            t_k += period
            while time.monotonic_ns() - t_k > period // 2:   # overran: its slots are lost
                t_k += period
                self.late_wakeups += 1

    def shutdown(self) -> None:
        self.fw.lib.hdc_drive_shutdown(self.drive)   # zero torque before leaving
        self._flush()

    def stats(self) -> dict[str, Any]:
        n = min(self.cycles, self.complete.size)
        running = self.state[:n] == RUNNING
        lat = self.latency.samples[:self.latency.count]
        lat_running = LatencyRecord(int(running.sum()))
        for v in lat[:n][running]:
            lat_running.add(int(v))
        drive = self.drive
        return {
            "mode": "master", "cycles": self.cycles, "deadline_misses": self.deadline_misses,
            "late_wakeups": self.late_wakeups,
            "max_wake_late_us": round(self.max_wake_late_ns / 1e3, 1),
            "sync_to_torque_us": self.latency.figures_us(),
            "missed_cycles_first": [int(c) for c in np.nonzero(~self.complete[:n])[0][:40]],
            "running_cycles": int(running.sum()),
            "running_deadline_misses": int((~self.complete[:n] & running).sum()),
            "running_sync_to_torque_us": lat_running.figures_us(),
            "e2e_errors": int(drive.e2e_errors), "final_state": int(drive.state),
            "fault_bits": int(drive.fault_bits),
        }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.bench.drive_timer",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--interface", default="udp_multicast", help="python-can interface")
    ap.add_argument("--channel", default="239.74.163.2")
    ap.add_argument("--port", type=int, default=None, help="udp_multicast: the UDP port")
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    ap.add_argument("--variant", choices=("deadbeat", "continuous"), default="deadbeat")
    ap.add_argument("--deadline-us", type=int, default=800)
    ap.add_argument("--meas-hold-max", type=int, default=None)
    ap.add_argument("--cycles", type=int, default=0, help="stop after N cycles (0: on SIGTERM)")
    ap.add_argument("--stats", type=Path, default=None, help="timing statistics, JSON, at exit")
    ap.add_argument("--cpu", type=int, default=None, help="pin to this CPU")
    ap.add_argument("--priority", type=int, default=None, help="SCHED_FIFO priority")
    args = ap.parse_args(argv)
    if args.deadline_us < 10:
        ap.error("--deadline-us must be >= 10")
    scenario = load_scenario_for("python -m hil.bench.drive_timer", args.scenario)
    fw = drivecore.load("f32")
    from hil.experiments.paper import VARIANTS   # the paper's two runs: deadbeat, continuous
    variant = {v.name: v for v in VARIANTS}[args.variant]
    bus = open_bus(args.interface, args.channel, args.port)
    timer = DriveTimer(bus, firmware_config(fw, scenario, variant), fw,
                       deadline_us=args.deadline_us, meas_hold_max=args.meas_hold_max,
                       own_tag=DRIVE_TAG if args.interface == "udp_multicast" else None)

    def on_signal(signum: int, frame: object) -> None:
        timer.stop_requested = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    grant = enter_realtime(priority=args.priority, cpu=args.cpu)
    freeze_heap(grant)
    print(f"drive_timer: cycle master on {args.interface} {args.channel}, joint period "
          f"{timer.period_ns / 1e3:.0f} us, deadline {args.deadline_us} us; {grant.line()}",
          file=sys.stderr, flush=True)
    try:
        timer.run(args.cycles)
    finally:
        timer.shutdown()
        bus.shutdown()
    stats = {**timer.stats(), "process": grant.as_dict()}
    if args.stats is not None:
        args.stats.write_text(json.dumps(stats, indent=2) + "\n")
    print(f"drive_timer: stopped after {timer.cycles} cycles, {timer.deadline_misses} deadline "
          "misses, zero torque commanded", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
