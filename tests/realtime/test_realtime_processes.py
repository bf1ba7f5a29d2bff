"""The real-time bench's two processes on this host, checked for what does not depend on the
machine's speed: which frames answer which SYNC, cycle numbers, when a cycle closes. Every
deadline that matters here is seconds long, so a slow or busy machine changes nothing; the
timing figures themselves are printed by `make realtime`, never asserted."""
from __future__ import annotations

import json
import random
import subprocess
import sys
import time
from pathlib import Path

import can
import drivecore
import pytest

from hil.bench.firmware_config import RunVariant, firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.scenario import load_scenario
from protocol.codec import Protocol

GROUP = "239.74.163.2"
IDS = {name: Protocol().message(name).frame_id for name in
       ("SYNC", "TORQUE_CMD", "JOINT1_MEAS", "JOINT2_MEAS", "FORCE_MEAS", "TASK_SETPOINT",
        "DRIVE_COMMAND", "DRIVE_STATUS")}
NAMES = {v: k for k, v in IDS.items()}
RUNNING = 2


@pytest.fixture
def port() -> int:
    return 20000 + random.randrange(20000)


def _bus(port: int) -> can.BusABC:
    try:
        return can.Bus(interface="udp_multicast", channel=GROUP, port=port, fd=False)
    except (can.CanError, OSError) as e:
        pytest.skip(f"no UDP multicast on this machine ({e})")


def _recv_until(bus: can.BusABC, want, timeout_s: float = 30.0) -> list[can.Message]:
    """Frames until one satisfies `want` (included); ours, handed back, are left out."""
    got = []
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        msg = bus.recv(timeout=0.5)
        if msg is None or msg.channel == "test":
            continue
        got.append(msg)
        if want(msg):
            return got
    raise AssertionError(f"no awaited frame within {timeout_s} s; got {[NAMES.get(m.arbitration_id) for m in got]}")


def _send(bus: can.BusABC, msg: can.Message) -> None:
    msg.channel = "test"
    bus.send(msg)


def _drive_timer(port: int, tmp_path: Path, *extra: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "hil.bench.drive_timer", "--interface",
                             "udp_multicast", "--channel", GROUP, "--port", str(port),
                             "--stats", str(tmp_path / "drive.json"), *extra])


def test_the_drive_process_closes_each_cycle_at_its_deadline_when_no_measurement_comes(
        port, tmp_path):
    bus = _bus(port)
    proto = Protocol()
    try:
        drive = _drive_timer(port, tmp_path, "--cycles", "30", "--deadline-us", "2000")
        order = []
        while len(order) < 60:
            msg = _recv_until(bus, lambda m: m.arbitration_id in (IDS["SYNC"], IDS["TORQUE_CMD"]))[-1]
            name, values, _, _ = proto.decode_values(msg)
            order.append((name, int(values[proto.layout(name).signal_names.index("cycle")])))
        assert drive.wait(timeout=60) == 0
    finally:
        bus.shutdown()
    # SYNC(k), then TORQUE_CMD(k), k = 0, 1, 2, ...: every cycle closed, at its deadline
    assert order == [(n, k) for k in range(30) for n in ("SYNC", "TORQUE_CMD")]
    stats = json.loads((tmp_path / "drive.json").read_text())
    assert stats["cycles"] == 30 and stats["deadline_misses"] == 30
    assert stats["final_state"] == 0   # IDLE: nobody armed it


def test_the_drive_process_closes_the_cycle_when_the_measurements_are_in(port, tmp_path):
    """A deadline of 5 s: the cycle can only close on the measurements (the test's answers),
    never on time, so no miss whatever the machine's speed; the torque follows the answer."""
    bus = _bus(port)
    plant = Protocol()
    joint1, joint2 = plant.encoder("JOINT1_MEAS"), plant.encoder("JOINT2_MEAS")
    try:
        drive = _drive_timer(port, tmp_path, "--cycles", "20", "--deadline-us", "5000000")
        for k in range(20):
            sync = _recv_until(bus, lambda m: m.arbitration_id == IDS["SYNC"])[-1]
            assert plant.decode_values(sync).values[0] == k
            _send(bus, joint1(0.5, 0.0))
            _send(bus, joint2(1.0, 0.0))
            torque = _recv_until(bus, lambda m: m.arbitration_id == IDS["TORQUE_CMD"])[-1]
            cycle = plant.decode_values(torque).values[
                plant.layout("TORQUE_CMD").signal_names.index("cycle")]
            assert cycle == k
        assert drive.wait(timeout=60) == 0
    finally:
        bus.shutdown()
    stats = json.loads((tmp_path / "drive.json").read_text())
    assert stats["cycles"] == 20 and stats["deadline_misses"] == 0
    assert stats["e2e_errors"] == 0


