"""The DBC itself: the frame set, E2E attributes, cycle times, nodes, comments and ranges."""
from __future__ import annotations

import pytest

from protocol.codec import E2E_SIGNALS, e2e_config

EXPECTED = {  # name: (ID, DLC, period ms or None, sender)
    "EMERGENCY_STOP": (0x001, 3, None, "HOST"),
    "DRIVE_COMMAND": (0x020, 5, None, "HOST"),
    "SYNC": (0x080, 4, 1, "PLANT"),
    "JOINT1_MEAS": (0x101, 8, 1, "PLANT"),
    "JOINT2_MEAS": (0x102, 8, 1, "PLANT"),
    "TORQUE_CMD": (0x180, 8, 1, "DRIVE"),
    "FORCE_MEAS": (0x200, 8, 10, "PLANT"),
    "TASK_SETPOINT": (0x210, 8, 10, "HOST"),
    "DRIVE_STATUS": (0x300, 8, 10, "DRIVE"),
    "PARAM_RESPONSE": (0x580, 8, None, "DRIVE"),
    "PARAM_REQUEST": (0x600, 8, None, "HOST"),
    "TRACE_DATA": (0x5C0, 8, None, "DRIVE"),
    "TRACE_STATUS": (0x5C1, 8, None, "DRIVE"),
    "TRACE_CONFIG": (0x640, 8, None, "HOST"),
    "TRACE_TRIGGER": (0x641, 8, None, "HOST"),
    "TRACE_READ": (0x642, 7, None, "HOST"),
}


def test_frame_set(db) -> None:
    got = {m.name: (m.frame_id, m.length, m.cycle_time, m.senders[0]) for m in db.messages}
    assert got == EXPECTED
    assert {n.name for n in db.nodes} == {"HOST", "DRIVE", "PLANT"}
    assert db.buses[0].baudrate == 1_000_000
    assert all(not m.is_extended_frame and not m.is_fd for m in db.messages)


def test_every_cyclic_message_has_a_cycle_time(db) -> None:
    for m in db.messages:
        if m.send_type == "Cyclic":
            assert m.cycle_time, m.name
        else:
            assert m.send_type == "Event" and m.cycle_time is None, m.name


def test_every_message_is_e2e_protected_with_distinct_data_ids(db) -> None:
    seen: dict[int, str] = {}
    for m in db.messages:
        cfg = e2e_config(m)
        assert len(cfg.data_ids) == 16 and cfg.length == m.length
        for counter, data_id in enumerate(cfg.data_ids):
            # A data ID used twice would let a frame of one message pass as another's.
            assert data_id not in seen, f"{m.name}[{counter}] reuses {seen[data_id]}'s ID"
            seen[data_id] = f"{m.name}[{counter}]"
        layout = {s.name: (s.start, s.length, s.is_signed) for s in m.signals}
        assert layout["crc"] == (0, 8, False) and layout["counter"] == (8, 4, False)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_signals_documented_and_ranges_fit_the_raw_field(db, name: str) -> None:
    m = db.get_message_by_name(name)
    assert m.comment and m.receivers
    used = 0
    for s in m.signals:
        assert s.comment, f"{name}.{s.name} has no comment"
        assert s.byte_order == "little_endian"
        if s.name in E2E_SIGNALS:
            continue
        if s.is_float:
            assert s.length == 32 and s.maximum <= 3.4028234e38
        else:
            lo = -(1 << (s.length - 1)) if s.is_signed else 0
            hi = (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1
            # The DBC range must be representable, or the encoder would let values wrap.
            assert s.minimum >= lo * s.scale + s.offset - 1e-9, s.name
            assert s.maximum <= hi * s.scale + s.offset + 1e-9, s.name
        used |= ((1 << s.length) - 1) << s.start
    assert used < (1 << (8 * m.length))


def test_scales_and_units(db) -> None:
    def sig(msg: str, name: str):
        return db.get_message_by_name(msg).get_signal_by_name(name)

    for joint in ("JOINT1_MEAS", "JOINT2_MEAS"):
        assert (sig(joint, "position").scale, sig(joint, "position").unit) == (1e-6, "rad")
        assert (sig(joint, "velocity").scale, sig(joint, "velocity").unit) == (1e-5, "rad/s")
        assert sig(joint, "position").length == 24 and sig(joint, "position").is_signed
    assert (sig("TORQUE_CMD", "tau1").scale, sig("TORQUE_CMD", "tau1").unit) == (0.02, "N m")
    assert (sig("FORCE_MEAS", "fx").scale, sig("FORCE_MEAS", "fx").length) == (1e-4, 24)
    assert (sig("TASK_SETPOINT", "f_d").scale, sig("TASK_SETPOINT", "v_d").scale) == (0.01, 1e-4)
    assert sig("DRIVE_STATUS", "joint_tick_time").scale == 0.1
    assert sig("PARAM_REQUEST", "value").is_float and sig("PARAM_RESPONSE", "value").is_float


def test_the_drives_wire_limits_are_the_dbcs(db) -> None:
    """drive_limits.h restates two facts of the DBC that bound parameters: the SYNC.cycle wrap
    (joint_ratio must divide it) and the TORQUE_CMD range (no tau_max may exceed it)."""
    import drivecore
    lib = drivecore.load("f32").lib
    cycle = db.get_message_by_name("SYNC").get_signal_by_name("cycle")
    assert lib.HDC_SYNC_CYCLE_MODULUS == cycle.maximum + 1
    for name in ("tau1", "tau2"):
        tau = db.get_message_by_name("TORQUE_CMD").get_signal_by_name(name)
        assert lib.HDC_TORQUE_WIRE_LIMIT_NM <= min(-tau.minimum, tau.maximum)
        assert lib.HDC_TORQUE_WIRE_LIMIT_NM + 1 > min(-tau.minimum, tau.maximum)
