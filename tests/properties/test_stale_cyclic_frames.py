"""Property 4 on the cyclic streams, frame by frame: a stale frame (a duplicate, a replay) must
have no effect, shown with the drive and its twin that never got the stale frames.

- A replayed SYNC must cost no cycle, also after the count has jumped (a SYNC far ahead,
  taken): the drive judges a SYNC by the cycle it carries and never re-anchors on a replay.
  (The SYNC check used to re-anchor its counter on the replay, WRONG_SEQUENCE, so the next
  genuine SYNC was refused.)
- A stale frame must not take a slot of its stream's E2E state machine window: otherwise
  duplicates flush corrupted frames from the window, and a drive that faults MEAS_LOST
  without them stays ARMED with them. (drive.c used to feed every check result to
  hdc_e2e_sm_check, REPEATED and WRONG_SEQUENCE as "neither"; the random run found that
  within a few hundred thousand frames.)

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


def _master_lost(bench: TwinBench) -> None:
    """The cycle master goes silent for the port's sync_timeout_cycles periods: both drives
    count the periods without SYNC (hdc_drive_sync_timeout)."""
    for _ in range(int(bench.drive.drive.limits.sync_timeout_cycles)):
        bench.twin.sync_timeout()
        bench.drive.sync_timeout()


def test_a_replayed_sync_costs_no_cycle_after_the_count_jumped(bench: TwinBench) -> None:
    syncs = [bench.run_cycle()[0] for _ in range(6)]
    _master_lost(bench)
    bench.cycle = 20_000                                  # the restarted master's new count
    _, out = bench.run_cycle()
    assert _torque_cycles(out) == []                      # a new count starts at two in a row
    _, out = bench.run_cycle()
    assert _torque_cycles(out) == [20_001]
    assert bench.stale(_frame(syncs[2])) == []            # SYNC(2) from before the restart
    _, out = bench.run_cycle()
    assert _torque_cycles(bench.twin_sent) == [20_002]
    assert _torque_cycles(out) == [20_002], "the genuine SYNC after the replay was refused"


def test_a_lone_replayed_sync_starts_no_new_count_when_the_master_is_lost(
        bench: TwinBench) -> None:
    syncs = [bench.run_cycle()[0] for _ in range(30)]
    _master_lost(bench)
    assert bench.stale(_frame(syncs[3])) == []            # SYNC(3): 27 behind
    bench.cycle += int(bench.drive.drive.limits.sync_timeout_cycles)   # the master resumes
    _, out = bench.run_cycle()
    assert _torque_cycles(out) == _torque_cycles(bench.twin_sent) == [bench.cycle - 1], (
        "the resumed master's SYNC was refused after a replay")


def test_a_replayed_sync_from_far_ahead_moves_nothing(bench: TwinBench) -> None:
    """A replay from before the master restarted (or from before the count wrapped) is ahead
    of today's count: taken, it would move the drive's cycle by up to 60 s and answer."""
    bench.cycle = 20_000
    old = [bench.run_cycle()[0] for _ in range(6)]
    _master_lost(bench)
    bench.cycle = 5_000                                   # the master restarts lower
    for _ in range(7):
        bench.run_cycle()
    assert bench.stale(_frame(old[3])) == []              # SYNC(20003): 15,000 ahead
    assert bench.drive.effect_differences(bench.twin) == []
    _, out = bench.run_cycle()
    assert _torque_cycles(out) == _torque_cycles(bench.twin_sent) == [5_007]


def test_control_syncs_lost_within_the_window_are_bridged(bench: TwinBench) -> None:
    """SYNCs lost without the port counting them (up to 16): the next one is still taken."""
    for _ in range(4):
        bench.run_cycle()
    bench.cycle += 15                                      # 15 SYNCs that never came
    _, out = bench.run_cycle()
    assert _torque_cycles(out) == [19]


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
