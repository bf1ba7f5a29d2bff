"""The generated codec (protocol.frame_layout, protocol.codec) against cantools, the reference:
identical bytes for the same values, identical values (bit for bit) for the same bytes, the
table CRC equal to cantools.autosar.end_to_end.compute_profile2_crc -- for every message of
hdc.dbc and of a second DBC with what hdc.dbc does not use today (big-endian signals, offsets,
integer scales, exact rounding ties, unaligned floats)."""
from __future__ import annotations

import math
import random
import struct

import can
import cantools
import pytest
from cantools.autosar.end_to_end import apply_profile2_crc, compute_profile2_crc
from cantools.database.can import Database

from protocol.codec import (DriveState, E2EStatus, EncodeError, FrameRejected, Protocol,
                            ProtocolError, RUNNING, SYNC_MODULUS, UnknownFrame, e2e_config)
from protocol.dbc import E2E_SIGNALS, choices, load_database
from protocol.e2e import E2ESender, cycle_fold
from protocol.e2e import compute_profile2_crc as table_crc

FRAMES_PER_MESSAGE = 400

_E2E_HEADER = """VERSION ""
NS_ :
BS_:
BU_: A B
"""
_E2E_ATTRIBUTES = """BA_DEF_ BO_  "E2E_Profile" STRING ;
BA_DEF_ BO_  "E2E_DataIDList" STRING ;
BA_DEF_ BO_  "E2E_MaxDeltaCounter" INT 1 15;
BA_DEF_DEF_  "E2E_Profile" "";
BA_DEF_DEF_  "E2E_DataIDList" "";
BA_DEF_DEF_  "E2E_MaxDeltaCounter" 1;
"""


def _e2e(frame_id: int, base: int) -> str:
    ids = ",".join(f"0x{base + k:02X}" for k in range(16))
    return (f'BA_ "E2E_Profile" BO_ {frame_id} "P02";\n'
            f'BA_ "E2E_DataIDList" BO_ {frame_id} "{ids}";\n'
            f'BA_ "E2E_MaxDeltaCounter" BO_ {frame_id} 3;\n')


# What hdc.dbc does not use (yet): Motorola byte order, offsets, integer scales, scales with
# exact binary ties (0.5, 0.25), floats off byte boundaries and big-endian, a choice table on a
# scaled signal, a signal of one value.
OTHER_DBC = _E2E_HEADER + """
BO_ 16 MIXED: 8 A
 SG_ crc : 0|8@1+ (1,0) [0|255] "" B
 SG_ counter : 8|4@1+ (1,0) [0|15] "" B
 SG_ half : 12|8@1- (0.5,0) [-64|63.5] "" B
 SG_ temp : 20|10@1+ (0.1,-40) [-40|62.3] "degC" B
 SG_ big_u : 39|12@0+ (1,0) [0|4095] "" B
 SG_ big_s : 43|12@0- (0.25,1.5) [-510.5|513.25] "" B
 SG_ steps : 56|8@1+ (2,10) [10|520] "" B

BO_ 17 FLOATS: 8 A
 SG_ crc : 0|8@1+ (1,0) [0|255] "" B
 SG_ counter : 8|4@1+ (1,0) [0|15] "" B
 SG_ mode : 12|2@1+ (1,0) [0|3] "" B
 SG_ odd_float : 14|32@1- (1,0) [-1E+030|1E+030] "" B
 SG_ lone : 46|1@1+ (1,0) [0|1] "" B

BO_ 18 BIG_FLOAT: 8 A
 SG_ crc : 0|8@1+ (1,0) [0|255] "" B
 SG_ counter : 8|4@1+ (1,0) [0|15] "" B
 SG_ level : 23|32@0- (1,0) [-3.4E+038|3.4E+038] "" B
 SG_ gain : 55|8@0+ (0.5,-10) [-10|117.5] "" B

BO_ 19 HEADER_ONLY: 2 A
 SG_ crc : 0|8@1+ (1,0) [0|255] "" B
 SG_ counter : 8|4@1+ (1,0) [0|15] "" B

""" + _E2E_ATTRIBUTES + _e2e(16, 0x10) + _e2e(17, 0x20) + _e2e(18, 0x30) + _e2e(19, 0x40) + """
VAL_ 16 half 0 "ZERO" 1 "HALF" ;
VAL_ 17 mode 0 "OFF" 1 "ON" 2 "AUTO" ;
SIG_VALTYPE_ 17 odd_float : 1;
SIG_VALTYPE_ 18 level : 1;
"""


def other_database() -> Database:
    db = cantools.database.load_string(OTHER_DBC, database_format="dbc")
    assert isinstance(db, Database)
    return db


