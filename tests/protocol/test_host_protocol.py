"""protocol/codec.py: encoding with E2E, receiver checks and counts, value validation."""
from __future__ import annotations

import math
import struct

import can
import pytest
from cantools.autosar.end_to_end import apply_profile2_crc, check_profile2_crc

from protocol.codec import E2EStatus, EncodeError, FrameRejected, Protocol, UnknownFrame, \
    e2e_config

TORQUE = {"drive_state": 2, "cycle": 7, "tau1": 1.5, "tau2": -0.2}


def test_encode_applies_counter_and_cantools_crc(proto: Protocol, db) -> None:
    cfg = e2e_config(db.get_message_by_name("TORQUE_CMD"))
    for i in range(20):
        msg = proto.encode("TORQUE_CMD", TORQUE)
        assert isinstance(msg, can.Message) and not msg.is_extended_id
        assert (msg.arbitration_id, msg.dlc, len(msg.data)) == (0x180, 8, 8)
        assert msg.data[1] & 0x0F == i % 16 and msg.data[1] >> 4 == 2
        assert check_profile2_crc(bytes(msg.data), cfg.data_ids[i % 16]) is True


def test_round_trip_every_message(proto: Protocol, db) -> None:
    for m in db.messages:
        given = proto.encoder(m.name).signal_names      # a cycle-bound frame's cycle: the clock's
        values = {s.name: (s.minimum + s.maximum) / 2 if s.scale != 1 or s.is_float
                  else int(s.maximum) for s in m.signals if s.name in given}
        proto.open_cycle(1234)
        receiver = Protocol()
        receiver.open_cycle(1234)
        rx = receiver.decode(proto.encode(m.name, values))
        assert rx.name == m.name and rx.status == E2EStatus.INITIAL
        if e2e_config(m).cycle_stamp_byte:
            assert rx.signals["cycle"] == 1234
        for name, value in values.items():
            s = m.get_signal_by_name(name)
            tol = 1e-6 * abs(value) if s.is_float else s.scale / 2 + 1e-12
            assert rx.signals[name] == pytest.approx(value, abs=tol), name


def test_choice_names_are_accepted(proto: Protocol) -> None:
    rx = Protocol().decode(proto.encode("DRIVE_COMMAND", {"command": "START", "sequence": 0}))
    assert rx.signals["command"] == 2
    with pytest.raises(EncodeError, match="'GO' is not one of"):
        proto.encode("DRIVE_COMMAND", {"command": "GO", "sequence": 0})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_encoder_refuses_non_finite_values(proto: Protocol, bad: float) -> None:
    with pytest.raises(EncodeError, match=r"'tau1' of TORQUE_CMD .*finite.*\[-655\.36, 655\.34\] N m"):
        proto.encode("TORQUE_CMD", {**TORQUE, "tau1": bad})
    with pytest.raises(EncodeError, match="'value' of PARAM_REQUEST"):
        proto.encode("PARAM_REQUEST", {"op": 1, "param_id": 3, "sequence": 0, "value": bad})
    assert proto.sender("TORQUE_CMD").counter == 0  # nothing was sent


def test_encoder_refuses_out_of_range_and_bad_values(proto: Protocol) -> None:
    with pytest.raises(EncodeError, match=r"'tau2' of TORQUE_CMD = 700 is outside \[-655\.36, "
                                          r"655\.34\] N m"):
        proto.encode("TORQUE_CMD", {**TORQUE, "tau2": 700.0})
    with pytest.raises(EncodeError, match=r"'position' of JOINT1_MEAS = -9 is outside"):
        proto.encode("JOINT1_MEAS", {"position": -9.0, "velocity": 0.0})
    with pytest.raises(EncodeError, match="'cycle' .* must be an integer"):
        proto.encode("TORQUE_CMD", {**TORQUE, "cycle": 1.5})
    with pytest.raises(EncodeError, match="expected a number"):
        proto.encode("TORQUE_CMD", {**TORQUE, "tau1": "1.0"})
    with pytest.raises(EncodeError, match=r"missing signals \['tau2'\], unknown signals \['crc'\]"):
        proto.encode("TORQUE_CMD", {"drive_state": 2, "cycle": 7, "tau1": 1.0, "crc": 0})
    with pytest.raises(UnknownFrame, match="no message 'TORQUE'"):
        proto.encode("TORQUE", TORQUE)


