"""Values with a unit as people type them at the console: `10ms`, `50Nm`, `50 N m`, `0.2 m/s`.

    to_unit("10ms", "s")            # 0.01
    to_unit("50 N m", "N m")        # 50.0
    to_unit("5 N", "s")             # UnitMismatch: ... a force, not a time

The units are the ones protocol/parameters.toml and protocol/signals.toml write (SI, "N m",
"N s/m", "1/s^2", "kg m^2", ...), with the prefixes people use on them (ms, us, mm, cm, kN,
mN, g) and deg for angles. A unit is a product of symbols with optional integer powers, and
at most one "/" (everything after it divides); "Nm" is N m, as motor data sheets write it.

Only this small set is needed, and the console's one-shot calls must stay fast: a units
library (pint) costs more to import than the rest of a `get`."""
from __future__ import annotations

import math
import re

__all__ = ["UnitError", "UnitMismatch", "split_unit", "to_unit", "dimension_words"]

# base dimensions: time, length, mass, angle, and the counted units of the supervision limits
_DIMS = ("s", "m", "kg", "rad", "cycles", "frames")
Dim = tuple[int, ...]


def _dim(**powers: int) -> Dim:
    return tuple(powers.get(d, 0) for d in _DIMS)


# symbol -> (factor to SI, dimension)
_SYMBOLS: dict[str, tuple[float, Dim]] = {
    "s": (1.0, _dim(s=1)),
    "min": (60.0, _dim(s=1)),
    "h": (3600.0, _dim(s=1)),
    "Hz": (1.0, _dim(s=-1)),
    "m": (1.0, _dim(m=1)),
    "g": (1e-3, _dim(kg=1)),
    "N": (1.0, _dim(kg=1, m=1, s=-2)),
    "Nm": (1.0, _dim(kg=1, m=2, s=-2)),
    "rad": (1.0, _dim(rad=1)),
    "deg": (math.pi / 180.0, _dim(rad=1)),
    "cycles": (1.0, _dim(cycles=1)),
    "cycle": (1.0, _dim(cycles=1)),
    "frames": (1.0, _dim(frames=1)),
    "frame": (1.0, _dim(frames=1)),
}
_PREFIXES = {"n": 1e-9, "u": 1e-6, "\u00b5": 1e-6, "m": 1e-3, "c": 1e-2, "k": 1e3, "M": 1e6}
_PREFIXABLE = ("s", "m", "g", "N", "Nm", "Hz")
# What a dimension is called, for the refusal of a wrong one.
_WORDS: dict[Dim, str] = {
    _dim(): "a plain number",
    _dim(s=1): "a time",
    _dim(s=-1): "a rate (1/s)",
    _dim(s=-2): "1/s^2",
    _dim(m=1): "a length",
    _dim(m=2): "an area",
    _dim(kg=1): "a mass",
    _dim(kg=1, m=1, s=-2): "a force",
    _dim(kg=1, m=2, s=-2): "a torque",
    _dim(m=1, s=-1): "a speed",
    _dim(m=1, s=-2): "an acceleration",
    _dim(rad=1): "an angle",
    _dim(rad=1, s=-1): "an angular rate",
    _dim(rad=1, s=-2): "an angular acceleration",
    _dim(kg=1, s=-2): "a stiffness",
    _dim(kg=1, s=-1): "a damping",
    _dim(kg=1, m=1, s=-1): "an impulse",
    _dim(kg=1, m=2): "an inertia",
    _dim(cycles=1): "a number of cycles",
    _dim(frames=1): "a number of frames",
}
_NUMBER = re.compile(r"\s*([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)(.*)", re.S)
_TERM = re.compile(r"([A-Za-z\u00b5]+)(?:\^([+-]?[0-9]+))?")


class UnitError(ValueError):
    """A unit that cannot be read; the message says what is understood."""


class UnitMismatch(UnitError):
    """A unit of another dimension than the quantity's."""


def _symbol(sym: str) -> tuple[float, Dim]:
    if sym in _SYMBOLS:
        return _SYMBOLS[sym]
    if len(sym) > 1 and sym[0] in _PREFIXES and sym[1:] in _PREFIXABLE:
        factor, dim = _SYMBOLS[sym[1:]]
        return _PREFIXES[sym[0]] * factor, dim
    raise UnitError(f"unknown unit {sym!r} (known: s, ms, us, min, Hz, m, mm, cm, kg, g, N, "
                    "kN, mN, N m or Nm, rad, deg, cycles, frames, with ^powers and one /)")


def _product(text: str, sign: int, factor: float, dim: list[int]) -> float:
    for word in text.replace("*", " ").replace("\u00b7", " ").split():
        if word == "1":
            continue
        m = _TERM.fullmatch(word)
        if m is None:
            raise UnitError(f"cannot read {word!r} as a unit (write e.g. N m, m/s^2, 1/s)")
        f, d = _symbol(m.group(1))
        power = sign * int(m.group(2) or 1)
        factor *= f ** power
        for i, x in enumerate(d):
            dim[i] += x * power
    return factor


def parse_unit(text: str) -> tuple[float, Dim]:
    """The factor to SI and the dimension of a unit text ('' is a plain number)."""
    num, slash, den = text.strip().partition("/")
    if "/" in den:
        raise UnitError(f"{text!r}: one / at most (N s/m, 1/s^2)")
    if slash and not den.strip():
        raise UnitError(f"{text!r}: nothing after the /")
    dim = [0] * len(_DIMS)
    factor = _product(num, 1, 1.0, dim)
    factor = _product(den, -1, factor, dim)
    return factor, tuple(dim)


def split_unit(text: str) -> tuple[float, str] | None:
    """(number, unit text) of '10ms', '50 N m', '-3'; None when it does not start with a plain
    number (ASCII digits, sign, point, exponent), or when what is stuck to the number is no
    unit ('8_0', '0x50': a mistyped number, not a number with a unit)."""
    m = _NUMBER.fullmatch(text)
    if m is None:
        return None
    value, rest = float(m.group(1)), m.group(2)
    if rest and not rest[0].isspace():
        try:
            parse_unit(rest)
        except UnitError:
            return None
    return value, rest.strip()


def dimension_words(unit: str) -> str:
    """What a unit measures, in words ('a time', 'a torque'), or the unit itself."""
    try:
        return _WORDS.get(parse_unit(unit)[1], unit)
    except UnitError:
        return unit


def to_unit(text: str, unit: str) -> float | None:
    """The value of `text` (a number, with or without a unit) in `unit`; None when `text` is
    no number. UnitMismatch when its unit measures something else than `unit`."""
    parts = split_unit(text)
    if parts is None:
        return None
    value, typed = parts
    if not typed:
        return value                   # a bare number is in the quantity's own unit
    f_typed, d_typed = parse_unit(typed)
    f_unit, d_unit = parse_unit(unit)
    if d_typed != d_unit:
        want = f"{unit} ({dimension_words(unit)})" if unit else "a plain number, no unit"
        raise UnitMismatch(f"{typed!r} is {dimension_words(typed)}; this takes {want}")
    return value * f_typed / f_unit
