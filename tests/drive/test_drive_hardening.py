"""Bus inputs and timing corners of the drive that a review found: each test is the input that
broke it, and the safe behaviour it must have now."""
from __future__ import annotations

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config
from hil.scenario import load_scenario
from protocol.codec import Protocol

from .requests import request
from .stored_set import stored_set as _stored_set


def _param(harness, op: str, param_id: int = 0, value: float = 0.0):
    ops = {"READ": 0, "WRITE": 1, "SAVE": 2, "RESTORE_DEFAULTS": 3}
    replies = request(harness, "PARAM_REQUEST", op=ops[op], param_id=param_id, value=value)
    (r,) = [m for m in replies if m.name == "PARAM_RESPONSE"]
    return r


def test_a_lowered_tau_max_bounds_the_held_torque_too(harness):
    """Live tau_max write while running, then lost joint frames: the bridged torque must obey
    the new limit, not repeat one clamped against the old."""
    lib = harness.lib
    harness.run_until_running()
    for _ in range(25):                                      # a 50 N force error: big torques
        t = harness.torque(harness.cycle_frames(f_d=60.0, v_d=0.5))
    assert min(abs(t.signals["tau1"]), abs(t.signals["tau2"])) > 50.0
    for pid in (lib.HDC_PARAM_TAU_MAX1, lib.HDC_PARAM_TAU_MAX2):
        assert _param(harness, "WRITE", pid, 1.0).signals["status"] == 0   # OK, live
    limit = int(harness.drive.drive.limits.meas_hold_max)
    for _ in range(limit):                                   # joint 2's frame lost: held
        t = harness.torque(harness.cycle_frames(joints=(0,)))
        assert t.signals["drive_state"] == lib.HDC_DRIVE_RUNNING
        assert abs(t.signals["tau1"]) <= 1.0 + 0.02 and abs(t.signals["tau2"]) <= 1.0 + 0.02


def _running_phase(harness) -> tuple[int, int]:
    """(controller joint ticks, drive cycle) mod the ratio, for the NEXT joint tick: equal
    when the controller's task ticks fall on the bus's task cycles."""
    d = harness.drive.drive
    ratio = int(d.cfg.joint_ratio)
    return int(d.ctl.joint_ticks) % ratio, (int(d.cycle) + 1) % ratio


def test_lost_syncs_keep_the_task_tick_on_the_bus_grid(harness):
    harness.run_until_running()
    for _ in range(3):
        harness.cycle_frames()
    ticks, cycle = _running_phase(harness)
    assert ticks == cycle
    harness.cycle += 2                                       # two SYNCs never arrive
    t = harness.torque(harness.cycle_frames())
    assert t.signals["drive_state"] == harness.lib.HDC_DRIVE_RUNNING
    ticks, cycle = _running_phase(harness)
    assert ticks == cycle, "a lost SYNC shifted the controller's task tick off the grid"
    assert int(harness.drive.drive.deadline_misses) == 2


def test_more_lost_syncs_than_can_be_bridged_fault_to_zero(harness):
    harness.run_until_running()
    harness.cycle += int(harness.drive.drive.limits.meas_hold_max) + 1
    t = harness.torque(harness.cycle_frames())
    assert t.signals["drive_state"] == harness.lib.HDC_DRIVE_FAULT
    assert t.signals["tau1"] == 0.0 and t.signals["tau2"] == 0.0
    assert harness.drive.drive.fault_bits & harness.lib.HDC_FAULT_SYNC_LOST


def test_a_repeated_sync_cycle_is_not_a_new_period(harness):
    harness.run_until_running()
    harness.cycle_frames()
    ticks = int(harness.drive.drive.ctl.joint_ticks)
    rejects = int(harness.drive.drive.value_rejects)
    replies = harness.send("SYNC", cycle=(harness.cycle - 1) % 60000)   # fresh E2E, same cycle
    assert not [r for r in replies if r.name == "TORQUE_CMD"]
    assert int(harness.drive.drive.ctl.joint_ticks) == ticks
    assert int(harness.drive.drive.value_rejects) == rejects + 1


def test_a_huge_value_for_an_integer_parameter_is_out_of_range(harness):
    """1e20 used to reach an int32 conversion (undefined behaviour) before the range check."""
    r = _param(harness, "WRITE", harness.lib.HDC_PARAM_MEAS_HOLD_MAX, 1e20)
    assert r.signals["status"] == 3                           # OUT_OF_RANGE
    assert int(harness.drive.drive.limits.meas_hold_max) == 3  # untouched


