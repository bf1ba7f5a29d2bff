"""Review: a stale DRIVE_COMMAND got no answer and never acted, DISARM included, so a console
whose numbering fell behind (another one sent more than 16 commands) could not take the arm
out of control. DISARM is fail safe now, like EMERGENCY_STOP: a good CRC is enough; every other
stale command still never acts, and a stale DISARM does not move the numbering."""
import can

from .test_replay import Numbered, _command


def _running(h):
    host = Numbered(h)
    for _ in range(25):
        h.cycle_frames()
    host.send("DRIVE_COMMAND", command=_command(h, "ARM"))
    host.send("DRIVE_COMMAND", command=_command(h, "START"))
    for _ in range(10):
        h.cycle_frames()
    assert h.state == h.lib.HDC_DRIVE_RUNNING
    return host


def test_a_stale_disarm_stops_a_running_drive(harness):
    h, lib, d = harness, harness.lib, harness.drive.drive
    host = _running(h)
    stale = Numbered(h)                    # a console that starts at 1: far behind
    for _ in range(4):                     # the drive's number goes 44 further on
        host.lose("DRIVE_COMMAND", 10)
        host.send("DRIVE_COMMAND", command=_command(h, "START"))   # refused: RUNNING already
    assert h.state == lib.HDC_DRIVE_RUNNING
    last = int(d.rx[lib.HDC_RX_DRIVE_COMMAND].last_request)
    assert last > 40
    stale.send("DRIVE_COMMAND", command=_command(h, "DISARM"))
    assert h.state == lib.HDC_DRIVE_IDLE
    assert int(d.rx[lib.HDC_RX_DRIVE_COMMAND].last_request) == last   # numbering not moved
    t = h.torque(h.cycle_frames())
    assert t.signals["tau1"] == 0 and t.signals["tau2"] == 0


def test_a_stale_arm_or_a_corrupted_disarm_never_acts(harness):
    h, lib = harness, harness.lib
    host = _running(h)
    disarm = host.recorded[-1]
    host.send("DRIVE_COMMAND", command=_command(h, "DISARM"))
    assert h.state == lib.HDC_DRIVE_IDLE
    for _ in range(12):
        h.cycle_frames()
    arm = next(m for m in host.recorded if m.arbitration_id == disarm.arbitration_id
               and m.data[2] == _command(h, "ARM"))
    h.send_raw(arm)                                        # a replayed ARM: stale
    assert h.state == lib.HDC_DRIVE_IDLE
    # a DISARM with a broken CRC does nothing (a running drive keeps running)
    host.send("DRIVE_COMMAND", command=_command(h, "ARM"))
    host.send("DRIVE_COMMAND", command=_command(h, "START"))
    for _ in range(10):
        h.cycle_frames()
    assert h.state == lib.HDC_DRIVE_RUNNING
    msg = h.host.encode("DRIVE_COMMAND", {"command": _command(h, "DISARM"), "sequence": 0})
    data = bytearray(msg.data)
    data[0] ^= 0x5A
    h.send_raw(can.Message(arbitration_id=msg.arbitration_id, data=bytes(data),
                           is_extended_id=False))
    assert h.state == lib.HDC_DRIVE_RUNNING
