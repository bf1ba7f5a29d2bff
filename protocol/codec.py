"""The drive's CAN protocol on the host: protocol/hdc.dbc read by cantools, with AUTOSAR E2E
profile 2 applied and checked by cantools' own implementation (cantools.autosar.end_to_end).

    proto = Protocol()
    msg = proto.encode("TORQUE_CMD", {"drive_state": 2, "cycle": 7, "tau1": 1.5, "tau2": -0.2})
    rx = proto.decode(msg)          # Received(name, signals, counter, status) or FrameRejected

Encoding sets the alive counter and the CRC (callers never pass `crc` or `counter`), and refuses
missing, unknown, non-finite and out-of-range values. Decoding checks the length, the CRC and
the counter against one receiver state per message, then rejects non-finite values. The E2E
statuses and their numbers are the same as in firmware/protocol/e2e_p02.h.
"""
from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from functools import lru_cache
from pathlib import Path

import can
import cantools
from cantools.autosar.end_to_end import apply_profile2_crc, check_profile2_crc
from cantools.database.can import Database
from cantools.database.can import Message as DbcMessage
from cantools.database.can import Signal

DBC_PATH = Path(__file__).resolve().parent / "hdc.dbc"

# The two E2E header fields of every frame, set by the protocol and never by callers.
E2E_SIGNALS = ("crc", "counter")
COUNTER_RANGE = 16

SignalValue = float | int


class E2EStatus(IntEnum):
    """Result of an E2E check; the values equal hdc_e2e_status_t in e2e_p02.h."""

    OK = 0
    OK_SOME_LOST = 1
    INITIAL = 2
    NO_NEW_DATA = 3
    WRONG_CRC = 4
    REPEATED = 5
    WRONG_SEQUENCE = 6
    BAD_LENGTH = 7
    BAD_ARGUMENT = 8

    @property
    def usable(self) -> bool:
        """True when the frame may be used (the same rule as hdc_e2e_status_usable)."""
        return self in (E2EStatus.OK, E2EStatus.OK_SOME_LOST, E2EStatus.INITIAL)

    @property
    def is_error(self) -> bool:
        return self in (E2EStatus.WRONG_CRC, E2EStatus.REPEATED, E2EStatus.WRONG_SEQUENCE,
                        E2EStatus.BAD_LENGTH, E2EStatus.BAD_ARGUMENT)


class ProtocolError(Exception):
    """Base of every error of this module."""


class UnknownFrame(ProtocolError):
    """A frame whose ID or format is not in hdc.dbc."""


class EncodeError(ProtocolError, ValueError):
    """Values that cannot be sent; the message names the signal and its allowed range."""


class FrameRejected(ProtocolError):
    """A received frame that must not be used; `status` is None for a non-finite value."""

    def __init__(self, name: str, status: E2EStatus | None, text: str) -> None:
        super().__init__(text)
        self.name = name
        self.status = status


_ADVICE = {
    E2EStatus.WRONG_CRC: "the frame is corrupted or was built with another data ID list; "
                         "check that the sender uses the same protocol/hdc.dbc",
    E2EStatus.REPEATED: "the sender repeated its alive counter: a stuck or replayed frame",
    E2EStatus.WRONG_SEQUENCE: "frames were lost (counter jumped further than the DBC's "
                              "E2E_MaxDeltaCounter allows); check bus load and error frames",
    E2EStatus.BAD_LENGTH: "the DLC differs from the DBC; the sender uses another protocol "
                          "version",
}


@dataclass(frozen=True)
class E2EConfig:
    """Profile-2 configuration of one message, from its E2E_* DBC attributes."""

    data_ids: tuple[int, ...]
    length: int
    max_delta_counter: int


@lru_cache(maxsize=None)
def load_database(path: Path = DBC_PATH) -> Database:
    """The protocol database; every message must be E2E profile-2 protected."""
    db = cantools.database.load_file(str(path))
    assert isinstance(db, Database)
    for message in db.messages:
        e2e_config(message)
    return db


def _attribute(message: DbcMessage, name: str) -> object:
    attributes = message.dbc.attributes if message.dbc is not None else {}
    if name not in attributes:
        raise ProtocolError(f"{message.name} has no {name} attribute in hdc.dbc; every frame "
                            "must be E2E protected (see protocol/README.md)")
    return attributes[name].value


