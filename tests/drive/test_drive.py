"""The drive application: states, E2E supervision and the safe reactions to bus faults."""
from __future__ import annotations

import can
import pytest


def test_every_sync_is_answered_with_a_torque_for_that_cycle(harness):
    for k in range(15):
        t = harness.torque(harness.cycle_frames())
        assert t.signals["cycle"] == k
        assert t.signals["tau1"] == 0.0 and t.signals["tau2"] == 0.0   # IDLE: no torque
    statuses = [m for m in harness.sent if m.arbitration_id == 0x300]
    assert len(statuses) == 2          # heartbeat on task cycles 0 and 10


def test_enable_needs_a_fresh_measurement_stream(harness):
    harness.send("DRIVE_COMMAND", command=1, sequence=0)     # nothing measured yet
    assert harness.state == harness.lib.HDC_DRIVE_IDLE
    harness.run_until_running()
    assert harness.state == harness.lib.HDC_DRIVE_RUNNING


def test_start_takes_effect_on_a_task_cycle(harness):
    for _ in range(23):
        harness.cycle_frames()
    harness.send("DRIVE_COMMAND", command=1, sequence=0)
    harness.send("DRIVE_COMMAND", command=2, sequence=0)
    states = []
    for _ in range(10):
        k = harness.cycle
        t = harness.torque(harness.cycle_frames())
        states.append((k, t.signals["drive_state"]))
    first_running = next(k for k, s in states if s == 2)
    assert first_running % 10 == 0


def test_running_drive_commands_torque_and_it_is_bounded(harness):
    harness.run_until_running()
    for _ in range(30):
        t = harness.torque(harness.cycle_frames(f_d=300.0))
        assert abs(t.signals["tau1"]) <= 500.0 and abs(t.signals["tau2"]) <= 500.0
    assert any(m.arbitration_id == 0x180 and m.data[4:8] != bytes(4) for m in harness.sent)


def test_corrupted_frame_is_counted_and_not_used(harness):
    harness.run_until_running()
    msg = harness.host.encode("JOINT1_MEAS", {"position": 3.0, "velocity": 0.0})
    data = bytearray(msg.data)
    data[4] ^= 0x40                                     # a flipped bit on the wire
    before = harness.drive.drive.e2e_errors
    harness.send_raw(can.Message(arbitration_id=msg.arbitration_id, data=bytes(data),
                                 is_extended_id=False))
    assert harness.drive.drive.e2e_errors == before + 1
    assert harness.drive.drive.meas.q[0] == pytest.approx(harness.q0[0], abs=1e-5)  # not 3.0


def test_repeated_counter_is_rejected(harness):
    harness.run_until_running()
    msg = harness.host.encode("JOINT2_MEAS", {"position": 1.0, "velocity": 0.0})
    harness.send_raw(msg)
    before = harness.drive.drive.e2e_errors
    harness.send_raw(msg)                                # replayed frame
    assert harness.drive.drive.e2e_errors == before + 1


def test_lost_measurements_are_bridged_then_fault_to_zero_torque(harness):
    harness.run_until_running()
    limit = int(harness.drive.drive.limits.meas_hold_max)
    held = []
    for _ in range(limit):
        t = harness.torque(harness.cycle_frames(joints=(0,)))     # joint 2 frame lost
        held.append(t.signals["drive_state"])
    assert held == [2] * limit                                   # bridged: still running
    t = harness.torque(harness.cycle_frames(joints=(0,)))
    assert t.signals["drive_state"] == 3                         # FAULT
    assert t.signals["tau1"] == 0.0 and t.signals["tau2"] == 0.0
    assert harness.drive.drive.fault_bits & harness.lib.HDC_FAULT_MEAS_LOST
    # latched: good frames do not bring torque back without clear_fault
    t = harness.torque(harness.cycle_frames())
    assert t.signals["drive_state"] == 3 and t.signals["tau1"] == 0.0


