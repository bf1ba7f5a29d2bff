"""Review: START does not require the TASK_SETPOINT (or SYNC) state machine to be VALID."""
import can
from functools import partial

from .requests import command, cycle

_cycle = partial(cycle, setpoint=True)   # a host that sends its set-points


def _corrupt(h, name, **s):
    msg = h.host.encode(name, s)
    data = bytearray(msg.data); data[0] ^= 0xFF
    h.send_raw(can.Message(arbitration_id=msg.arbitration_id, data=bytes(data), is_extended_id=False))


def test_start_with_invalid_setpoint_stream(harness):
    h = harness; lib = h.lib; d = h.drive.drive
    for _ in range(29):
        _cycle(h)
    # the set-point link corrupts 2 of the last 3 frames: INVALID
    _corrupt(h, "TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    _corrupt(h, "TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    h.send("TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    print("setpoint sm", int(d.sm[lib.HDC_RX_SETPOINT].state))
    command(h, "ARM"); command(h, "START")
    states = []
    for _ in range(12):
        r = _cycle(h, setpoint=False)
        states.append((h.state, [m.signals["tau1"] for m in r if m.name == "TORQUE_CMD"][0]))
    print(states)
    assert all(s != lib.HDC_DRIVE_RUNNING for s, _ in states)


def _refusal(h):
    from .requests import param
    pid = int(h.lib.HDC_PARAM_COMMAND_REFUSAL)
    return int(param(h, "READ", pid)["value"])


def test_start_refusal_names_the_setpoint_stream(harness):
    h = harness; lib = h.lib
    for _ in range(29):
        _cycle(h)
    for _ in range(2):                               # 2 of the last 5 set-points corrupted
        _corrupt(h, "TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    assert int(h.drive.drive.sm[lib.HDC_RX_SETPOINT].state) == lib.HDC_E2E_SM_INVALID
    command(h, "ARM")                                # (an ARMED drive would fault on it)
    assert h.state == lib.HDC_DRIVE_ARMED and _refusal(h) == lib.HDC_REFUSAL_NONE
    command(h, "START")
    assert not h.drive.drive.start_requested
    assert _refusal(h) == lib.HDC_REFUSAL_SETPOINT
    command(h, "START")                              # START from IDLE: the state
    command(h, "DISARM")
    command(h, "START")
    assert _refusal(h) == lib.HDC_REFUSAL_STATE


def test_arm_refused_while_the_sync_stream_is_invalid(harness):
    h = harness; lib = h.lib; d = h.drive.drive
    for _ in range(29):
        _cycle(h)
    for _ in range(4):                               # 4 corrupted SYNCs in 10: INVALID
        _corrupt(h, "SYNC", cycle=h.cycle % 60000)
        _cycle(h)
    assert int(d.sm[lib.HDC_RX_SYNC].state) == lib.HDC_E2E_SM_INVALID
    assert int(d.sm[lib.HDC_RX_JOINT1].state) == lib.HDC_E2E_SM_VALID
    command(h, "ARM")
    assert h.state == lib.HDC_DRIVE_IDLE
    assert _refusal(h) == lib.HDC_REFUSAL_SYNC
    for _ in range(10):                              # the link is good again: VALID
        _cycle(h)
    command(h, "ARM")
    assert h.state == lib.HDC_DRIVE_ARMED and _refusal(h) == lib.HDC_REFUSAL_NONE