def e2e_config(message: DbcMessage) -> E2EConfig:
    """Read a message's E2E_Profile, E2E_DataIDList and E2E_MaxDeltaCounter attributes."""
    profile = _attribute(message, "E2E_Profile")
    if profile != "P02":
        raise ProtocolError(f"{message.name}: E2E_Profile is {profile!r}, expected 'P02'")
    text = str(_attribute(message, "E2E_DataIDList"))
    try:
        data_ids = tuple(int(part, 0) for part in text.split(","))
    except ValueError:
        raise ProtocolError(f"{message.name}: E2E_DataIDList {text!r} is not a comma-separated "
                            "list of integers") from None
    if len(data_ids) != COUNTER_RANGE or not all(0 <= d <= 0xFF for d in data_ids):
        raise ProtocolError(f"{message.name}: E2E_DataIDList needs {COUNTER_RANGE} values in "
                            f"0..255, got {text!r}")
    max_delta = int(str(_attribute(message, "E2E_MaxDeltaCounter")))
    if not 1 <= max_delta <= COUNTER_RANGE - 1:
        raise ProtocolError(f"{message.name}: E2E_MaxDeltaCounter {max_delta} is not in 1..15")
    layout = {s.name: (s.start, s.length) for s in message.signals}
    if layout.get("crc") != (0, 8) or layout.get("counter") != (8, 4):
        raise ProtocolError(f"{message.name}: profile 2 needs signals crc (bits 0..7) and "
                            "counter (bits 8..11)")
    return E2EConfig(data_ids=data_ids, length=message.length, max_delta_counter=max_delta)


@dataclass
class E2ESender:
    """Sender state of one message: the counter the next frame carries."""

    config: E2EConfig
    counter: int = 0

    def protect(self, payload: bytes) -> bytes:
        """Write the counter into byte 1 and the profile-2 CRC into byte 0."""
        if len(payload) != self.config.length:
            raise EncodeError(f"payload has {len(payload)} bytes, the frame has "
                              f"{self.config.length}")
        frame = bytearray(payload)
        frame[1] = (frame[1] & 0xF0) | self.counter
        protected = apply_profile2_crc(bytes(frame), self.config.data_ids[self.counter])
        assert protected is not None  # None only for payloads shorter than 2 bytes
        self.counter = (self.counter + 1) % COUNTER_RANGE
        return bytes(protected)


@dataclass
class E2EReceiver:
    """Receiver state of one message stream (the same rules as hdc_e2e_p02_check)."""

    config: E2EConfig
    synced: bool = False
    last_counter: int = 0
    last_status: E2EStatus = E2EStatus.NO_NEW_DATA
    error_count: int = 0
    lost_count: int = 0
    status_count: Counter[E2EStatus] = field(default_factory=Counter)

    def _record(self, status: E2EStatus) -> E2EStatus:
        self.status_count[status] += 1
        if status.is_error:
            self.error_count += 1
        self.last_status = status
        return status

    def no_new_data(self) -> E2EStatus:
        return self._record(E2EStatus.NO_NEW_DATA)

    def check(self, payload: bytes) -> E2EStatus:
        if len(payload) != self.config.length:
            return self._record(E2EStatus.BAD_LENGTH)
        counter = payload[1] & 0x0F
        if not check_profile2_crc(payload, self.config.data_ids[counter]):
            return self._record(E2EStatus.WRONG_CRC)
        if not self.synced:
            self.synced, self.last_counter = True, counter
            return self._record(E2EStatus.INITIAL)
        delta = (counter - self.last_counter) % COUNTER_RANGE
        if delta == 0:
            return self._record(E2EStatus.REPEATED)
        self.last_counter = counter  # in range: accepted; too far: re-anchor (as the C side)
        if delta == 1:
            return self._record(E2EStatus.OK)
        if delta <= self.config.max_delta_counter:
            self.lost_count += delta - 1
            return self._record(E2EStatus.OK_SOME_LOST)
        return self._record(E2EStatus.WRONG_SEQUENCE)


@dataclass(frozen=True)
class Received:
    """An accepted frame: physical signal values (crc and counter left out)."""

    name: str
    signals: dict[str, SignalValue]
    counter: int
    status: E2EStatus


def _range_text(signal: Signal) -> str:
    unit = f" {signal.unit}" if signal.unit else ""
    return f"[{signal.minimum:g}, {signal.maximum:g}]{unit}"


