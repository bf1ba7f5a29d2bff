"""Property 4 on the cyclic streams, frame by frame: a stale frame (a duplicate, a replay) must
have no effect, shown with the drive and its twin that never got the stale frames.

- A replayed SYNC must cost no cycle: the SYNC check used to re-anchor its counter on the
  replay (WRONG_SEQUENCE), so the next genuine SYNC was refused (fixed: on_sync keeps the
  reference for a SYNC behind). After the count has jumped (a SYNC far ahead, taken), a replay
  from before the jump is not "behind" in on_sync's window and still re-anchors: xfail(strict).
- A stale frame must not take a slot of its stream's E2E state machine window: drive.c accept
  and accept_cycle feed every check result to hdc_e2e_sm_check, REPEATED and WRONG_SEQUENCE as
  "neither", pushing older results out, so duplicates flush corrupted frames from the window,
  and a drive that faults MEAS_LOST without them stays ARMED with them. xfail(strict) until
  the firmware is fixed: then it passes, pytest reports it as failing, and the marker goes and
  test_random_frames.STALE_CYCLIC_STREAMS gets the cyclic streams (the random run finds this
  within a few hundred thousand frames, so it runs without stale cyclic frames until then).

The controls show the set-up itself works."""
from __future__ import annotations

from typing import Any

import pytest

import drivecore
from protocol.codec import Protocol
from protocol.e2e import CycleClock, E2EReceiver, E2EStatus

from .firmware_drive import FirmwareDrive
from .frame import Frame, State, padded


class TwinBench:
    """A plant and a host (one Protocol) in front of a drive and its twin; `stale` frames go
    to the drive alone."""

    def __init__(self, fw: drivecore.Firmware, cfg: Any, q0: tuple[float, float]) -> None:
        self.drive, self.twin = FirmwareDrive(fw, cfg), FirmwareDrive(fw, cfg)
        self.proto = Protocol()
        self.q0 = q0
        self.cycle = 0
        self.twin_sent: list[Frame] = []   # what the twin sent on the last frame both got

    def both(self, frame: Frame | Any) -> list[Frame]:
        """A frame (or a python-can message from the encoders) to the drive and its twin."""
        if not isinstance(frame, Frame):
            frame = _frame(frame)
        self.twin_sent = self.twin.receive(frame)
        return self.drive.receive(frame)

    def stale(self, frame: Frame) -> list[Frame]:
        return self.drive.receive(frame)

    def joint(self, j: int) -> Any:
        name = "JOINT1_MEAS" if j == 0 else "JOINT2_MEAS"
        return self.proto.encoder(name)(self.q0[j], 0.0)

    def run_cycle(self, joint1: bool = True) -> tuple[Any, list[Frame]]:
        """One joint cycle; returns its SYNC and what the drive sent on it."""
        self.proto.open_cycle(self.cycle)
        if self.cycle % 10 == 0:
            self.both(self.proto.encoder("FORCE_MEAS")(0.0, 10.0))
            self.both(self.proto.encoder("TASK_SETPOINT")(2, 10.0, 0.1))
        if joint1:
            self.both(self.joint(0))
        self.both(self.joint(1))
        sync = self.proto.encoder("SYNC")(self.cycle)
        out = self.both(sync)
        self.cycle += 1
        return sync, out

    def arm(self) -> None:
        for _ in range(25):
            self.run_cycle()
        self.both(self.proto.encoder("DRIVE_COMMAND")(1, self.proto.sender(
            "DRIVE_COMMAND").request_number(0)))
        assert self.drive.state == self.twin.state == State.ARMED


def _frame(msg: Any) -> Frame:
    return Frame(msg.arbitration_id, msg.dlc, padded(bytes(msg.data)))


def _torque_cycles(out: list[Frame]) -> list[int]:
    return [f.data[2] | f.data[3] << 8 for f in out if f.id == 0x180]


@pytest.fixture
def bench(fw: drivecore.Firmware, paper_cfg: Any, q0: tuple[float, float]) -> TwinBench:
    return TwinBench(fw, paper_cfg, q0)


