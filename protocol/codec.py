"""The drive's CAN protocol on the host: frames of protocol/hdc.dbc with AUTOSAR E2E profile 2,
encoded and decoded by layouts generated from the DBC (protocol.frame_layout) and a
table-driven CRC (protocol.e2e). cantools reads the DBC and is the reference the tests compare
with; it is not on the per-frame path.

    proto = Protocol()
    msg = proto.encode("TORQUE_CMD", {"drive_state": 2, "cycle": 7, "tau1": 1.5, "tau2": -0.2})
    rx = proto.decode(msg)          # Received(name, signals, counter, status) or FrameRejected

Hot path, no dicts (values in DBC order, crc and counter left out):

    torque = proto.encoder("TORQUE_CMD")           # torque.signal_names, torque.index
    msg = torque(2, 7, 1.5, -0.2)
    name, values, counter, status = proto.decode_values(msg)
    tau1 = values[proto.layout(name).index["tau1"]]

Encoding sets the alive counter and the CRC (callers never pass `crc` or `counter`), and refuses
missing, unknown, non-finite and out-of-range values. Decoding checks the length, the CRC and
the counter against one receiver state per message, then rejects non-finite values. The E2E
statuses and their numbers are the same as in firmware/protocol/e2e_p02.h.

Cycle-bound frames (JOINT1/2_MEAS, FORCE_MEAS, TASK_SETPOINT) carry their joint cycle: the
protocol's `clock` says which. A node that keeps the cycle sets it (`open_cycle(k)` before
sending the frames of cycle k); otherwise the frames that carry the count move it: sending
SYNC(k) closes cycle k (k + 1 is next), hearing SYNC(k) from another cycle master opens k
(a node that answers it sends the frames of k), TORQUE_CMD(k), sent or heard, ends k.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import can
from cantools.database.can import Database
from cantools.database.can import Message as DbcMessage

from protocol.dbc import (COUNTER_RANGE, DBC_PATH, E2E_SIGNALS, RUNNING, SYNC_MODULUS,
                          DriveState, E2EConfig, EncodeError, ProtocolError, UnknownFrame,
                          choices, e2e_config, load_database)
from protocol.e2e import CYCLE_MODULUS, CycleClock, E2EReceiver, E2ESender, E2EStatus
from protocol.frame_layout import (FrameEncoder, FrameLayout, NonFiniteValue, SignalValue,
                                   frame_layouts)

__all__ = [
    "COUNTER_RANGE", "DBC_PATH", "E2E_SIGNALS", "RUNNING", "SYNC_MODULUS", "CycleClock",
    "DriveState", "E2EConfig", "E2EReceiver", "E2ESender", "E2EStatus", "EncodeError", "FrameEncoder",
    "FrameLayout", "FrameRejected", "FrameValues", "Protocol", "ProtocolError", "Received",
    "SignalValue", "UnknownFrame", "choices", "e2e_config", "load_database",
]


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
    E2EStatus.WRONG_SEQUENCE: "an old frame (replayed, late, not of the receiver's cycle or "
                              "older than the last accepted), or more frames lost than the "
                              "DBC's counter window allows; check bus load and error frames",
    E2EStatus.BAD_LENGTH: "the DLC differs from the DBC; the sender uses another protocol "
                          "version",
}

# E2EStatus.usable as a set, so the per-frame test is one hash lookup
_USABLE = frozenset(s for s in E2EStatus if s.usable)

# How the frames that carry the cycle count move the clock: (after sending, after hearing),
# the clock's cycle = the frame's `cycle` + that. SYNC(k) sent closes k; SYNC(k) heard from
# another master opens k; TORQUE_CMD(k) ends k either way.
CLOCK_STEPS = {"SYNC": (1, 0), "TORQUE_CMD": (1, 1)}


def _clocked(encoder_class: type[FrameEncoder], at: int, step: int) -> type[FrameEncoder]:
    """An encoder class that moves its sender's clock after each frame: `cycle` + step."""
    base = encoder_class.__call__

    def call(self: FrameEncoder, *values: object) -> can.Message:
        msg = base(self, *values)
        self.sender.clock.cycle = (int(values[at]) + step) % CYCLE_MODULUS  # type: ignore[call-overload]
        return msg

    return type(encoder_class.__name__, (encoder_class,), {"__slots__": (), "__call__": call})


@dataclass(frozen=True)
class Received:
    """An accepted frame: physical signal values (crc and counter left out)."""

    name: str
    signals: dict[str, SignalValue]
    counter: int
    status: E2EStatus


class FrameValues(NamedTuple):
    """An accepted frame without a dict: `values` in the order of the layout's signal_names."""

    name: str
    values: tuple[SignalValue, ...]
    counter: int
    status: E2EStatus


# FrameValues(...) runs NamedTuple's Python-level __new__ (~0.25 us); tuple.__new__ is the same
# object built in C, for the per-frame path.
_new_tuple = tuple.__new__


