"""A drive's parameter set as a TOML file a person can read, diff and keep in version control
(the console's `dump` and `load`, like moteus_tool's --dump-config / --restore-config).

    # hdcon parameter dump
    table_id = "0x551C"
    [parameters]
    rho1 = 100.0        # N m, 0 .. 500, live, sliding
    law = "deadbeat"    # deadbeat | continuous, locked, task

Values are written as a person types them (numbers in the table's SI unit, enum names, true /
false) and read back through the same checks as `set`. A file is read whole before anything
is written: one bad line and nothing changes."""
from __future__ import annotations

import tomllib
from datetime import datetime, timezone
from pathlib import Path

from .parameters import (ParamSpec, ParamValueError, UnknownParameter, all_params, by_name,
                         format_value, parse_value, range_text, table_id)


class ParameterFileError(ValueError):
    """The file cannot be loaded; the message names the file and the entry."""


def _toml_value(p: ParamSpec, v: float) -> str:
    if p.type == "enum":
        return f'"{format_value(p, v)}"'
    if p.type == "bool":
        return "true" if v else "false"
    if p.is_integer:
        return str(int(v))
    import numpy as np
    text = np.format_float_positional(np.float32(v), unique=True, trim="0")  # shortest f32 text
    return text if any(c in text for c in ".eE") else text + ".0"


def dump_text(values: dict[ParamSpec, float], source: str) -> str:
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    lines = [f"# hdcon parameter dump of {source}, {stamp}",
             "# `load FILE` writes it back (locked parameters only while the drive is IDLE)",
             f'table_id = "0x{table_id():04X}"', "", "[parameters]"]
    width = max(len(p.name) for p in values)
    for p, v in values.items():
        flag = "live" if p.live else "locked"
        text = f"{p.name:<{width}} = {_toml_value(p, v)}"
        lines.append(f"{text:<{width + 16}} # {range_text(p)}, {flag}, {p.group}")
    return "\n".join(lines) + "\n"


def write_dump(path: Path, values: dict[ParamSpec, float], source: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dump_text(values, source))


def read_dump(path: Path) -> tuple[list[tuple[ParamSpec, float]], list[str]]:
    """The (parameter, wire value) pairs of a dump, in table order, and warnings; raises
    ParameterFileError if any entry is not a value the parameter takes."""
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except FileNotFoundError:
        raise ParameterFileError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ParameterFileError(f"{path} is a directory: give the dump file in it "
                                 "(one written by `dump FILE`)") from None
    except OSError as e:
        raise ParameterFileError(f"{path}: cannot be read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise ParameterFileError(f"{path}: not a text file (the byte at offset {e.start} is "
                                 "not UTF-8): a dump is TOML text written by `dump FILE`") from None
    except tomllib.TOMLDecodeError as e:
        raise ParameterFileError(f"{path}: not TOML: {e}") from None
    entries = doc.get("parameters")
    if not isinstance(entries, dict) or not entries:
        raise ParameterFileError(f"{path}: no [parameters] table (write one with `dump FILE`)")
    warnings = []
    if doc.get("table_id") not in (None, f"0x{table_id():04X}"):
        warnings.append(f"{path} was dumped from parameter table {doc['table_id']}, this "
                        f"console has 0x{table_id():04X}: loaded by name")
    problems = []
    pairs = {}
    spelled: dict[ParamSpec, str] = {}     # the name each parameter was given under
    for name, raw in entries.items():
        try:
            p = by_name(name)
            if p in spelled:               # names are read case-blind: RHO1 is rho1
                raise ParamValueError(f"{p.name} is given twice ({spelled[p]!r} and {name!r}): "
                                      "keep one")
            spelled[p] = name
            if p.read_only:
                raise ParamValueError(f"{p.name} is read-only")
            text = ("true" if raw else "false") if isinstance(raw, bool) else str(raw)
            pairs[p] = parse_value(p, text)
        except (UnknownParameter, ParamValueError) as e:
            problems.append(str(e))
    if problems:
        raise ParameterFileError(f"{path}: nothing loaded, {len(problems)} bad "
                                 f"entr{'y' if len(problems) == 1 else 'ies'}: "
                                 + "; ".join(problems))
    missing = [p.name for p in all_params() if not p.read_only and p not in pairs]
    if missing:
        warnings.append(f"{len(missing)} parameters not in the file keep their values: "
                        + ", ".join(missing[:6]) + (" ..." if len(missing) > 6 else ""))
    order = {p: i for i, p in enumerate(all_params())}
    return sorted(pairs.items(), key=lambda kv: order[kv[0]]), warnings
