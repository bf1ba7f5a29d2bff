"""protocol/parameters.toml, trace.toml and faults.toml, read and checked once for every user:
the C generator (protocol/generate_params.py), the console (host/parameters.py, the monitor) and
the tests.

A malformed table raises TableError naming the entry and the problem, so a bad edit fails at
generation time, not on the drive."""
from __future__ import annotations

import binascii
import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

PROTOCOL_DIR = Path(__file__).resolve().parent
PARAMETERS_PATH = PROTOCOL_DIR / "parameters.toml"
TRACE_PATH = PROTOCOL_DIR / "trace.toml"
FAULTS_PATH = PROTOCOL_DIR / "faults.toml"
FAULT_BITS = 16          # DRIVE_STATUS.fault_bits is a 16-bit word

TYPES = ("f32", "u16", "u8", "bool", "enum")
INTEGER_LIMITS = {"u16": (0, 65535), "u8": (0, 255)}
MAX_TRACE_SIGNALS = 64  # HDC_TRACE_MAX_SIGNALS in firmware/drive/trace.h


class TableError(ValueError):
    """protocol/parameters.toml, trace.toml or faults.toml is malformed."""


@dataclass(frozen=True)
class ParamSpec:
    id: int
    name: str
    field: str
    type: str
    unit: str
    min: float
    max: float
    default: float           # wire value (enums and bools as numbers)
    live: bool
    read_only: bool
    group: str
    description: str
    ctype: str | None = None
    choices: tuple[tuple[str, int], ...] = ()

    @property
    def is_integer(self) -> bool:
        return self.type != "f32"

    def choice_name(self, value: float) -> str | None:
        for name, v in self.choices:
            if v == value:
                return name
        return None


@dataclass(frozen=True)
class TraceSignal:
    index: int
    name: str
    unit: str
    description: str


def f32(x: float) -> float:
    """x rounded to the float32 it travels as."""
    import struct
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _param(entry: dict, where: str) -> ParamSpec:
    try:
        pid, name, typ = int(entry["id"]), str(entry["name"]), str(entry["type"])
    except KeyError as e:
        raise TableError(f"{where}: missing key {e}") from None
    where = f"{where} ({name})"
    if typ not in TYPES:
        raise TableError(f"{where}: type {typ!r} is not one of {TYPES}")
    if not 0 <= pid <= 0xFF:
        raise TableError(f"{where}: id {pid} does not fit PARAM_REQUEST.param_id (8 bits, "
                         "protocol/hdc.dbc): use a free id in 0..255")
    read_only = bool(entry.get("read_only", False))
    field = str(entry.get("field", ""))
    if not read_only and not (field.startswith("cfg.") or field.startswith("limits.")):
        raise TableError(f"{where}: field must be cfg.<...> or limits.<...>, not {field!r}")
    choices: tuple[tuple[str, int], ...] = ()
    default = entry.get("default")
    if typ == "enum":
        raw = entry.get("choices")
        if not raw or not entry.get("ctype"):
            raise TableError(f"{where}: an enum needs ctype and choices")
        choices = tuple(sorted(((str(k), int(v)) for k, v in raw.items()), key=lambda c: c[1]))
        values = [v for _, v in choices]
        if values != list(range(values[0], values[0] + len(values))):
            raise TableError(f"{where}: enum values must be contiguous, got {values}")
        lo, hi = float(values[0]), float(values[-1])
        if str(default) not in dict(choices):
            raise TableError(f"{where}: default {default!r} is not one of {[c for c, _ in choices]}")
        default = float(dict(choices)[str(default)])
    elif typ == "bool":
        lo, hi = 0.0, 1.0
        if not isinstance(default, bool):
            raise TableError(f"{where}: a bool default must be true or false")
        default = 1.0 if default else 0.0
    else:
        try:
            lo, hi, default = float(entry["min"]), float(entry["max"]), float(default)
        except (KeyError, TypeError):
            raise TableError(f"{where}: needs numeric min, max and default") from None
        if typ in INTEGER_LIMITS:
            tlo, thi = INTEGER_LIMITS[typ]
            if not all(v == int(v) for v in (lo, hi, default)) or lo < tlo or hi > thi:
                raise TableError(f"{where}: {typ} min/max/default must be whole and in [{tlo}, {thi}]")
    if not all(math.isfinite(v) for v in (lo, hi, default)) or not lo <= default <= hi:
        raise TableError(f"{where}: default {default} outside [{lo}, {hi}]")
    return ParamSpec(id=pid, name=name, field=field, type=typ, unit=str(entry.get("unit", "")),
                     min=f32(lo), max=f32(hi), default=f32(default), live=bool(entry["live"]),
                     read_only=read_only, group=str(entry.get("group", "")),
                     description=str(entry.get("description", "")),
                     ctype=entry.get("ctype"), choices=choices)


