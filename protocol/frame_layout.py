"""Precompiled frame layouts: for every message of hdc.dbc, an encoder and a decoder generated
from cantools' signal definitions (start bit, length, byte order, signedness, float, scale,
offset, range) once, when the database is loaded.

Why generated code (one small Python function per message, built with compile()) and not a
loop over signal descriptors: in CPython the cost of a frame is its bytecodes and calls. A
descriptor loop pays, per signal, attribute loads, a branch on the signal's kind and a call; the
generated function is one line per signal with the DBC's numbers as constants (shift, mask, sign
extension, scale) and nothing decided at run time. The source is written from numbers only --
values are v0..vN, signal names never become code -- so a DBC cannot inject code; it is kept on
the layout (`encode_source`, `decode_source`) for reading and debugging.

cantools stays the reference: each conversion is written the way cantools computes it
(cantools/database/conversion.py, `numeric_scaled_to_raw` and `raw_to_scaled`: Python's round(),
i.e. half to even, of (value - offset) / scale; raw * scale + offset back), the rare
integer-scale conversion calls cantools' own method, and tests/protocol/test_fast_codec.py
compares bytes and values with cantools for every message of the DBC.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Callable, Mapping
from functools import lru_cache
from types import MappingProxyType
from typing import ClassVar

import can
from cantools.database.can import Database
from cantools.database.can import Message as DbcMessage
from cantools.database.can import Signal
from cantools.database.conversion import (BaseConversion, IdentityConversion,
                                          LinearConversion, LinearIntegerConversion,
                                          NamedSignalConversion)

from protocol.dbc import (COUNTER_RANGE, E2E_SIGNALS, E2EConfig, EncodeError, ProtocolError,
                          e2e_config)
from protocol.e2e import CRC8H2F_TABLE, CYCLE_EPOCHS, E2ESender

SignalValue = float | int

# Bits 0..11 of every frame are the profile-2 header (crc byte 0, counter bits 8..11).
_HEADER_BITS = 12
_FLOAT_FORMATS = {16: "e", 32: "f", 64: "d"}
_LARGE = 1e300  # above this a scaled integer could overflow to inf: checked at run time
_MISSING = object()  # a positional value the caller did not give
# The CRC's last step (the data ID byte) and its final XOR, as the frame's first byte.
_LAST_STEP = tuple(bytes((t ^ 0xFF,)) for t in CRC8H2F_TABLE)


class NonFiniteValue(Exception):
    """Raised by a generated decoder: signal `index` decoded to `value` (nan or inf)."""

    def __init__(self, index: int, value: float) -> None:
        super().__init__(index, value)
        self.index = index
        self.value = value


def _range_text(signal: Signal) -> str:
    unit = f" {signal.unit}" if signal.unit else ""
    return f"[{signal.minimum:g}, {signal.maximum:g}]{unit}"


def check_value(message: DbcMessage, signal: Signal, value: object) -> SignalValue:
    """Turn a caller's value into a number to encode, or say what is wrong."""
    where = f"signal {signal.name!r} of {message.name}"
    if isinstance(value, str) and signal.choices:
        names = {str(v): k for k, v in signal.choices.items()}
        if value not in names:
            raise EncodeError(f"{where}: {value!r} is not one of {sorted(names)}")
        # the value table holds raw values: its physical value encodes back to it, as cantools
        scaled = signal.conversion.raw_to_scaled(names[value], decode_choices=False)
        assert isinstance(scaled, (int, float))
        return scaled
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise EncodeError(f"{where}: expected a number in {_range_text(signal)}, "
                          f"got {value!r}")
    if not math.isfinite(value):
        raise EncodeError(f"{where} is {value}; it must be a finite number in "
                          f"{_range_text(signal)}")
    assert signal.minimum is not None and signal.maximum is not None  # checked at load
    if not signal.minimum <= value <= signal.maximum:
        raise EncodeError(f"{where} = {value:g} is outside {_range_text(signal)}; limit or "
                          "saturate it before sending")
    if not signal.is_float and signal.scale == 1 and value != int(value):
        raise EncodeError(f"{where} = {value!r} must be an integer")
    return value