def test_a_measurement_after_its_cycle_closed_does_not_close_the_next_one():
    """Cycle master: the plant samples on SYNC(k+1), so joint frames that came after cycle k
    closed (late answers to k) are not the measurements of k+1. Counted for k+1 they closed it
    at once on stale data, and every later cycle with it, one period behind (seen on this
    host: the paper task diverged). No clock here: the library is called directly."""
    fw = drivecore.load("f32")
    drive = InProcessDrive(None, firmware_config(fw, load_scenario(), RunVariant("deadbeat")), fw)
    lib, d = fw.lib, drive.drive
    plant = Protocol()
    joint1, joint2 = plant.encoder("JOINT1_MEAS"), plant.encoder("JOINT2_MEAS")
    lib.hdc_drive_open_cycle(d)
    plant.open_cycle(0)                # the plant's frames carry their cycle (cycle-bound E2E)
    drive.handle(joint1(0.5, 0.0))
    drive.handle(joint2(1.0, 0.0))
    assert lib.hdc_drive_cycle_complete(d)
    lib.hdc_drive_close_cycle(d)
    late = joint1(0.5, 0.0), joint2(1.0, 0.0)   # late: of cycle 0, after it closed
    lib.hdc_drive_open_cycle(d)        # SYNC(1)
    for frame in late:
        drive.handle(frame)
    assert not lib.hdc_drive_cycle_complete(d)
    plant.open_cycle(1)
    drive.handle(joint1(0.5, 0.0))     # the answers to SYNC(1)
    drive.handle(joint2(1.0, 0.0))
    assert lib.hdc_drive_cycle_complete(d)


def test_the_follower_answers_every_sync_with_the_frames_of_its_cycle(port, tmp_path):
    """The test plays the drive: SYNC(k), answers, TORQUE_CMD(k). The follower sends the
    joint measurements for every SYNC, the force and the set-point first in task cycles
    (k % 10 == 0), ARM and START when the streams have been fresh for a while, records the
    task from the first RUNNING torque and ends it after its 20 cycles. Its answer deadline
    is 60 s: no SYNC is ever too old, whatever the machine's speed."""
    bus = _bus(port)
    drive = Protocol()
    sync = drive.encoder("SYNC")
    torque = drive.encoder("TORQUE_CMD")
    torque_names = drive.layout("TORQUE_CMD").signal_names
    command_at = drive.layout("DRIVE_COMMAND").signal_names.index("command")
    follower = subprocess.Popen(
        [sys.executable, "-m", "hil.bench.follower", "--interface", "udp_multicast",
         "--channel", GROUP, "--port", str(port), "--duration", "0.02",
         "--deadline-us", "60000000", "--silence-s", "30", "--report",
         str(tmp_path / "follower.json")], stdout=subprocess.PIPE, text=True)
    try:
        assert follower.stdout is not None and follower.stdout.readline().strip() == "ready"
        state, k0, commands = 0, None, []
        for k in range(200):
            _send(bus, sync(k))
            if k0 is not None and k - k0 == 20:   # SYNC(k0 + 20) ends the 20-cycle task
                last = _recv_until(bus, lambda m: m.arbitration_id == IDS["DRIVE_COMMAND"])
                assert [NAMES.get(m.arbitration_id) for m in last] == ["DRIVE_COMMAND"]
                assert drive.decode_values(last[-1]).values[command_at] == 0   # DISARM
                break
            answer = _recv_until(bus, lambda m: m.arbitration_id == IDS["JOINT2_MEAS"])
            names = [NAMES.get(m.arbitration_id) for m in answer]
            for m in answer:
                if m.arbitration_id == IDS["DRIVE_COMMAND"]:
                    commands.append(int(drive.decode_values(m).values[command_at]))
            names = [n for n in names if n != "DRIVE_COMMAND"]
            expected = (["FORCE_MEAS", "TASK_SETPOINT"] if k % 10 == 0 else []) + \
                ["JOINT1_MEAS", "JOINT2_MEAS"]
            assert names == expected, f"SYNC({k}) answered with {names}"
            if commands[-1:] == [1] and state == 0:
                state = 1                      # armed
            elif commands[-1:] == [2] and state == 1 and k % 10 == 0:
                state, k0 = RUNNING, k         # started on a task cycle
            values = {"drive_state": state, "cycle": k, "tau1": 0.0, "tau2": 0.0}
            _send(bus, torque(*(values[n] for n in torque_names)))
        assert follower.wait(timeout=60) == 0
    finally:
        if follower.poll() is None:
            follower.kill()
        bus.shutdown()
    assert k0 is not None, f"never started; commands sent {commands}"
    assert commands[:2] == [1, 2]
    report = json.loads((tmp_path / "follower.json").read_text())
    assert report["stop_reason"] == "completed"
    assert report["cycles_recorded"] == 20
    assert report["syncs"] == report["answered"] + 1 == k + 1   # the last SYNC ends the task
    assert report["stale_syncs"] == 0 and report["torques_missing"] == 0
