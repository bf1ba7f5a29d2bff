"""Issue 14: the drive's cycle-bound streams (JOINT1/2_MEAS, FORCE_MEAS, TASK_SETPOINT). A
frame counts only for the cycle it carries, and none older than the last accepted of its
stream is used: a replay 16 cycles later (the 4-bit counter's blind spot, acted on before), one
15 later (taken for "one lost" before), a late or a repeated frame are refused and counted, and
the drive does what it does for a lost frame. A frame ahead after lost SYNCs counts when its
SYNC comes; a SYNC behind the last is refused without costing the next one."""
from __future__ import annotations

import can
import pytest

from .requests import cycle


def _joint1(h, cycle_of: int, position: float) -> can.Message:
    h.host.open_cycle(cycle_of % 60000)
    return h.host.encode("JOINT1_MEAS", {"position": position, "velocity": 0.0})


def _one_cycle(h, joint1: can.Message | None, *, setpoint: bool = True):
    """The plant's cycle h.cycle with this JOINT1_MEAS frame (None: lost), the rest intact."""
    k = h.cycle
    h.host.open_cycle(k % 60000)
    if k % int(h.drive.drive.cfg.joint_ratio) == 0:
        h.send("FORCE_MEAS", fx=0.0, fy=10.0)
        if setpoint:
            h.send("TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    if joint1 is not None:
        h.send_raw(joint1)
    h.host.open_cycle(k % 60000)
    h.send("JOINT2_MEAS", position=float(h.q0[1]), velocity=0.0)
    replies = h.send("SYNC", cycle=k % 60000)
    h.cycle += 1
    return h.torque(replies).signals


def _running(h):
    h.run_until_running()
    for _ in range(3):
        cycle(h, setpoint=True)


@pytest.mark.parametrize("age", [16, 15, 32, 1, 2])
def test_a_replayed_joint_frame_is_refused_and_the_drive_holds(harness, age) -> None:
    """Frame k replaced by the frame of cycle k - age: counted as an E2E error, and the torque
    is what the drive sends when frame k is lost (it holds), not one computed from the old
    measurement (which would differ: the replayed position is far off)."""
    h = harness
    _running(h)
    recorded = {}
    for _ in range(age):
        recorded[h.cycle] = _joint1(h, h.cycle, float(h.q0[0]) + 0.3)   # far off: it would show
        _one_cycle(h, _joint1(h, h.cycle, float(h.q0[0])))
    errors = int(h.drive.drive.e2e_errors)
    held = [float(x) for x in h.drive.drive.last_cmd.tau]
    out = _one_cycle(h, recorded[h.cycle - age])
    assert int(h.drive.drive.e2e_errors) == errors + 1
    assert h.state == h.lib.HDC_DRIVE_RUNNING
    assert float(h.drive.drive.meas.q[0]) == pytest.approx(float(h.q0[0]), abs=1e-5)
    assert (out["tau1"], out["tau2"]) == pytest.approx((round(held[0] / 0.02) * 0.02,
                                                         round(held[1] / 0.02) * 0.02), abs=0.021)
    # the next genuine frame is taken as ever: a refused frame moves nothing
    errors = int(h.drive.drive.e2e_errors)
    _one_cycle(h, _joint1(h, h.cycle, float(h.q0[0])))
    assert int(h.drive.drive.e2e_errors) == errors and int(h.drive.drive.meas_missing_run) == 0


def test_a_late_or_repeated_joint_frame_is_refused(harness) -> None:
    h = harness
    _running(h)
    k = h.cycle
    late = _joint1(h, k, float(h.q0[0]) + 0.3)
    _one_cycle(h, None)                         # frame k lost in its cycle ...
    errors = int(h.drive.drive.e2e_errors)
    h.send_raw(late)                            # ... and delivered after SYNC(k)
    assert int(h.drive.drive.e2e_errors) == errors + 1
    assert float(h.drive.drive.meas.q[0]) == pytest.approx(float(h.q0[0]), abs=1e-5)
    frame = _joint1(h, h.cycle, float(h.q0[0]))
    h.send_raw(frame)
    h.send_raw(frame)                           # a duplicate: REPEATED
    assert int(h.drive.drive.e2e_errors) == errors + 2
    assert int(h.drive.drive.rx[h.lib.HDC_RX_JOINT1].last_status) == 5


def test_frames_ahead_after_lost_syncs_count_for_their_cycle(harness) -> None:
    h = harness
    _running(h)
    for lost in (1, 2, 3):
        h.cycle += lost                         # SYNCs lost: the frames carry the plant's cycle
        before = int(h.drive.drive.deadline_misses)
        _one_cycle(h, _joint1(h, h.cycle, float(h.q0[0])))
        assert int(h.drive.drive.deadline_misses) == before + lost
        assert int(h.drive.drive.meas_missing_run) == 0, "the frames ahead were not used"
        assert h.state == h.lib.HDC_DRIVE_RUNNING
        cycle(h, setpoint=True)


def test_a_sync_behind_the_last_is_refused_and_costs_nothing(harness) -> None:
    """A replayed SYNC (the same, 2, 15 or 16 cycles back) is refused as no new period, and
    the counter check it passes or trips does not make the next genuine SYNC fail."""
    h = harness
    _running(h)
    for back in (0, 2, 15, 16, 100):
        rejects = int(h.drive.drive.value_rejects)
        cycles = int(h.drive.drive.cycles)
        h.send("SYNC", cycle=(h.cycle - 1 - back) % 60000)
        assert int(h.drive.drive.cycles) == cycles, f"a SYNC {back} behind ran a cycle"
        assert int(h.drive.drive.value_rejects) + int(h.drive.drive.e2e_errors) > rejects
        replies = cycle(h, setpoint=True)       # the next genuine SYNC: taken
        assert int(h.drive.drive.cycles) == cycles + 1
        assert h.torque(replies).signals["drive_state"] == h.lib.HDC_DRIVE_RUNNING


def test_the_cycle_master_lost_then_back_with_another_count(harness) -> None:
    """After sync_timeout_cycles without SYNC a new count starts, whatever its number, at the
    second of two consecutive SYNCs (a lone replay is not a restart), and the cycle-bound
    streams follow it."""
    h = harness
    for _ in range(25):
        cycle(h)
    for _ in range(int(h.drive.drive.limits.sync_timeout_cycles)):
        h.lib.hdc_drive_sync_timeout(h.drive.drive)
    h.cycle -= 500                               # a restarted plant, 500 cycles back
    cycles = int(h.drive.drive.cycles)
    assert not [m for m in cycle(h) if m.name == "TORQUE_CMD"]   # remembered, not taken
    for _ in range(3):
        cycle(h)
    assert int(h.drive.drive.cycles) == cycles + 3
    assert int(h.drive.drive.meas_missing_run) == 0


def test_frames_before_the_first_sync_are_not_judged(harness) -> None:
    h = harness
    h.send("JOINT1_MEAS", position=0.1, velocity=0.0)
    h.send("TASK_SETPOINT", force_axes=1, f_d=1.0, v_d=0.0)
    d = h.drive.drive
    assert int(d.e2e_errors) == 0 and int(d.value_rejects) == 0
    assert int(d.rx[h.lib.HDC_RX_JOINT1].status_count[2]) == 0   # not even INITIAL
    assert float(d.meas.q[0]) == 0.0 and not d.setpoint_valid


def test_a_set_point_may_be_late_but_never_older_than_the_last(harness) -> None:
    """TASK_SETPOINT carries its cycle: a host 200 cycles behind is heard, a replay of an
    older set-point is not."""
    h = harness
    for _ in range(300):
        cycle(h)
    def setpoint(at: int, f_d: float) -> None:
        h.host.open_cycle(at % 60000)
        h.send("TASK_SETPOINT", force_axes=2, f_d=f_d, v_d=0.0)
    errors = int(h.drive.drive.e2e_errors)
    setpoint(h.cycle - 200, 12.0)               # late, but the newest: taken
    assert float(h.drive.drive.setpoint.force[1]) == pytest.approx(12.0)
    setpoint(h.cycle - 210, 5.0)                # older than the last: refused
    assert float(h.drive.drive.setpoint.force[1]) == pytest.approx(12.0)
    setpoint(h.cycle - 1001, 5.0)               # beyond the 1000 cycles a host may lag
    assert int(h.drive.drive.e2e_errors) == errors + 2
    setpoint(h.cycle, 14.0)
    assert float(h.drive.drive.setpoint.force[1]) == pytest.approx(14.0)


def test_master_mode_takes_only_the_open_cycles_frames(harness) -> None:
    """The drive as cycle master: SYNC(k) opens k, the plant answers with the frames of k; one
    of k that comes after k closed does not complete k + 1, nor does one for k + 1 sent
    before SYNC(k + 1) opened it count for k."""
    h = harness
    lib, d = h.lib, h.drive.drive
    def joints(k: int) -> None:
        h.host.open_cycle(k)                    # both encoded first: the drive's answers,
        frames = [h.host.encode("JOINT1_MEAS", {"position": 0.5, "velocity": 0.0}),
                  h.host.encode("JOINT2_MEAS", {"position": 1.0, "velocity": 0.0})]
        for f in frames:                        # decoded, move the host's clock
            h.send_raw(f)
    lib.hdc_drive_open_cycle(d)                 # SYNC(0)
    joints(0)
    assert lib.hdc_drive_cycle_complete(d)
    lib.hdc_drive_close_cycle(d)
    joints(0)                                   # late answers to 0: REPEATED
    lib.hdc_drive_open_cycle(d)                 # SYNC(1)
    assert not lib.hdc_drive_cycle_complete(d)
    joints(1)
    assert lib.hdc_drive_cycle_complete(d)
    lib.hdc_drive_close_cycle(d)
    lib.hdc_drive_open_cycle(d)                 # SYNC(2)
    joints(3)                                   # ahead of the open cycle: not this cycle's
    assert not lib.hdc_drive_cycle_complete(d)