def _check_value(message: DbcMessage, signal: Signal, value: object) -> SignalValue:
    """Turn a caller's value into a number cantools can encode, or say what is wrong."""
    where = f"signal {signal.name!r} of {message.name}"
    if isinstance(value, str) and signal.choices:
        names = {str(v): k for k, v in signal.choices.items()}
        if value not in names:
            raise EncodeError(f"{where}: {value!r} is not one of {sorted(names)}")
        return names[value]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise EncodeError(f"{where}: expected a number in {_range_text(signal)}, "
                          f"got {value!r}")
    if not math.isfinite(value):
        raise EncodeError(f"{where} is {value}; it must be a finite number in "
                          f"{_range_text(signal)}")
    assert signal.minimum is not None and signal.maximum is not None  # all set in hdc.dbc
    if not signal.minimum <= value <= signal.maximum:
        raise EncodeError(f"{where} = {value:g} is outside {_range_text(signal)}; limit or "
                          "saturate it before sending")
    if not signal.is_float and signal.scale == 1 and value != int(value):
        raise EncodeError(f"{where} = {value!r} must be an integer")
    return value


class Protocol:
    """Encoder and decoder of hdc.dbc frames with one E2E sender and receiver per message."""

    def __init__(self, db: Database | None = None) -> None:
        self.db = db if db is not None else load_database()
        self._senders = {m.name: E2ESender(e2e_config(m)) for m in self.db.messages}
        self._receivers = {m.name: E2EReceiver(e2e_config(m)) for m in self.db.messages}
        self.non_finite_count: Counter[str] = Counter()

    def message(self, name: str) -> DbcMessage:
        try:
            return self.db.get_message_by_name(name)
        except KeyError:
            names = ", ".join(m.name for m in self.db.messages)
            raise UnknownFrame(f"no message {name!r} in hdc.dbc; known: {names}") from None

    def sender(self, name: str) -> E2ESender:
        return self._senders[self.message(name).name]

    def receiver(self, name: str) -> E2EReceiver:
        return self._receivers[self.message(name).name]

    def encode(self, name: str, signals: Mapping[str, object]) -> can.Message:
        """A protected frame of message `name`; every signal but crc/counter must be given."""
        message = self.message(name)
        wanted = [s.name for s in message.signals if s.name not in E2E_SIGNALS]
        missing = [n for n in wanted if n not in signals]
        unknown = [n for n in signals if n not in wanted]
        if missing or unknown:
            raise EncodeError(f"{name}: missing signals {missing}, unknown signals {unknown} "
                              f"(give exactly {wanted}; crc and counter are set here)")
        values: dict[str, SignalValue] = {"crc": 0, "counter": 0}
        for signal in message.signals:
            if signal.name not in E2E_SIGNALS:
                values[signal.name] = _check_value(message, signal, signals[signal.name])
        payload = self._senders[message.name].protect(message.encode(values, strict=True))
        return can.Message(arbitration_id=message.frame_id, data=payload, dlc=len(payload),
                           is_extended_id=False)

    def decode(self, msg: can.Message) -> Received:
        """Check and decode a received frame; raises FrameRejected if it must not be used."""
        if msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame or msg.is_fd:
            raise UnknownFrame(f"frame 0x{msg.arbitration_id:X} is not a classic CAN data frame "
                               "with an 11-bit ID, which is all hdc.dbc uses")
        try:
            message = self.db.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            raise UnknownFrame(f"ID 0x{msg.arbitration_id:03X} is not in hdc.dbc") from None
        data = bytes(msg.data)[:msg.dlc]  # the DLC is the frame length; a short data is caught
        status = self._receivers[message.name].check(data)
        if not status.usable:
            raise FrameRejected(message.name, status, f"{message.name} rejected: {status.name}: "
                                f"{_ADVICE.get(status, '')}")
        decoded = message.decode_simple(data, decode_choices=False, scaling=True)
        signals: dict[str, SignalValue] = {}
        for key, value in decoded.items():
            if key in E2E_SIGNALS:
                continue
            assert isinstance(value, (int, float))  # decode_choices=False: numbers only
            if not math.isfinite(value):
                self.non_finite_count[message.name] += 1
                raise FrameRejected(message.name, None, f"{message.name} rejected: signal "
                                    f"{key!r} is {value}; the sender must send finite values")
            signals[key] = value
        return Received(name=message.name, signals=signals,
                        counter=data[1] & 0x0F, status=status)


def choices(message: str, signal: str) -> dict[int, str]:
    """The DBC value table of a signal (e.g. drive_state names), number -> name."""
    sig = load_database().get_message_by_name(message).get_signal_by_name(signal)
    return {int(k): str(v) for k, v in (sig.choices or {}).items()}