class Protocol:
    """Encoder and decoder of hdc.dbc frames with one E2E sender and receiver per message."""

    def __init__(self, db: Database | None = None) -> None:
        self.db = db if db is not None else load_database()
        self._layouts = frame_layouts(self.db)
        # the cycle whose cycle-bound frames this node sends and expects now
        self.clock = CycleClock()
        self._senders = {m.name: E2ESender(e2e_config(m), clock=self.clock)
                         for m in self.db.messages}
        self._receivers = {m.name: E2EReceiver(e2e_config(m), clock=self.clock)
                           for m in self.db.messages}
        self._encoders: dict[str, FrameEncoder] = {}
        clock_at: dict[str, tuple[int, int] | None] = {}
        for name, layout in self._layouts.items():
            cls = layout.encoder_class
            steps = CLOCK_STEPS.get(name) if "cycle" in layout.index else None
            if steps is not None:
                cls = _clocked(cls, cls.index["cycle"], steps[0])
            self._encoders[name] = cls(self._senders[name])
            clock_at[name] = None if steps is None else (layout.index["cycle"], steps[1])
        # per ID what decode_values needs, looked up once: name, receiver check, decoder, and
        # where a frame that moves the clock has its cycle
        self._by_id = {layout.frame_id: (name, self._receivers[name].check, layout.unpack,
                                         clock_at[name])
                       for name, layout in self._layouts.items()}
        self.non_finite_count: Counter[str] = Counter()

    def open_cycle(self, cycle: int) -> None:
        """The frames of joint cycle `cycle` go out next (and are expected): the cycle the
        cycle-bound frames this protocol encodes carry, and its receivers judge them by."""
        self.clock.set(cycle)

    def message(self, name: str) -> DbcMessage:
        try:
            return self.db.get_message_by_name(name)
        except KeyError:
            names = ", ".join(m.name for m in self.db.messages)
            raise UnknownFrame(f"no message {name!r} in hdc.dbc; known: {names}") from None

    def layout(self, name: str) -> FrameLayout:
        """The compiled layout of a message: signal_names, index (name -> position), frame_id."""
        return self._layouts[self.message(name).name]

    def sender(self, name: str) -> E2ESender:
        return self._senders[self.message(name).name]

    def receiver(self, name: str) -> E2EReceiver:
        return self._receivers[self.message(name).name]

    def encoder(self, name: str) -> FrameEncoder:
        """The positional encoder of a message (look it up once, call it per frame): it shares
        this protocol's E2E sender, so it and encode() count on one alive counter."""
        return self._encoders[self.message(name).name]

    def encode(self, name: str, signals: Mapping[str, object]) -> can.Message:
        """A protected frame of message `name`; every signal but crc/counter must be given."""
        encoder = self._encoders.get(name)
        if encoder is None:
            encoder = self.encoder(name)  # raises UnknownFrame
        wanted = encoder.signal_names
        if len(signals) != len(wanted) or any(n not in signals for n in wanted):
            missing = [n for n in wanted if n not in signals]
            unknown = [n for n in signals if n not in wanted]
            raise EncodeError(f"{name}: missing signals {missing}, unknown signals {unknown} "
                              f"(give exactly {list(wanted)}; crc and counter, and the cycle "
                              "a cycle-bound frame carries, are set here)")
        return encoder(*[signals[n] for n in wanted])

    def decode_values(self, msg: can.Message) -> FrameValues:
        """Check and decode a received frame into values in DBC order (no dict); raises
        FrameRejected if it must not be used, UnknownFrame if it is not an hdc.dbc frame."""
        if msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame or msg.is_fd:
            raise UnknownFrame(f"frame 0x{msg.arbitration_id:X} is not a classic CAN data frame "
                               "with an 11-bit ID, which is all hdc.dbc uses")
        try:
            name, check, unpack, clock_at = self._by_id[msg.arbitration_id]
        except KeyError:
            raise UnknownFrame(f"ID 0x{msg.arbitration_id:03X} is not in hdc.dbc") from None
        data = bytes(msg.data)  # a copy: the receiver may keep it, the caller may reuse msg
        if len(data) != msg.dlc:  # the DLC is the frame length; a short data is caught below
            data = data[:msg.dlc]
        status = check(data)
        if status not in _USABLE:
            raise FrameRejected(name, status, f"{name} rejected: {status.name}: "
                                f"{_ADVICE.get(status, '')}")
        try:
            values = unpack(data)
        except NonFiniteValue as bad:
            self.non_finite_count[name] += 1
            raise FrameRejected(name, None, f"{name} rejected: signal "
                                f"{self._layouts[name].signal_names[bad.index]!r} is "
                                f"{bad.value}; the sender must send finite values") from None
        if clock_at is not None and values[clock_at[0]] < CYCLE_MODULUS:
            self.clock.cycle = (int(values[clock_at[0]]) + clock_at[1]) % CYCLE_MODULUS
        return _new_tuple(FrameValues, (name, values, data[1] & 0x0F, status))

    def decode(self, msg: can.Message) -> Received:
        """Check and decode a received frame; raises FrameRejected if it must not be used."""
        name, values, counter, status = self.decode_values(msg)
        signals = dict(zip(self._layouts[name].signal_names, values))
        return Received(name=name, signals=signals, counter=counter, status=status)
