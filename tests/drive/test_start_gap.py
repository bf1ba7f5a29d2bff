"""Review: a START past its start_timeout still acts when the expiry was reached through a
SYNC gap (on_sync adds the lost periods to start_age, run_cycle tests the start condition first)."""
from .requests import command, cycle as _cycle, lose_syncs, param, ride_out_sync_gaps
from protocol.parameter_table import load_parameters


def test_start_after_gap(harness):
    h = harness
    lib = h.lib
    pid = next(p.id for p in load_parameters() if p.name == "start_timeout")
    assert int(param(h, "WRITE", pid, 200)["status"]) == 0
    ride_out_sync_gaps(h, 1000)
    for _ in range(25):
        _cycle(h)
    command(h, "ARM")
    command(h, "START")
    assert h.state == lib.HDC_DRIVE_ARMED
    # 500 SYNCs lost (0.5 s; the port times out on each): start_age >= timeout
    lose_syncs(h, 500 - (h.cycle + 500) % 10)   # land on a task cycle
    replies = _cycle(h, setpoint=True)
    print("start_age", h.drive.drive.start_age, "timeout", h.drive.drive.limits.start_timeout,
          "state", h.state)
    assert h.state != lib.HDC_DRIVE_RUNNING, "expired START acted"
    _expired(h, replies)


def test_start_after_gap_setpoint_from_before(harness):
    h = harness
    lib = h.lib
    pid = next(p.id for p in load_parameters() if p.name == "start_timeout")
    assert int(param(h, "WRITE", pid, 200)["status"]) == 0
    ride_out_sync_gaps(h, 1000)
    for _ in range(25):
        _cycle(h, setpoint=False)
    command(h, "ARM")
    command(h, "START")
    h.send("TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)   # set-point, then a 0.9 s gap
    lose_syncs(h, 900 - (h.cycle + 900) % 10)
    replies = _cycle(h, setpoint=False)          # no new set-point in this task cycle
    d = h.drive.drive
    print("start_age", d.start_age, "timeout", d.limits.start_timeout, "setpoint_age",
          d.setpoint_age, "state", h.state)
    assert h.state != lib.HDC_DRIVE_RUNNING, "expired START acted on a set-point from before the gap"
    _expired(h, replies)
    assert d.setpoint_age >= 900 - 10, "the gap did not age the set-point"


def test_setpoint_from_before_gap_does_not_start(harness):
    """A START still in time, but the only set-point is from before a gap longer than
    setpoint_max_age: no start on it."""
    h = harness
    lib = h.lib
    pid = next(p.id for p in load_parameters() if p.name == "start_timeout")
    assert int(param(h, "WRITE", pid, 60000)["status"]) == 0
    ride_out_sync_gaps(h, 1000)
    for _ in range(25):
        _cycle(h, setpoint=False)
    command(h, "ARM")
    command(h, "START")
    h.send("TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    lose_syncs(h, 500 - (h.cycle + 500) % 10)   # longer than setpoint_max_age (50)
    for _ in range(11):
        _cycle(h, setpoint=False)
        assert h.state == lib.HDC_DRIVE_ARMED, "started on a set-point from before the gap"


def _expired(h, replies):
    lib = h.lib
    d = h.drive.drive
    assert h.state == lib.HDC_DRIVE_FAULT
    assert int(d.fault_bits) & int(lib.HDC_FAULT_START_EXPIRED)
    t = h.torque(replies)
    assert t.signals["tau1"] == 0 and t.signals["tau2"] == 0