DATABASES = {"hdc.dbc": load_database, "other": other_database}


def payload_signals(message) -> list:
    """What a caller gives: not crc and counter, nor the cycle a cycle-bound frame carries."""
    stamped = e2e_config(message).cycle_stamp_byte
    return [s for s in message.signals
            if s.name not in E2E_SIGNALS and not (stamped and s.name == "cycle")]


def frame_cycle(message, i: int) -> int:
    """The joint cycle of frame i (cycle-bound frames: from 59800, across the count's wrap)."""
    return (59800 + i) % 60000 if e2e_config(message).cycle_bound else i


def random_value(signal, rng: random.Random) -> object:
    """Extremes, values needing rounding (near and on half an LSB), ints given as floats and
    choice names, besides plain random values."""
    lo, hi = signal.minimum, signal.maximum
    kind = rng.randrange(8)
    if kind == 0:
        return lo
    if kind == 1:
        return hi
    if signal.is_float:
        return rng.choice([rng.uniform(lo, hi), rng.uniform(-1e3, 1e3), 0.0, -0.0,
                           rng.uniform(-1.0, 1.0) * 10.0 ** rng.randint(-40, 30)])
    if signal.scale == 1 and signal.offset == 0:
        if kind == 2 and signal.choices:
            return str(rng.choice(list(signal.choices.values())))
        value = rng.randint(int(lo), int(hi))
        return float(value) if kind == 3 else value
    if kind in (2, 3):  # on (or next to) a rounding tie: (k + 1/2) LSB
        k = rng.randint(0, round((hi - lo) / signal.scale) - 1)
        value = lo + (k + 0.5) * signal.scale
        return min(max(value, lo), hi)
    if kind == 4 and signal.choices:
        return str(rng.choice(list(signal.choices.values())))
    return rng.uniform(lo, hi)


def cantools_frame(message, values: dict[str, object], counter: int,
                   cycle: int | None = None) -> bytes:
    """cantools' frame; a cycle-bound one of joint cycle `cycle` (its counter, its cycle where
    it carries one, the data ID XOR the cycle's fold)."""
    cfg = e2e_config(message)
    data_id = cfg.data_ids[counter]
    if cfg.cycle_bound:
        assert cycle is not None
        counter, data_id = cycle % 16, cfg.data_ids[cycle % 16] ^ cycle_fold(cycle)
        if cfg.cycle_stamp_byte:
            values = {**values, "cycle": cycle}
    raw = message.encode({**values, "crc": 0, "counter": counter}, strict=True)
    protected = apply_profile2_crc(raw, data_id)
    assert protected is not None
    return bytes(protected)


