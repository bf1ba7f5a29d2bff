"""host.bus_log.on_drive_clock: frames of a paused-world bench re-timed by their cycle."""
from __future__ import annotations

import can

from host.bus_log import on_drive_clock
from protocol.codec import Protocol


def _cycle_frames(proto: Protocol, k: int, wall: float) -> list[can.Message]:
    proto.open_cycle(k % 60000)
    out = [proto.encoder("JOINT1_MEAS")(0.1, 0.0), proto.encoder("SYNC")(k % 60000)]
    for i, msg in enumerate(out):
        msg.timestamp = wall + i * 1e-3
    return out


def test_frames_get_the_time_of_their_cycle_whatever_the_wall_clock_said() -> None:
    proto = Protocol()
    # a descheduled recorder: cycle 2's joint frame stamped long after its SYNC(1)
    walls = {0: 0.0, 1: 0.0001, 2: 0.5, 3: 0.5001}
    messages = [m for k, w in walls.items() for m in _cycle_frames(proto, k, w)]
    t = [m.timestamp for m in on_drive_clock(messages, 0.001, proto)]
    assert t == sorted(t), "the bus order is kept"
    joints = [round(x, 6) for m, x in zip(messages, t) if m.arbitration_id == 0x101]
    assert joints == [0.0, 0.001, 0.002, 0.003]
    assert messages[2].timestamp == 0.0001, "the input frames are not changed"


def test_the_count_s_wrap_is_unwound() -> None:
    proto = Protocol()
    messages = [m for k in (59998, 59999, 60000, 60001) for m in _cycle_frames(proto, k, 0.0)]
    t = [m.timestamp for m in on_drive_clock(messages, 0.001, proto)]
    syncs = [round(x, 4) for m, x in zip(messages, t) if m.arbitration_id == 0x080]
    assert syncs == [59.998, 59.999, 60.0, 60.001]
