"""The console's view of the drive's parameter table (protocol/parameters.toml): look-up by
name, values people type turned into wire values and back, and the range check the host does
before a value ever goes on the bus (the drive checks again)."""
from __future__ import annotations

import math
import re

from protocol.parameter_table import ParamSpec, f32, load_parameters, table_id

__all__ = ["ParamSpec", "ParamValueError", "UnknownParameter", "by_name", "by_id", "names",
           "did_you_mean",
           "parse_number", "parse_value", "format_value", "range_text", "table_id", "all_params"]

_TRUE = {"1", "true", "on", "yes"}
_FALSE = {"0", "false", "off", "no"}
# A number as people type it in a shell or a TOML file: ASCII digits, an optional sign, point
# and exponent. Python's float() also takes "8_0", full-width or Arabic-Indic digits, "nan"
# and "infinity"; none of those is what a person means by a parameter value.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
F32_MAX = 3.4028234663852886e38      # the largest finite float32: what a value travels as


def did_you_mean(word: str, known: list[str], n: int = 3) -> list[str]:
    """The known words closest to a mistyped one, as a shell's "did you mean": the near
    spellings (difflib), then the names that contain it."""
    import difflib
    key = word.lower()
    close = difflib.get_close_matches(key, known, n=n, cutoff=0.6)
    close += [k for k in known if key and key in k and k not in close]
    return close[:n]


class UnknownParameter(KeyError):
    def __init__(self, name: str) -> None:
        close = did_you_mean(name, names(), 5)
        hint = f"; did you mean {', '.join(close)}?" if close else "; `list` shows them all"
        super().__init__(f"no parameter {name!r}{hint}")

    def __str__(self) -> str:
        return str(self.args[0])


class ParamValueError(ValueError):
    """A value the parameter does not take; the message gives what it takes."""


def all_params() -> tuple[ParamSpec, ...]:
    return load_parameters()


def names() -> list[str]:
    return [p.name for p in load_parameters()]


def by_name(name: str) -> ParamSpec:
    key = name.lower()           # names are lower case; RHO1 is rho1
    for p in load_parameters():
        if p.name == key:
            return p
    raise UnknownParameter(name)


def by_id(pid: int) -> ParamSpec | None:
    for p in load_parameters():
        if p.id == pid:
            return p
    return None



def range_text(p: ParamSpec) -> str:
    if p.read_only:
        return "read-only"
    if p.type == "enum":
        return " | ".join(name for name, _ in p.choices)
    if p.type == "bool":
        return "true | false"
    unit = f" {p.unit}" if p.unit else ""
    return f"{p.min:g} .. {p.max:g}{unit}"


def parse_number(text: str) -> float | None:
    """The value of a plain decimal number (ASCII digits, sign, point, exponent), else None."""
    t = text.strip()
    return float(t) if _NUMBER.fullmatch(t) else None


def parse_value(p: ParamSpec, text: str) -> float:
    """The wire value of what a person typed: a number, with or without a unit (`10ms`,
    `50 N m`: converted to the parameter's unit, another dimension refused), an enum name,
    true/false (on/off, yes/no, 1/0 too)."""
    from .units import UnitError, to_unit
    t = text.strip()
    if p.read_only:
        raise ParamValueError(f"{p.name} is read-only")
    if p.type == "enum":
        for name, v in p.choices:
            if t.lower() == name:
                return float(v)
        close = did_you_mean(t, [c for c, _ in p.choices], 2)
        hint = f" (did you mean {' or '.join(close)}?)" if close else ""
        raise ParamValueError(f"{p.name} takes {range_text(p)}, not {text!r}{hint}")
    if p.type == "bool":
        if t.lower() in _TRUE:
            return 1.0
        if t.lower() in _FALSE:
            return 0.0
        raise ParamValueError(f"{p.name} takes true or false, not {text!r}")
    try:
        v = to_unit(t, p.unit)
    except UnitError as e:
        raise ParamValueError(f"{p.name}: {e}") from None
    if v is None:
        raise ParamValueError(f"{p.name} takes a number in {range_text(p)} (digits 0-9, "
                              f"optional sign, point and exponent, and a unit if you like), "
                              f"not {text!r}")
    if not math.isfinite(v) or abs(v) > F32_MAX:
        # refused before the float32 rounding, which cannot hold it (1e39)
        raise ParamValueError(f"{p.name} = {t} is out of range: {range_text(p)}")
    if p.is_integer and v != int(v):
        raise ParamValueError(f"{p.name} is a whole number ({range_text(p)}), not {text!r}")
    v = f32(v)
    if not p.min <= v <= p.max:
        raise ParamValueError(f"{p.name} = {text} is out of range: {range_text(p)}")
    return v


def format_value(p: ParamSpec, v: float) -> str:
    if p.name == "param_table_id":   # a CRC: shown as the banner and the README show it
        return f"0x{int(v):04X}"
    if p.type == "enum":
        return p.choice_name(v) or f"?{v:g}"
    if p.type == "bool":
        return "true" if v else "false"
    if p.is_integer:
        return str(int(v))
    return f"{v:.6g}"