class FrameEncoder:
    """The encoder of one message for one E2E sender: `encoder(*values)` -> protected frame.

    Values are positional, in `signal_names` order (DBC order, without crc and counter, and
    without the `cycle` of a cycle-bound frame that carries it: the sender's clock sets it, as
    it sets the counter); the checks and errors are those of Protocol.encode. `__call__` is
    generated per message."""

    __slots__ = ("sender",)
    layout: ClassVar[FrameLayout]
    signal_names: ClassVar[tuple[str, ...]]
    index: ClassVar[Mapping[str, int]]

    def __init__(self, sender: E2ESender) -> None:
        self.sender = sender

    def __call__(self, *values: object) -> can.Message:
        raise NotImplementedError("replaced by the generated encoder of the message")

    def _check(self, index: int, value: object) -> SignalValue:
        """The slow path of the generated code: full check, then a plain int or float."""
        layout = self.layout
        checked = check_value(layout.message, layout.encode_signals[index], value)
        if type(checked) is not int and type(checked) is not float:
            checked = float(checked) if isinstance(checked, float) else int(checked)
        if index in layout.whole_raw:
            return round(checked)  # what cantools does; the generated code then takes it as is
        return checked

    def _count_error(self, given: tuple[object, ...]) -> EncodeError:
        values = [v for v in given if v is not _MISSING]
        names = list(self.signal_names)
        return EncodeError(f"{self.layout.name}: got {len(values)} values, expected "
                           f"{len(names)}: {names} (crc and counter are set here)")

    def _overflow(self, index: int, value: object) -> EncodeError:
        signal = self.layout.encode_signals[index]
        return EncodeError(f"signal {signal.name!r} of {self.layout.name} = {value!r} does not "
                           f"fit in its {signal.length} bits: its range in hdc.dbc is wider "
                           "than the signal; fix the DBC")


class FrameLayout:
    """One message of the DBC, compiled: names, index, generated encoder class and decoder."""

    def __init__(self, message: DbcMessage) -> None:
        self.message = message
        self.name: str = message.name
        self.frame_id: int = message.frame_id
        self.length: int = message.length
        self.signals: tuple[Signal, ...] = tuple(
            s for s in message.signals if s.name not in E2E_SIGNALS)
        self.signal_names: tuple[str, ...] = tuple(s.name for s in self.signals)
        self.index: Mapping[str, int] = MappingProxyType(
            {n: i for i, n in enumerate(self.signal_names)})
        self.e2e: E2EConfig = e2e_config(message)
        # what an encoder takes: all but the cycle a cycle-bound frame carries (the clock's)
        self.encode_signals: tuple[Signal, ...] = tuple(
            s for s in self.signals if not (self.e2e.cycle_stamp_byte and s.name == "cycle"))
        encode_names = tuple(s.name for s in self.encode_signals)
        # encoder signals whose raw value is the value itself, an int (scale 1, offset 0)
        self.whole_raw = frozenset(i for i, s in enumerate(self.encode_signals) if not s.is_float
                                   and isinstance(_plain(s.conversion, s), IdentityConversion))
        _refuse_unsupported(message, self.signals)
        namespace: dict[str, object] = {
            "_TABLE": CRC8H2F_TABLE, "_LAST_STEP": _LAST_STEP, "_Message": can.Message,
            "_from_bytes": int.from_bytes,
            "_isfinite": math.isfinite, "_NonFinite": NonFiniteValue, "round": round,
            "_MISSING": _MISSING}
        self.encode_source = _encoder_source(message, self.encode_signals, namespace, self.e2e)
        self.decode_source = _decoder_source(message, self.signals, namespace)
        exec(compile(self.encode_source + self.decode_source,  # noqa: S102 -- numbers only
                     f"<hdc.dbc {self.name}>", "exec"), namespace)
        self.unpack: Callable[[bytes], tuple[SignalValue, ...]] = \
            namespace["unpack"]  # type: ignore[assignment]
        self.encoder_class: type[FrameEncoder] = type(
            f"{self.name}Encoder", (FrameEncoder,),
            {"__slots__": (), "__call__": namespace["encode"], "layout": self,
             "signal_names": encode_names,
             "index": MappingProxyType({n: i for i, n in enumerate(encode_names)})})

    def __repr__(self) -> str:
        return f"FrameLayout({self.name}, 0x{self.frame_id:03X}, {list(self.signal_names)})"