def same_number(a: object, b: object) -> bool:
    """Equal type and, for floats, equal bits (so 0.0 != -0.0 and rounding shows)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return struct.pack("<d", a) == struct.pack("<d", b)  # type: ignore[arg-type]
    return a == b


@pytest.mark.parametrize("which", DATABASES)
def test_encoded_bytes_equal_cantools(which: str) -> None:
    db = DATABASES[which]()
    by_mapping, by_position = Protocol(db), Protocol(db)
    for message in db.messages:
        rng = random.Random(f"encode {which} {message.name}")
        encoder = by_position.encoder(message.name)
        signals = payload_signals(message)
        assert encoder.signal_names == tuple(s.name for s in signals)
        for i in range(FRAMES_PER_MESSAGE):
            values = {s.name: random_value(s, rng) for s in signals}
            expected = cantools_frame(message, values, i % 16, frame_cycle(message, i))
            by_mapping.open_cycle(frame_cycle(message, i))
            by_position.open_cycle(frame_cycle(message, i))
            msg = by_mapping.encode(message.name, values)
            assert bytes(msg.data) == expected, (message.name, values)
            assert (msg.arbitration_id, msg.dlc, msg.is_extended_id, msg.is_remote_frame,
                    msg.is_error_frame, msg.is_fd, msg.channel, msg.timestamp) == \
                (message.frame_id, message.length, False, False, False, False, None, 0.0)
            assert isinstance(msg.data, bytearray)
            assert bytes(encoder(*values.values()).data) == expected, (message.name, values)


def random_payload(message, rng: random.Random, counter: int, cycle: int = 0) -> bytes:
    """Random bytes with the counter and a valid CRC; float signals often NaN or inf. A
    cycle-bound frame is of joint cycle `cycle` (its counter, carried cycle, CRC fold)."""
    cfg = e2e_config(message)
    word = rng.getrandbits(8 * message.length)
    data = bytearray(word.to_bytes(message.length, "little"))
    data_id = cfg.data_ids[counter]
    if cfg.cycle_bound:
        counter, data_id = cycle % 16, cfg.data_ids[cycle % 16] ^ cycle_fold(cycle)
        if cfg.cycle_stamp_byte:
            data[cfg.cycle_stamp_byte:cfg.cycle_stamp_byte + 2] = cycle.to_bytes(2, "little")
    data[1] = (data[1] & 0xF0) | counter
    frame = bytes(data)
    for s in message.signals:
        if s.is_float and rng.random() < 0.3:  # exponent all ones: nan or inf
            values = message.decode_simple(frame, decode_choices=False, scaling=False)
            bits = struct.unpack("<I", struct.pack("<f", values[s.name]))[0] | 0x7F800000
            values[s.name] = struct.unpack("<f", struct.pack("<I", bits))[0]
            frame = message.encode(values, scaling=False, strict=False)
    protected = apply_profile2_crc(frame, data_id)
    assert protected is not None
    return bytes(protected)


@pytest.mark.parametrize("which", DATABASES)
def test_decoded_values_equal_cantools(which: str) -> None:
    db = DATABASES[which]()
    for message in db.messages:
        rng = random.Random(f"decode {which} {message.name}")
        by_dict, by_tuple = Protocol(db), Protocol(db)
        names = by_tuple.layout(message.name).signal_names
        rejected = 0
        for i in range(FRAMES_PER_MESSAGE):
            n = frame_cycle(message, i)
            data = random_payload(message, rng, i % 16, n)
            by_dict.open_cycle(n)
            by_tuple.open_cycle(n)
            msg = can.Message(arbitration_id=message.frame_id, is_extended_id=False, data=data)
            expected = {k: v for k, v in message.decode_simple(
                data, decode_choices=False, scaling=True).items() if k not in E2E_SIGNALS}
            bad = [k for k, v in expected.items() if not math.isfinite(v)]  # type: ignore[arg-type]
            if bad:
                rejected += 1
                for decode in (by_dict.decode, by_tuple.decode_values):
                    with pytest.raises(FrameRejected, match=f"signal {bad[0]!r} is") as e:
                        decode(msg)
                    assert e.value.status is None and e.value.name == message.name
                continue
            rx = by_dict.decode(msg)
            name, values, counter, status = by_tuple.decode_values(msg)
            assert (name, counter, rx.counter) == (message.name, n % 16, n % 16)
            assert status == rx.status == (E2EStatus.INITIAL if i == 0 else E2EStatus.OK)
            assert list(rx.signals) == list(expected) == list(names)
            for key, value in expected.items():
                assert same_number(rx.signals[key], value), (message.name, key, value)
                assert same_number(values[names.index(key)], value), (message.name, key, value)
        assert by_dict.non_finite_count[message.name] == rejected
        if any(s.is_float for s in message.signals):
            assert rejected > 0  # the NaN/inf branch was exercised


def test_table_crc_equals_cantools_for_every_length_and_data_id() -> None:
    rng = random.Random("crc")
    for length in range(0, 65):
        for data_id in range(256):
            payload = bytes(rng.getrandbits(8) for _ in range(length))
            assert table_crc(payload, data_id) == compute_profile2_crc(payload, data_id), \
                (length, data_id)


def test_sender_protect_equals_cantools() -> None:
    config = e2e_config(load_database().get_message_by_name("TORQUE_CMD"))
    sender, rng = E2ESender(config), random.Random("protect")
    for i in range(40):
        payload = bytes(rng.getrandbits(8) for _ in range(config.length))
        expected = bytearray(payload)
        expected[1] = (expected[1] & 0xF0) | i % 16
        assert sender.protect(payload) == apply_profile2_crc(bytes(expected),
                                                             config.data_ids[i % 16])
    assert sender.counter == 40 % 16


def test_positional_encoder_checks_like_encode() -> None:
    proto = Protocol()
    torque = proto.encoder("TORQUE_CMD")
    assert torque.signal_names == ("drive_state", "cycle", "tau1", "tau2")
    assert proto.layout("TORQUE_CMD").index["tau1"] == 2
    cases = [((2, 7, math.nan, 0.0), r"'tau1' of TORQUE_CMD is nan; it must be a finite"),
             ((2, 7, 0.0, 700.0), r"'tau2' of TORQUE_CMD = 700 is outside \[-655\.36, 655\.34\]"),
             ((2, 1.5, 0.0, 0.0), r"'cycle' of TORQUE_CMD = 1\.5 must be an integer"),
             ((True, 7, 0.0, 0.0), "'drive_state' of TORQUE_CMD: expected a number"),
             (("RUN", 7, 0.0, 0.0), r"'RUN' is not one of \['ARMED', "),
             ((2, 7, 0.0), r"TORQUE_CMD: got 3 values, expected 4: \['drive_state', "
                           r"'cycle', 'tau1', 'tau2'\]")]
    for values, text in cases:
        with pytest.raises(EncodeError, match=text):
            torque(*values)
        with pytest.raises(EncodeError):
            proto.encode("TORQUE_CMD", dict(zip(torque.signal_names, values)))
    assert proto.sender("TORQUE_CMD").counter == 0  # nothing was sent
    # one alive counter per message, whichever call sends
    assert torque("RUNNING", 7.0, 1.0, 0.0).data[1] & 0x0F == 0
    assert proto.encode("TORQUE_CMD", {"drive_state": 2, "cycle": 7, "tau1": 1.0,
                                       "tau2": 0.0}).data[1] & 0x0F == 1
    as_enum = bytes(torque(DriveState.RUNNING, 7, 1.0, 0.0).data)
    as_int = bytes(Protocol().encoder("TORQUE_CMD")(2, 7, 1.0, 0.0).data)
    assert (as_enum[1] >> 4, as_enum[2:]) == (as_int[1] >> 4, as_int[2:])  # all but E2E


def test_decode_values_refuses_what_decode_refuses() -> None:
    sender, proto = Protocol(), Protocol()
    frames = [sender.encode("SYNC", {"cycle": k}) for k in range(8)]
    corrupted = can.Message(arbitration_id=0x80, is_extended_id=False,
                            data=bytes(frames[1].data[:3]) + bytes([frames[1].data[3] ^ 0x40]))
    short = can.Message(arbitration_id=0x80, is_extended_id=False, data=bytes(frames[2].data[:3]))
    steps = [(frames[0], E2EStatus.INITIAL), (corrupted, E2EStatus.WRONG_CRC),
             (frames[1], E2EStatus.OK), (frames[1], E2EStatus.REPEATED),
             (short, E2EStatus.BAD_LENGTH), (frames[7], E2EStatus.WRONG_SEQUENCE)]
    for msg, status in steps:
        if status.usable:
            assert proto.decode_values(msg).status == status
        else:
            with pytest.raises(FrameRejected, match=f"SYNC rejected: {status.name}") as e:
                proto.decode_values(msg)
            assert e.value.status == status
    assert proto.receiver("SYNC").error_count == 4
    good = bytes(frames[0].data)
    for odd in (dict(is_extended_id=True), dict(is_remote_frame=True),
                dict(is_error_frame=True), dict(is_fd=True)):
        with pytest.raises(UnknownFrame, match="11-bit"):
            proto.decode_values(can.Message(arbitration_id=0x80, data=good,
                                            **{"is_extended_id": False, **odd}))
    with pytest.raises(UnknownFrame, match="0x7FF is not in hdc.dbc"):
        proto.decode_values(can.Message(arbitration_id=0x7FF, is_extended_id=False, data=good))


def test_wire_constants_are_the_dbc() -> None:
    db = load_database()
    for name in ("SYNC", "TORQUE_CMD"):
        assert db.get_message_by_name(name).get_signal_by_name("cycle").maximum + 1 == \
            SYNC_MODULUS
    for name in ("TORQUE_CMD", "DRIVE_STATUS"):
        assert choices(name, "drive_state") == {s.value: s.name for s in DriveState}
    assert RUNNING == DriveState.RUNNING == 2 and type(RUNNING) is int


def test_a_range_wider_than_the_bits_is_refused_not_wrapped() -> None:
    text = OTHER_DBC.replace('SG_ lone : 46|1@1+ (1,0) [0|1]', 'SG_ lone : 46|1@1+ (1,0) [0|2]')
    db = cantools.database.load_string(text, database_format="dbc", strict=False)
    encoder = Protocol(db).encoder("FLOATS")
    assert bytes(encoder(0, 0.0, 1).data)[5] & 0x40
    with pytest.raises(EncodeError, match="'lone' of FLOATS = 2 does not fit in its 1 bits"):
        encoder(0, 0.0, 2)


def test_what_the_codec_cannot_write_is_refused_at_load() -> None:
    multiplexed = OTHER_DBC.replace(' SG_ mode : 12|2@1+', ' SG_ mode M : 12|2@1+').replace(
        ' SG_ lone : 46|1@1+', ' SG_ lone m1 : 46|1@1+')
    with pytest.raises(ProtocolError, match="FLOATS: container or multiplexed message"):
        Protocol(cantools.database.load_string(multiplexed, database_format="dbc"))
    over_header = OTHER_DBC.replace(" SG_ half : 12|8@1-", " SG_ half : 10|8@1-")
    with pytest.raises(ProtocolError, match="MIXED: signal half overlaps the E2E header"):
        Protocol(cantools.database.load_string(over_header, database_format="dbc",
                                               strict=False))