def test_emergency_stop_zeroes_torque_in_the_next_cycle_even_if_corrupted(harness):
    harness.run_until_running()
    msg = harness.host.encode("EMERGENCY_STOP", {"reason": 1})
    bad = bytearray(msg.data)
    bad[0] ^= 0xFF                                               # wrong CRC: still obeyed
    harness.send_raw(can.Message(arbitration_id=1, data=bytes(bad), is_extended_id=False))
    t = harness.torque(harness.cycle_frames())
    assert t.signals["drive_state"] == 4
    assert t.signals["tau1"] == 0.0 and t.signals["tau2"] == 0.0
    harness.send("DRIVE_COMMAND", command=3, sequence=0)          # clear_fault
    assert harness.state == harness.lib.HDC_DRIVE_IDLE


def test_sync_timeout_faults_and_commands_zero(harness):
    harness.run_until_running()
    drive = harness.drive.drive
    for _ in range(int(drive.limits.sync_timeout_cycles)):
        harness.lib.hdc_drive_sync_timeout(drive)
    assert harness.state == harness.lib.HDC_DRIVE_FAULT
    assert drive.fault_bits & harness.lib.HDC_FAULT_SYNC_LOST
    tx = harness.drive.fw.ffi.new("hdc_can_frame *")
    assert harness.lib.hdc_drive_pop_tx(drive, tx)
    t = harness.host.decode(can.Message(arbitration_id=tx.id, data=bytes(tx.data[0:tx.dlc]),
                                        is_extended_id=False))
    assert t.name == "TORQUE_CMD" and t.signals["tau1"] == 0.0 and t.signals["drive_state"] == 3


def test_setpoint_with_another_selection_is_refused(harness):
    harness.send("SYNC", cycle=0)          # the drive judges cycle-bound frames once it has one
    before = harness.drive.drive.value_rejects
    harness.send("TASK_SETPOINT", force_axes=1, f_d=10.0, v_d=0.1)
    assert harness.drive.drive.value_rejects == before + 1
    assert not harness.drive.drive.setpoint_valid


def test_stale_force_faults_the_running_drive(harness):
    harness.run_until_running()
    for _ in range(int(harness.drive.drive.limits.force_max_age) + 1):
        harness.cycle_frames(force=False)
    assert harness.state == harness.lib.HDC_DRIVE_FAULT
    assert harness.drive.drive.fault_bits & harness.lib.HDC_FAULT_FORCE_LOST


def test_unknown_and_oversized_frames_are_ignored(harness):
    assert harness.drive.handle(can.Message(arbitration_id=0x7FF, data=b"\x00" * 8,
                                            is_extended_id=False)) == []
    assert harness.state == harness.lib.HDC_DRIVE_IDLE


def test_status_reports_the_longest_joint_tick_since_the_previous_status(harness):
    """DRIVE_STATUS.joint_tick_time is the worst tick of its window (what a deadline cares
    about), not whichever tick came last; each status opens a new window."""
    def statuses(replies):
        return [r for r in replies if r.name == "DRIVE_STATUS"]

    ratio = int(harness.drive.drive.cfg.joint_ratio)
    windows = []
    for window_ns in ([3_000, 41_500, 7_000], [2_000, 1_000], [800_000_000]):
        seen = []
        while not seen:            # report this window's ticks, then run to the next status
            for ns in window_ns:
                harness.lib.hdc_drive_report_tick_time(harness.drive.drive, ns)
            for _ in range(ratio):
                seen += statuses(harness.cycle_frames())
                if seen:
                    break
        windows.append(seen[0].signals["joint_tick_time"])
    assert windows[0] == pytest.approx(41.5)      # the longest of 3.0, 41.5, 7.0 us
    assert windows[1] == pytest.approx(2.0)       # not the 41.5 of the window before
    assert windows[2] == pytest.approx(6553.5)    # 800 ms saturates the 16-bit field