def protected_param_response(value_bits: bytes, counter: int, db) -> can.Message:
    cfg = e2e_config(db.get_message_by_name("PARAM_RESPONSE"))
    raw = bytes([0, counter, 5, 0]) + value_bits
    return can.Message(arbitration_id=0x580, is_extended_id=False,
                       data=bytes(apply_profile2_crc(raw, cfg.data_ids[counter])))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_decoder_rejects_non_finite_floats(proto: Protocol, db, bad: float) -> None:
    good = protected_param_response(struct.pack("<f", 2.5), 0, db)
    assert proto.decode(good).signals["value"] == 2.5
    with pytest.raises(FrameRejected, match=r"PARAM_RESPONSE .*'value' is (nan|inf|-inf)") as e:
        proto.decode(protected_param_response(struct.pack("<f", bad), 1, db))
    assert e.value.status is None and proto.non_finite_count["PARAM_RESPONSE"] == 1


def test_receiver_detects_and_counts_failures(proto: Protocol) -> None:
    """The plain profile-2 counter check (TORQUE_CMD; the cycle-bound streams have their own,
    tests/protocol/test_e2e_cycle.py)."""
    sender = Protocol()
    f = [sender.encode("TORQUE_CMD", {**TORQUE, "tau1": 0.1 * k}) for k in range(10)]
    corrupted = can.Message(arbitration_id=0x180, is_extended_id=False,
                            data=bytes(f[1].data[:4]) + bytes([f[1].data[4] ^ 1]) + bytes(f[1].data[5:]))
    short = can.Message(arbitration_id=0x180, is_extended_id=False, data=bytes(f[2].data[:7]))
    steps = [(f[0], E2EStatus.INITIAL), (corrupted, E2EStatus.WRONG_CRC), (f[1], E2EStatus.OK),
             (f[1], E2EStatus.REPEATED), (short, E2EStatus.BAD_LENGTH),
             (f[3], E2EStatus.OK_SOME_LOST), (f[8], E2EStatus.WRONG_SEQUENCE),
             (f[9], E2EStatus.OK)]
    for msg, status in steps:
        if status.usable:
            assert proto.decode(msg).status == status
        else:
            with pytest.raises(FrameRejected, match=status.name) as e:
                proto.decode(msg)
            assert e.value.status == status and e.value.name == "TORQUE_CMD"
    rx = proto.receiver("TORQUE_CMD")
    assert rx.error_count == 4 and rx.lost_count == 1
    assert rx.status_count == {s: n for s, n in [
        (E2EStatus.INITIAL, 1), (E2EStatus.WRONG_CRC, 1), (E2EStatus.OK, 2),
        (E2EStatus.REPEATED, 1), (E2EStatus.BAD_LENGTH, 1), (E2EStatus.OK_SOME_LOST, 1),
        (E2EStatus.WRONG_SEQUENCE, 1)]}
    assert proto.receiver("DRIVE_STATUS").status_count == {}  # one state per message


def test_frames_outside_the_protocol(proto: Protocol) -> None:
    with pytest.raises(UnknownFrame, match="0x7FF is not in hdc.dbc"):
        proto.decode(can.Message(arbitration_id=0x7FF, is_extended_id=False, data=bytes(8)))
    with pytest.raises(UnknownFrame, match="11-bit"):
        proto.decode(can.Message(arbitration_id=0x180, is_extended_id=True, data=bytes(8)))
