"""protocol/signals.toml, the one name and unit of every signal, read and checked once.

    from protocol import signals
    signals.unit("force_normal")                 # "N"
    signals.column("tau1")                       # "tau1 [N m]": a CSV header cell
    signals.for_wire("FORCE_MEAS", "fy").name    # "force_y": a decoded frame's signal
    signals.for_record("q", 1).name              # "q2": a hil RunRecord column

Reading it needs tomllib only (no cantools), so the console's one-shot calls stay fast."""
from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

__all__ = ["Signal", "SignalTableError", "UnknownSignal", "SIGNALS_PATH", "load_signals",
           "names", "signal", "unit", "column", "for_wire", "for_record", "wire_name"]

SIGNALS_PATH = Path(__file__).resolve().parent / "signals.toml"
# The units a signal may carry: SI as parameters.toml writes them, and "" for counts and flags.
UNITS = ("", "s", "us", "rad", "rad/s", "rad/s^2", "N", "N m", "m", "m/s", "m/s^2")


class SignalTableError(ValueError):
    """protocol/signals.toml is malformed; the message names the entry."""


class UnknownSignal(KeyError):
    """A name that is not in protocol/signals.toml; the message suggests the closest ones."""

    def __init__(self, name: str, known: list[str] | None = None) -> None:
        known = known if known is not None else names()
        close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        super().__init__(f"no signal {name!r} in protocol/signals.toml{hint}")

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str
    description: str
    wire: tuple[str, ...] = ()        # "MESSAGE.signal" of protocol/hdc.dbc
    record: str | None = None         # RunRecord array, "field" or "field[i]"

    @property
    def column(self) -> str:
        """The CSV header cell: the name and, when it has one, the unit in brackets."""
        return f"{self.name} [{self.unit}]" if self.unit else self.name


def _entry(e: dict, where: str) -> Signal:
    try:
        name, unit_ = str(e["name"]), str(e["unit"])
    except KeyError as missing:
        raise SignalTableError(f"{where}: {missing} is missing") from None
    if not name.isidentifier() or name != name.lower():
        raise SignalTableError(f"{where}: name {name!r} must be a lower-case identifier")
    if unit_ not in UNITS:
        raise SignalTableError(f"{where} ({name}): unit {unit_!r} is not one of {UNITS}")
    wire = tuple(str(w) for w in e.get("wire", ()))
    if any(w.count(".") != 1 for w in wire):
        raise SignalTableError(f"{where} ({name}): wire entries are MESSAGE.signal, got {wire}")
    return Signal(name, unit_, str(e.get("description", "")), wire, e.get("record"))


@lru_cache(maxsize=None)
def load_signals(path: Path = SIGNALS_PATH) -> tuple[Signal, ...]:
    """Every signal, in the table's order; SignalTableError on a malformed table."""
    with open(path, "rb") as f:
        entries = tomllib.load(f).get("signal", [])
    table = tuple(_entry(e, f"{path.name} entry {i + 1}") for i, e in enumerate(entries))
    for attr in ("name", "record"):
        seen: set[object] = set()
        for s in table:
            key = getattr(s, attr)
            if key is not None and key in seen:
                raise SignalTableError(f"{path.name}: {attr} {key!r} is used twice")
            seen.add(key)
    wires = [w for s in table for w in s.wire]
    twice = sorted({w for w in wires if wires.count(w) > 1})
    if twice:
        raise SignalTableError(f"{path.name}: wire {twice[0]!r} is given to two signals")
    return table


def names() -> list[str]:
    return [s.name for s in load_signals()]


def signal(name: str) -> Signal:
    for s in load_signals():
        if s.name == name:
            return s
    raise UnknownSignal(name)


def unit(name: str) -> str:
    return signal(name).unit


def column(name: str) -> str:
    """'name [unit]' (or the bare name of a unitless signal): a header cell of a CSV export."""
    return signal(name).column


@lru_cache(maxsize=None)
def _wire_index() -> dict[str, Signal]:
    return {w: s for s in load_signals() for w in s.wire}


def for_wire(message: str, wire_signal: str) -> Signal | None:
    """The table's signal a DBC signal carries (None for protocol fields: crc, counter, ...)."""
    return _wire_index().get(f"{message}.{wire_signal}")


def wire_name(message: str, wire_signal: str) -> str:
    """The table's name of a DBC signal, or 'MESSAGE.signal' for a protocol field."""
    s = for_wire(message, wire_signal)
    return s.name if s is not None else f"{message}.{wire_signal}"


@lru_cache(maxsize=None)
def _record_index() -> dict[str, Signal]:
    return {s.record: s for s in load_signals() if s.record is not None}


def for_record(field: str, index: int | None = None) -> Signal:
    """The table's signal of a RunRecord array (column `index` of a 2-D one)."""
    key = field if index is None else f"{field}[{index}]"
    s = _record_index().get(key)
    if s is None:
        raise UnknownSignal(key, list(_record_index()))
    return s