def _no_duplicates(path: Path, what: str, items: list, attrs: tuple[str, ...]) -> None:
    """Each of attrs unique over items, or TableError naming the value used twice."""
    for attr in attrs:
        seen: set = set()
        for item in items:
            key = getattr(item, attr)
            if key in seen:
                raise TableError(f"{path.name}: {what} {attr} {key!r} is used twice")
            seen.add(key)


@lru_cache(maxsize=None)
def load_parameters(path: Path = PARAMETERS_PATH) -> tuple[ParamSpec, ...]:
    """Every parameter, sorted by id; raises TableError on a malformed table."""
    with open(path, "rb") as f:
        entries = tomllib.load(f).get("param", [])
    params = [_param(e, f"{path.name} entry {i + 1}") for i, e in enumerate(entries)]
    _no_duplicates(path, "parameter", params, ("id", "name"))
    return tuple(sorted(params, key=lambda p: p.id))


@lru_cache(maxsize=None)
def load_trace_signals(path: Path = TRACE_PATH) -> tuple[TraceSignal, ...]:
    """The drive's trace signals in index order; each name is one of protocol/signals.toml,
    which gives its unit (a unit in trace.toml itself would be a second definition)."""
    from protocol.signals import UnknownSignal, signal
    with open(path, "rb") as f:
        entries = tomllib.load(f).get("signal", [])
    out = []
    for i, e in enumerate(entries):
        if "unit" in e:
            raise TableError(f"{path.name} entry {i + 1} ({e.get('name')}): no unit here; "
                             "protocol/signals.toml gives every signal's unit")
        try:
            unit = signal(str(e["name"])).unit
        except UnknownSignal as exc:
            raise TableError(f"{path.name} entry {i + 1}: {exc}; add it there first") from None
        out.append(TraceSignal(i, str(e["name"]), unit, str(e.get("description", ""))))
    signals = tuple(out)
    if len(signals) > MAX_TRACE_SIGNALS:
        raise TableError(f"{path.name}: {len(signals)} signals, the drive takes {MAX_TRACE_SIGNALS}")
    _no_duplicates(path, "signal", list(signals), ("name",))
    return signals


@dataclass(frozen=True)
class FaultSpec:
    bit: int         # bit number in DRIVE_STATUS.fault_bits
    name: str        # HDC_FAULT_<name> in C
    meaning: str
    check: str       # what a person should look at before clearing it

    @property
    def mask(self) -> int:
        return 1 << self.bit


@lru_cache(maxsize=None)
def load_faults(path: Path = FAULTS_PATH) -> tuple[FaultSpec, ...]:
    """Every fault bit, sorted by bit; raises TableError on a malformed table."""
    with open(path, "rb") as f:
        entries = tomllib.load(f).get("fault", [])
    faults = []
    for i, e in enumerate(entries):
        where = f"{path.name} entry {i + 1}"
        try:
            fault = FaultSpec(int(e["bit"]), str(e["name"]), str(e["meaning"]), str(e["check"]))
        except KeyError as missing:
            raise TableError(f"{where}: {missing} is missing") from None
        except (TypeError, ValueError):
            raise TableError(f"{where}: bit must be a whole number, got {e['bit']!r}") from None
        if not 0 <= fault.bit < FAULT_BITS:
            raise TableError(f"{where}: bit {fault.bit} is outside 0..{FAULT_BITS - 1}")
        if not fault.name.isidentifier() or fault.name != fault.name.upper():
            raise TableError(f"{where}: name {fault.name!r} must be an UPPER_CASE identifier")
        faults.append(fault)
    _no_duplicates(path, "fault", faults, ("bit", "name"))
    return tuple(sorted(faults, key=lambda f: f.bit))


def table_id(params: tuple[ParamSpec, ...] | None = None) -> int:
    """CRC-16/CCITT-FALSE of what the wire depends on (ids, names, types, ranges, defaults,
    flags): the drive reports it as param_table_id, so a console with another table notices."""
    params = load_parameters() if params is None else params
    text = "".join(f"{p.id}:{p.name}:{p.type}:{p.min!r}:{p.max!r}:{p.default!r}:"
                   f"{int(p.live)}:{int(p.read_only)}\n" for p in params)
    return binascii.crc_hqx(text.encode(), 0xFFFF)