@lru_cache(maxsize=None)
def frame_layouts(db: Database) -> Mapping[str, FrameLayout]:
    """Layouts of every message of `db`, by name; compiled once per database."""
    return MappingProxyType({m.name: FrameLayout(m) for m in db.messages})


def _refuse_unsupported(message: DbcMessage, signals: tuple[Signal, ...]) -> None:
    """What the codec does not write: fail at load, not on the first frame."""
    def refuse(why: str) -> None:
        raise ProtocolError(f"{message.name}: {why}; protocol.codec handles classic CAN frames "
                            "with 11-bit IDs and plain (not multiplexed) signals")
    if message.is_extended_frame or message.is_fd or message.length > 8:
        refuse("extended ID, CAN FD or more than 8 bytes")
    if message.is_container or message.is_multiplexed():
        refuse("container or multiplexed message")
    for s in signals:
        where = f"signal {s.name}"
        if s.minimum is None or s.maximum is None:
            raise ProtocolError(f"{message.name}: {where} has no [min|max] range in hdc.dbc; "
                                "every signal needs one (the encoder refuses values outside)")
        if s.is_float and s.length not in _FLOAT_FORMATS:
            refuse(f"{where} is a {s.length}-bit float (16, 32 or 64 bits are IEEE floats)")
        if min(_frame_bits(s)) < _HEADER_BITS or max(_frame_bits(s)) >= 8 * message.length:
            refuse(f"{where} overlaps the E2E header (bits 0..11) or lies outside the frame")
        for number in (s.scale, s.offset, s.minimum, s.maximum):
            if type(number) not in (int, float) or not math.isfinite(number):
                refuse(f"{where} has scale/offset/range {number!r}, not a finite number")


