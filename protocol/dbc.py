"""protocol/hdc.dbc as the Python side reads it: the cantools database, each message's AUTOSAR
E2E profile-2 configuration from its E2E_* attributes, the value tables (`choices`), the wire
constants the bench and the host share, and the errors of the `protocol` package.

hdc.dbc is the single source: the codec (protocol.codec) builds its frame layouts from what is
loaded here, and the generated C (protocol/generate_c.py) from the same file.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import lru_cache
from pathlib import Path

import cantools
from cantools.database.can import Database
from cantools.database.can import Message as DbcMessage

DBC_PATH = Path(__file__).resolve().parent / "hdc.dbc"

# The two E2E header fields of every frame, set by the protocol and never by callers.
E2E_SIGNALS = ("crc", "counter")
COUNTER_RANGE = 16

# Wire constants the bench and the host use in their hot loops, written out so that importing
# them reads no file; tests/protocol/test_fast_codec.py checks them against hdc.dbc.
SYNC_MODULUS = 60000  # SYNC.cycle and TORQUE_CMD.cycle wrap 59999 -> 0


class DriveState(IntEnum):
    """VAL_ table of drive_state (TORQUE_CMD and DRIVE_STATUS)."""

    IDLE = 0
    ARMED = 1
    RUNNING = 2
    FAULT = 3
    ESTOP = 4
    BOOT = 5


RUNNING = int(DriveState.RUNNING)  # a plain int: compared per frame on the bench


class ProtocolError(Exception):
    """Base of every error of the protocol package."""


class UnknownFrame(ProtocolError):
    """A frame whose ID or format is not in hdc.dbc."""


class EncodeError(ProtocolError, ValueError):
    """Values that cannot be sent; the message names the signal and its allowed range."""


# Widest `sequence` signal of a request stream (HDC_E2E_P02_MAX_SEQUENCE_BITS).
MAX_SEQUENCE_BITS = 16
# Cycle-bound streams (HDC_E2E_P02_MAX_CYCLE_LATE): the widest lateness window of one that
# carries its cycle in the frame; without it the window is the counter's 16 values.
MAX_CYCLE_LATE = 1000


@dataclass(frozen=True)
class E2EConfig:
    """Profile-2 configuration of one message, from its E2E_* DBC attributes."""

    data_ids: tuple[int, ...]
    length: int
    max_delta_counter: int
    # request streams (a `sequence` signal): its width and E2E_MaxDeltaSequence; 0: none
    sequence_bits: int = 0
    max_delta_sequence: int = 0
    # cyclic streams: the E2E state machine (SM_ATTRIBUTES order); all 0: none
    state_machine: tuple[int, ...] = (0, 0, 0, 0, 0, 0, 0)
    # cycle-bound streams (E2E_CycleBound): the frame's freshness is its joint cycle n (counter
    # n mod 16, the CRC's data ID XOR (n / 16) mod 250); accepted from cycle_late cycles behind
    # to cycle_ahead cycles ahead of the receiver's cycle, and only if newer than the last
    # accepted. cycle_stamp_byte: where n itself starts in the frame (the 16-bit `cycle`
    # signal), 0 when it is not sent (the receiver takes the n its counter names in the window)
    cycle_bound: bool = False
    cycle_ahead: int = 0
    cycle_late: int = 0
    cycle_stamp_byte: int = 0


# The AUTOSAR E2E state machine parameters of a message, in hdc_e2e_sm_config_t order.
SM_ATTRIBUTES = ("E2E_WindowSize", "E2E_MinOkStateInit", "E2E_MaxErrorStateInit",
                 "E2E_MinOkStateValid", "E2E_MaxErrorStateValid", "E2E_MinOkStateInvalid",
                 "E2E_MaxErrorStateInvalid")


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
    attributes = message.dbc.attributes if message.dbc is not None else {}

    def optional(name: str) -> int:  # an attribute whose DBC default is 0
        return int(str(attributes[name].value)) if name in attributes else 0

    sequence = next((s for s in message.signals if s.name == "sequence"), None)
    bits, window = (sequence.length, optional("E2E_MaxDeltaSequence")) if sequence else (0, 0)
    if sequence is not None and not 1 <= window <= 255:
        raise ProtocolError(f"{message.name} has a sequence signal, so it needs "
                            "E2E_MaxDeltaSequence in 1..255 (protocol/README.md, counter windows)")
    if sequence is not None and bits > MAX_SEQUENCE_BITS:
        raise ProtocolError(f"{message.name}: a sequence signal of {bits} bits; at most "
                            f"{MAX_SEQUENCE_BITS} (the request number keeps epoch bits above it)")
    if sequence is not None and window >= 1 << (bits + 3):
        raise ProtocolError(f"{message.name}: E2E_MaxDeltaSequence {window} is not below half "
                            f"the request number space (2^{bits + 4} / 2): an older frame could "
                            "pass for a newer one")
    bound, ahead, late = (optional(n) for n in ("E2E_CycleBound", "E2E_MaxCycleAhead",
                                                "E2E_MaxCycleLate"))
    stamp = _cycle_stamp(message) if bound else 0
    if bound and sequence is not None:
        raise ProtocolError(f"{message.name}: a request stream (sequence signal) cannot also be "
                            "cycle-bound (E2E_CycleBound)")
    if not bound and (ahead or late):
        raise ProtocolError(f"{message.name}: E2E_MaxCycleAhead/Late without E2E_CycleBound 1")
    if bound and not (0 <= ahead <= 15 and 0 <= late <= (MAX_CYCLE_LATE if stamp else 15 - ahead)):
        raise ProtocolError(f"{message.name}: cycle window {late} behind .. {ahead} ahead: at "
                            f"most 15 ahead, and {'at most ' + str(MAX_CYCLE_LATE) if stamp else '16 cycles in all (the counter tells no more)'} behind")
    return E2EConfig(data_ids=data_ids, length=message.length, max_delta_counter=max_delta,
                     sequence_bits=bits, max_delta_sequence=window,
                     state_machine=tuple(optional(n) for n in SM_ATTRIBUTES),
                     cycle_bound=bool(bound), cycle_ahead=ahead, cycle_late=late,
                     cycle_stamp_byte=stamp)


def _cycle_stamp(message: DbcMessage) -> int:
    """The byte where a cycle-bound message's `cycle` signal (its joint cycle, 16 bits,
    little-endian, byte-aligned, 0 .. SYNC_MODULUS - 1) starts; 0 when it has none."""
    stamp = next((s for s in message.signals if s.name == "cycle"), None)
    if stamp is None:
        return 0
    if (stamp.length != 16 or stamp.start % 8 or stamp.byte_order != "little_endian"
            or stamp.is_signed or stamp.is_float or stamp.scale != 1 or stamp.offset != 0
            or stamp.minimum != 0 or stamp.maximum != SYNC_MODULUS - 1
            or not 2 <= stamp.start // 8 <= message.length - 2):
        raise ProtocolError(f"{message.name}: the cycle signal of a cycle-bound frame must be a "
                            f"plain unsigned 16-bit little-endian integer 0..{SYNC_MODULUS - 1} "
                            "on whole bytes after the E2E header")
    return stamp.start // 8


def choices(message: str, signal: str) -> dict[int, str]:
    """The DBC value table of a signal (e.g. drive_state names), number -> name."""
    sig = load_database().get_message_by_name(message).get_signal_by_name(signal)
    return {int(k): str(v) for k, v in (sig.choices or {}).items()}