def test_a_trace_read_while_capturing_says_busy(harness):
    # TRACE_CONFIG and TRACE_TRIGGER each take the grant of a fresh TRACE_READ PREPARE (3)
    harness.send("TRACE_READ", op=3, start=0, count=1, sequence=0)
    harness.send("TRACE_CONFIG", channels=1, signal1=0, signal2=0, signal3=0, signal4=0,
                 decimation=1)
    harness.send("TRACE_READ", op=3, start=0, count=1, sequence=0)
    harness.send("TRACE_TRIGGER", mode=1, source=0, pretrigger=0, level=1e9)  # never fires
    replies = harness.send("TRACE_READ", op=1, start=0, count=1, sequence=0)
    (st,) = [r for r in replies if r.name == "TRACE_STATUS"]
    assert st.signals["result"] == 2                          # BUSY, not NO_DATA


def _fresh_drive(fw: drivecore.Firmware):
    cfg = firmware_config(fw, load_scenario(), RunVariant("deadbeat"))
    drive = fw.ffi.new("hdc_drive *")
    limits = fw.ffi.new("hdc_drive_limits *")
    fw.lib.hdc_drive_default_limits(cfg, limits)
    return drive, cfg, limits


def test_port_limits_outside_the_table_are_refused():
    """A port cannot bypass the table: meas_hold_max 0xFFFF would disable loss detection."""
    fw = drivecore.load("f32")
    drive, cfg, limits = _fresh_drive(fw)
    limits.meas_hold_max = 0xFFFF
    assert fw.lib.hdc_drive_init(drive, cfg, limits) == fw.lib.HDC_E_MEAS_HOLD_MAX
    limits.meas_hold_max = 10                                  # the table's maximum
    assert fw.lib.hdc_drive_init(drive, cfg, limits) == fw.lib.HDC_OK


def _ram_store(fw: drivecore.Firmware):
    rf = fw.ffi.new("hdc_ram_flash *")
    flash = fw.ffi.new("hdc_flash *")
    assert fw.lib.hdc_ram_flash_init(rf, flash, 2048, 2, 8)
    return rf, flash


def test_an_emergency_stop_while_booting_still_loads_the_store_and_stays_latched():
    fw = drivecore.load("f32")
    ffi, lib = fw.ffi, fw.lib
    rf, flash = _ram_store(fw)
    payload = _stored_set(fw, 123.0)
    assert lib.hdc_store_save(flash, payload, len(payload)) == lib.HDC_STORE_OK
    drive, cfg, limits = _fresh_drive(fw)
    assert lib.hdc_drive_init(drive, cfg, limits) == lib.HDC_OK
    msg = Protocol().encode("EMERGENCY_STOP", {"reason": 1})
    estop = ffi.new("hdc_can_frame *")
    estop.id, estop.dlc = msg.arbitration_id, msg.dlc
    for i, b in enumerate(msg.data):
        estop.data[i] = b
    lib.hdc_drive_receive(drive, estop)                       # heard while BOOT
    assert drive.state == lib.HDC_DRIVE_ESTOP
    lib.hdc_drive_boot(drive, flash)
    assert drive.state == lib.HDC_DRIVE_ESTOP                 # still latched
    assert drive.store == flash and drive.cfg.sliding.tau_max[0] == 123.0


def test_a_stored_set_with_trailing_bytes_is_not_loaded():
    fw = drivecore.load("f32")
    ffi, lib = fw.ffi, fw.lib
    payload = _stored_set(fw, 200.0) + b"\x00"
    cfg = ffi.new("hdc_config *")
    limits = ffi.new("hdc_drive_limits *")
    lib.hdc_params_defaults(cfg, limits)
    before = cfg.sliding.tau_max[0]
    r = lib.hdc_params_deserialise(payload, len(payload), cfg, limits, ffi.NULL, ffi.NULL)
    assert r == lib.HDC_PARAM_E_VALUE and cfg.sliding.tau_max[0] == before


def test_save_reports_the_sequence_the_medium_holds(harness):
    """A store whose newest copy could not be loaded at boot (here: a set from a bigger table,
    too long for this drive) still numbers the next save after it; the drive says so."""
    fw = harness.drive.fw
    lib = fw.lib
    rf, flash = _ram_store(fw)
    big = b"\x00" * (lib.HDC_PARAMS_STORED_BYTES + 64)
    for _ in range(5):                                        # sequence 5 on the medium
        assert lib.hdc_store_save(flash, big, len(big)) == lib.HDC_STORE_OK
    drive = harness.drive
    drive.drive.state = lib.HDC_DRIVE_BOOT
    drive.store = flash
    lib.hdc_drive_boot(drive.drive, flash)
    r = _param(harness, "SAVE")
    assert r.signals["status"] == 0 and r.signals["value"] == 6.0
    assert _param(harness, "READ", lib.HDC_PARAM_STORE_SEQUENCE).signals["value"] == 6.0