def test_control_the_bench_s_syncs_are_each_answered(bench: TwinBench) -> None:
    for _ in range(8):
        sync, out = bench.run_cycle()
        assert _torque_cycles(out) == _torque_cycles(bench.twin_sent) == [bench.cycle - 1]


def test_a_replayed_sync_costs_no_cycle(bench: TwinBench) -> None:
    syncs = [bench.run_cycle()[0] for _ in range(6)]
    assert bench.stale(_frame(syncs[2])) == []          # SYNC(2) again, 3 back: refused
    _, out = bench.run_cycle()
    assert _torque_cycles(bench.twin_sent) == [6]
    assert _torque_cycles(out) == [6], "the genuine SYNC(6) after the replayed SYNC(2) was refused"


@pytest.mark.xfail(strict=True, reason="a SYNC from before a jump of the count is not behind "
                   "in on_sync's 4000-cycle window: its WRONG_SEQUENCE re-anchors the counter")
def test_a_replayed_sync_costs_no_cycle_after_the_count_jumped(bench: TwinBench) -> None:
    syncs = [bench.run_cycle()[0] for _ in range(6)]
    bench.cycle = 20_000                                  # the cycle master jumps ahead
    _, out = bench.run_cycle()
    assert _torque_cycles(out) == [20_000]
    assert bench.stale(_frame(syncs[2])) == []            # SYNC(2) from before the jump
    _, out = bench.run_cycle()
    assert _torque_cycles(bench.twin_sent) == [20_001]
    assert _torque_cycles(out) == [20_001], "the genuine SYNC after the replay was refused"


def _corrupt(bench: TwinBench, msg: Any) -> Frame:
    data = bytearray(msg.data)
    data[5] ^= 0x10
    # the host's receiver (the drive's rules) agrees this copy is corrupt, not stale
    probe = E2EReceiver(bench.proto.sender("JOINT1_MEAS").config,
                        clock=CycleClock(bench.cycle))
    assert probe.check(bytes(data)) == E2EStatus.WRONG_CRC
    return Frame(msg.arbitration_id, msg.dlc, bytes(data))


def _cycle_with_corrupt_joint1(bench: TwinBench) -> None:
    bench.proto.open_cycle(bench.cycle)
    genuine = bench.joint(0)
    bench.both(_corrupt(bench, genuine))
    bench.both(genuine)
    bench.both(bench.joint(1))
    bench.both(bench.proto.encoder("SYNC")(bench.cycle))
    bench.cycle += 1


def test_control_a_fourth_corrupted_joint_frame_in_ten_faults_an_armed_drive(
        bench: TwinBench) -> None:
    bench.arm()
    for _ in range(3):
        _cycle_with_corrupt_joint1(bench)
    assert bench.drive.state == State.ARMED
    bench.run_cycle()
    _cycle_with_corrupt_joint1(bench)     # the 4th error within the window of 10
    assert bench.drive.state == State.FAULT
    assert bench.drive.fault_bits & 0x0001   # MEAS_LOST


@pytest.mark.xfail(strict=True, reason="duplicates take E2E state machine slots and flush "
                   "corrupted frames from the window (drive.c accept_cycle -> hdc_e2e_sm_check)")
def test_duplicated_joint_frames_do_not_hide_corrupted_ones(bench: TwinBench) -> None:
    bench.arm()
    for _ in range(3):
        _cycle_with_corrupt_joint1(bench)
    # one more good cycle; the drive alone gets eight copies of its JOINT1_MEAS
    bench.proto.open_cycle(bench.cycle)
    genuine = bench.joint(0)
    bench.both(genuine)
    for _ in range(8):
        assert bench.stale(_frame(genuine)) == []       # REPEATED: refused
    bench.both(bench.joint(1))
    bench.both(bench.proto.encoder("SYNC")(bench.cycle))
    bench.cycle += 1
    _cycle_with_corrupt_joint1(bench)
    assert bench.twin.state == State.FAULT              # the 4th error in ten: MEAS_LOST
    assert bench.drive.state == bench.twin.state, (
        "the drive that also got the duplicates is still "
        f"{State(bench.drive.state).name}: they pushed the corrupted frames out of its window")
