"""The drive's frames keep their cycle when they land after the next SYNC (issue 15: two
recordings of one task overlay to the sample). python-can's virtual bus hands a frame to its
receivers one after another: the cycle master, woken by TORQUE_CMD(k), can get SYNC(k+1) to
the recorder before TORQUE_CMD(k) itself. Seen on the loopback bench under load: one torque
sample of a run drawn a cycle late in `compare`."""
from __future__ import annotations

import numpy as np

from host.bus_log import decode_messages, on_drive_clock

from .conftest import synthetic_frames

SYNC_ID, TORQUE_ID, STATUS_ID = 0x080, 0x180, 0x300


def _late_answers(messages, cycles):
    """The frames with TORQUE_CMD (and DRIVE_STATUS) of the given cycles moved after the
    next SYNC, as the virtual bus's fan-out can deliver them."""
    out = list(messages)
    for k in cycles:
        syncs = [i for i, m in enumerate(out) if m.arbitration_id == SYNC_ID]
        i = syncs[k]                                   # SYNC(k)
        j = syncs[k + 1]                               # SYNC(k+1)
        answers = [m for m in out[i + 1:j] if m.arbitration_id in (TORQUE_ID, STATUS_ID)]
        rest = [m for m in out[i + 1:j + 1] if m.arbitration_id not in (TORQUE_ID, STATUS_ID)]
        out[i + 1:j + 1] = rest + answers
    return out


def test_a_late_torque_frame_keeps_its_cycle():
    source = synthetic_frames(200).messages
    shuffled = _late_answers(source, (17, 50, 120, 130))       # 50 and 130: task cycles
    assert [m.arbitration_id for m in shuffled] != [m.arbitration_id for m in source]
    want = decode_messages(source, joint_period_s=1e-3)
    got = decode_messages(shuffled, joint_period_s=1e-3)
    for message in ("TORQUE_CMD", "DRIVE_STATUS", "JOINT1_MEAS", "SYNC", "FORCE_MEAS"):
        for name, series in want.signals[message].items():
            other = got.series(message, name)
            np.testing.assert_allclose(np.floor(other.t / 1e-3 + 1e-3),
                                       np.floor(series.t / 1e-3 + 1e-3), err_msg=name)
            np.testing.assert_array_equal(other.y, series.y, err_msg=name)
    assert [(c.t, c.name) for c in got.state_changes] == \
        [(c.t, c.name) for c in want.state_changes]


def test_a_corrupted_cycle_number_does_not_move_the_frame_far():
    source = synthetic_frames(40).messages
    bad = []
    for m in source:
        if m.arbitration_id == TORQUE_ID and m.data[2] == 20:     # TORQUE_CMD(20)
            m = m.__class__(timestamp=m.timestamp, arbitration_id=m.arbitration_id,
                            is_extended_id=False, dlc=m.dlc,
                            data=bytes(m.data[:2]) + bytes([0x10, 0x27]) + bytes(m.data[4:]))
        bad.append(m)                                              # 0x2710 = cycle 10000
    t = [x.timestamp for x in on_drive_clock(bad, 1e-3)]
    assert max(t) < 0.05, "timed where it landed, not 10 s later"