def _frame_bits(signal: Signal) -> range | list[int]:
    """Bit numbers (byte * 8 + bit, LSB = 0) the signal occupies in the frame."""
    if signal.byte_order == "little_endian":
        return range(signal.start, signal.start + signal.length)
    first = _network_bit(signal)
    return [8 * (k // 8) + 7 - k % 8 for k in range(first, first + signal.length)]


def _network_bit(signal: Signal) -> int:
    """A big-endian signal's MSB counted from the MSB of byte 0 (cantools' start_bit)."""
    return 8 * (signal.start // 8) + (7 - signal.start % 8)


def _plain(conversion: BaseConversion, signal: Signal) -> BaseConversion:
    """The numeric conversion cantools applies (a value table only adds names)."""
    if isinstance(conversion, NamedSignalConversion):
        return BaseConversion.factory(scale=signal.scale, offset=signal.offset, choices=None,
                                      is_float=signal.is_float)
    return conversion


def _raw_limits(signal: Signal) -> tuple[int, int]:
    if signal.is_signed:
        return -(1 << (signal.length - 1)), (1 << (signal.length - 1)) - 1
    return 0, (1 << signal.length) - 1


def _encoder_source(message: DbcMessage, signals: tuple[Signal, ...],
                    namespace: dict[str, object], e2e: E2EConfig) -> str:
    n = len(signals)
    # Positional parameters defaulting to a marker: a wrong count is an EncodeError, and no
    # *values tuple is built and unpacked per frame.
    params = "".join(f"v{i}=_MISSING, " for i in range(n))
    lines = [f"def encode(self, {params}*extra):"]
    given = f"v{n - 1} is _MISSING or extra" if n else "extra"
    lines += [f"    if {given}:",
              f"        raise self._count_error(({''.join(f'v{i}, ' for i in range(n))}*extra,))"]
    # 1. checks: the fast test passes plain in-range numbers, anything else takes the full check
    for i, s in enumerate(signals):
        v, lo, hi = f"v{i}", repr(s.minimum), repr(s.maximum)
        if not s.is_float and s.scale == 1:
            fast = f"type({v}) is int and {lo} <= {v} <= {hi}"
        else:
            fast = f"(type({v}) is float or type({v}) is int) and {lo} <= {v} <= {hi}"
        lines += [f"    if not ({fast}):", f"        {v} = self._check({i}, {v})"]
    # 2. raw values, as cantools' numeric_scaled_to_raw
    little: list[str] = ["counter"]
    big: list[str] = []
    for i, s in enumerate(signals):
        v, r = f"v{i}", f"r{i}"
        conversion = _plain(s.conversion, s)
        if isinstance(conversion, IdentityConversion):
            r = v  # an int (the fast check or round() in _check) or a float signal's value
        elif isinstance(conversion, LinearConversion):
            scaled = f"({v} - {conversion.offset!r})" if conversion.offset != 0 else v
            raw = f"{scaled} / {conversion.scale!r}"
            lines.append(f"    {r} = {raw}" if s.is_float else f"    {r} = round({raw})")
        elif isinstance(conversion, LinearIntegerConversion):
            namespace[f"_raw{i}"] = conversion.numeric_scaled_to_raw  # cantools' own, rare
            lines.append(f"    {r} = _raw{i}({v})")
        else:
            raise ProtocolError(f"{message.name}: signal {s.name} has a conversion "
                                f"{type(conversion).__name__} that protocol.codec does not know")
        if s.is_float:
            namespace[f"_pack{i}"] = struct.Struct("<" + _FLOAT_FORMATS[s.length]).pack
            lines += ["    try:", f"        b{i} = _from_bytes(_pack{i}({r}), 'little')",
                      "    except OverflowError:",
                      f"        raise self._overflow({i}, {v}) from None"]
            r = f"b{i}"
        else:
            low, high = _raw_limits(s)
            ends = [conversion.numeric_scaled_to_raw(x) for x in (s.minimum, s.maximum)]
            if not all(low <= e <= high for e in ends):  # rounding is monotonic: ends suffice
                lines += [f"    if not {low} <= {r} <= {high}:",
                          f"        raise self._overflow({i}, {v})"]
            if s.is_signed:
                r = f"({r} & {(1 << s.length) - 1:#x})"
        if s.byte_order == "little_endian":
            little.append(f"{r} << {s.start - 8}")  # the word starts at byte 1
        else:
            big.append(f"{r} << {8 * message.length - _network_bit(s) - s.length}")
    # 3. alive counter and profile-2 CRC (bytes 1..DLC-1, then the data ID), as E2ESender;
    # the CRC unrolled over the frame's known length. A cycle-bound frame takes its clock's
    # cycle n: counter n mod 16, n itself where the frame carries it, n's epoch in the data ID
    lines.append("    sender = self.sender")
    if e2e.cycle_bound:
        lines += ["    cycle = sender.clock.cycle", "    counter = cycle & 15"]
        if e2e.cycle_stamp_byte:
            little.append(f"cycle << {8 * e2e.cycle_stamp_byte - 8}")
        id_xor = f"(cycle >> 4) % {CYCLE_EPOCHS}"
    else:
        lines.append("    counter = sender.counter")
        id_xor = "sender.id_xor"
    lines.append(f"    word = {' | '.join(little)}")
    if big:
        lines.append(f"    word |= _from_bytes(({' | '.join(big)}).to_bytes({message.length}, "
                     "'big'), 'little') >> 8")
    crc = "0xFF"
    for k in range(message.length - 1):
        crc = f"t[{crc} ^ body[{k}]]"
    lines += [
        f"    body = word.to_bytes({message.length - 1}, 'little')",
        "    t = _TABLE",
        f"    crc = {crc}",
        *([] if e2e.cycle_bound else [f"    sender.counter = (counter + 1) % {COUNTER_RANGE}"]),
        # python-can's positional order (timestamp, arbitration_id, is_extended_id,
        # is_remote_frame, is_error_frame, channel, dlc, data) costs half the keyword call;
        # test_fast_codec checks every field of the frames.
        f"    return _Message(0.0, {message.frame_id}, False, False, False, None, "
        f"{message.length}, _LAST_STEP[crc ^ sender.config.data_ids[counter] ^ {id_xor}] + body)",
    ]
    return "\n".join(lines) + "\n\n"


_STRUCT_CODES = {(8, False): "B", (8, True): "b", (16, False): "H", (16, True): "h",
                 (32, False): "I", (32, True): "i", (64, False): "Q", (64, True): "q"}


def _struct_code(signal: Signal) -> str | None:
    """The struct code reading the signal's raw value directly, if it is byte-aligned."""
    if signal.byte_order != "little_endian" or signal.start % 8:
        return None
    if signal.is_float:
        return _FLOAT_FORMATS[signal.length]
    return _STRUCT_CODES.get((signal.length, bool(signal.is_signed)))


def _decoder_source(message: DbcMessage, signals: tuple[Signal, ...],
                    namespace: dict[str, object]) -> str:
    lines = ["def unpack(data):"]
    raws: dict[int, str] = {}
    # byte-aligned 8/16/32/64-bit signals and floats: one struct.unpack_from for all of them
    aligned = sorted((s.start // 8, i, code) for i, s in enumerate(signals)
                     if (code := _struct_code(s)) is not None)
    if aligned:
        fmt, at = "<", aligned[0][0]
        for byte, i, code in aligned:
            fmt += "x" * (byte - at) + code
            at = byte + signals[i].length // 8
            identity = isinstance(_plain(signals[i].conversion, signals[i]), IdentityConversion)
            raws[i] = f"v{i}" if identity else f"a{i}"  # the value itself needs no line
        namespace["_fields"] = struct.Struct(fmt).unpack_from
        names = ", ".join(raws[i] for _, i, _ in aligned)
        lines.append(f"    {names}, = _fields(data, {aligned[0][0]})")
    rest = [(i, s) for i, s in enumerate(signals) if i not in raws]
    if any(s.byte_order == "little_endian" for _, s in rest):
        lines.append("    word = _from_bytes(data, 'little')")
    if any(s.byte_order == "big_endian" for _, s in rest):
        lines.append("    big = _from_bytes(data, 'big')")
    for i, s in rest:
        mask = f"{(1 << s.length) - 1:#x}"
        if s.byte_order == "little_endian":
            bits = f"((word >> {s.start}) & {mask})"
        else:
            bits = f"((big >> {8 * message.length - _network_bit(s) - s.length}) & {mask})"
        if s.is_float:
            namespace[f"_unpack{i}"] = struct.Struct("<" + _FLOAT_FORMATS[s.length]).unpack
            raws[i] = f"_unpack{i}({bits}.to_bytes({s.length // 8}, 'little'))[0]"
        elif s.is_signed:
            sign = f"{1 << (s.length - 1):#x}"
            raws[i] = f"(({bits} ^ {sign}) - {sign})"
        else:
            raws[i] = bits
    checks: list[str] = []
    for i, s in enumerate(signals):
        conversion = _plain(s.conversion, s)
        if isinstance(conversion, IdentityConversion):
            value = raws[i]
        elif (isinstance(conversion, LinearConversion) and conversion.offset == 0
              and not s.is_float and conversion.scale > 0):
            # an int raw times a positive scale is never -0.0, so `+ 0` would change no bit
            value = f"{raws[i]} * {conversion.scale!r}"
        else:
            value = f"{raws[i]} * {conversion.scale!r} + {conversion.offset!r}"
        if value != f"v{i}":
            lines.append(f"    v{i} = {value}")
        if s.is_float or not 2.0 ** s.length * abs(s.scale) + abs(s.offset) < _LARGE:
            checks += [f"    if not _isfinite(v{i}):", f"        raise _NonFinite({i}, v{i})"]
    values = ", ".join(f"v{i}" for i in range(len(signals)))
    lines += checks  # in DBC order: the first non-finite signal is the one reported
    lines.append(f"    return ({values}{',' if len(signals) == 1 else ''})")
    return "\n".join(lines) + "\n"
