"""The console's side of the drive's trace buffer: its arguments, checked before anything is
sent (so a typo never arms a wrong trigger), and a downloaded capture written as CSV or a plot.

The ranges are the wire's (protocol/hdc.dbc TRACE_CONFIG / TRACE_TRIGGER) and the drive's."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from protocol.parameter_table import load_trace_signals

from .parameters import parse_number

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .drive_client import TraceCapture

# Numbers are read as `set` reads them (host.parameters.parse_number): ASCII digits, an optional
# sign, point and exponent. int() and float() also take "8_0", full-width or other Unicode
# digits and surrounding blanks, which are not what a person means by a level or a count.
_WHOLE = re.compile(r"[+-]?[0-9]+")

MAX_CHANNELS = 4
DECIMATION = (1, 1000)          # TRACE_CONFIG.decimation
PRETRIGGER_PCT = (0, 99)        # TRACE_TRIGGER.pretrigger
LEVEL_MODES = ("rising", "falling", "step")   # take a signal and a level (or a step size)
MODES = ("immediate", *LEVEL_MODES, "fault")

SETUP_USAGE = "trace setup SIG [SIG..] [--decimation N]   (1 to 4 signals; `trace signals`)"
ARM_USAGE = ("trace arm [immediate | rising SIG LEVEL | falling SIG LEVEL | step SIG SIZE | fault]"
             " [--pre PERCENT]")


class TraceUsage(ValueError):
    """A trace command's arguments are wrong; the message says how they go."""


@dataclass(frozen=True)
class Setup:
    signals: tuple[str, ...]
    decimation: int


@dataclass(frozen=True)
class Trigger:
    mode: str                # IMMEDIATE, RISING, ... (the DBC's names)
    source: str | None
    level: float
    pretrigger_pct: int


def _option(args: list[str], flag: str, lo: int, hi: int, default: int, usage: str) -> int:
    if flag not in args:
        return default
    i = args.index(flag)
    if i + 1 >= len(args):
        raise TraceUsage(f"{flag} needs a number: {usage}")
    text = args[i + 1]
    del args[i:i + 2]
    if not _WHOLE.fullmatch(text):
        raise TraceUsage(f"{flag} {text!r} is not a whole number ({lo} .. {hi}, digits 0-9)")
    value = int(text)
    if not lo <= value <= hi:
        raise TraceUsage(f"{flag} {value} is outside {lo} .. {hi}")
    return value


def _signal(name: str) -> str:
    known = [s.name for s in load_trace_signals()]
    if name not in known:
        close = [k for k in known if name.lower() in k or k.startswith(name[:3].lower())]
        hint = f" (did you mean {', '.join(close[:3])}?)" if close else ""
        raise TraceUsage(f"no trace signal {name!r}{hint}; `trace signals` lists them")
    return name


def parse_setup(args: list[str]) -> Setup:
    rest = list(args)
    dec = _option(rest, "--decimation", *DECIMATION, 1, SETUP_USAGE)
    if not 1 <= len(rest) <= MAX_CHANNELS:
        raise TraceUsage(f"{len(rest)} signals: {SETUP_USAGE}")
    signals = tuple(_signal(s) for s in rest)
    twice = sorted({s for s in signals if signals.count(s) > 1})
    if twice:
        raise TraceUsage(f"{', '.join(twice)} given twice: each channel records another signal")
    return Setup(signals, dec)


def parse_trigger(args: list[str]) -> Trigger:
    rest = list(args)
    pre = _option(rest, "--pre", *PRETRIGGER_PCT, 0, ARM_USAGE)
    mode = (rest[0] if rest else "immediate").lower()
    if mode not in MODES:
        raise TraceUsage(f"trigger {mode!r}: {ARM_USAGE}")
    if mode in LEVEL_MODES:
        what = "SIZE" if mode == "step" else "LEVEL"
        if len(rest) != 3:
            raise TraceUsage(f"`trace arm {mode}` needs SIG and {what}: {ARM_USAGE}")
        source = _signal(rest[1])
        parsed = parse_number(rest[2]) if rest[2] == rest[2].strip() else None
        if parsed is None:
            raise TraceUsage(f"{what} {rest[2]!r} is not a number (digits 0-9, optional sign, "
                             "point and exponent)")
        level = parsed
        if not math.isfinite(level) or (mode == "step" and level <= 0.0):
            raise TraceUsage(f"{what} {rest[2]} must be a finite number"
                             + (" > 0 (a step of either sign)" if mode == "step" else ""))
        return Trigger(mode.upper(), source, level, pre)
    if len(rest) > 1:
        raise TraceUsage(f"`trace arm {mode}` takes no signal or level: {ARM_USAGE}")
    if mode == "immediate" and pre:
        raise TraceUsage("an immediate capture has no history before it: --pre needs a trigger "
                         "(rising, falling, step or fault)")
    return Trigger(mode.upper(), None, 0.0, pre)


def output_kind(path: Path) -> str:
    """'csv' or an image format matplotlib writes; raises TraceUsage before any download."""
    suffix = path.suffix.lower().lstrip(".")
    if suffix == "csv":
        return "csv"
    from matplotlib.figure import Figure
    formats = Figure().canvas.get_supported_filetypes()
    if suffix not in formats:
        raise TraceUsage(f"{path}: write a capture as .csv or an image "
                         f"({', '.join('.' + f for f in sorted(formats))})")
    return suffix


def trigger_text(trigger: Trigger | None, unit: str = "") -> str:
    """The trigger in words, for a title: `step of 5 N on force_desired, 20 % before it`."""
    if trigger is None:
        return "trigger not known to this console (armed elsewhere)"
    u = f" {unit}" if unit else ""
    what = {"IMMEDIATE": "immediate (no trigger)", "FAULT": "on a fault",
            "RISING": f"{trigger.source} rising through {trigger.level:g}{u}",
            "FALLING": f"{trigger.source} falling through {trigger.level:g}{u}",
            "STEP": f"a step of {trigger.level:g}{u} on {trigger.source}"}[trigger.mode]
    return what + (f", {trigger.pretrigger_pct} % before it" if trigger.pretrigger_pct else "")


def capture_figure(cap: TraceCapture, trigger: Trigger | None = None) -> Figure:
    """The capture as a matplotlib Figure: one panel per unit (signals of one unit share a
    panel, as F and F_d), each labelled with its signals' unit; the trigger instant marked
    on every panel, a level trigger's level on its signal's panel; a title that says what
    was captured and on what trigger."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    units = list(dict.fromkeys(cap.units))          # panel order: first appearance
    fig = Figure(figsize=(9, 1.0 + 2.4 * len(units)), dpi=90)
    axes = fig.subplots(len(units), 1, sharex=True, squeeze=False)[:, 0]
    source_unit = next((u for n, u in zip(cap.signals, cap.units)
                        if trigger is not None and n == trigger.source), "")
    for ax, unit in zip(axes, units):
        names = [n for n, u in zip(cap.signals, cap.units) if u == unit]
        for name, u, col in zip(cap.signals, cap.units, cap.values.T):
            if u == unit:
                ax.plot(cap.t * 1e3, col, lw=0.9, label=name)
        ax.axvline(0.0, color="r", lw=0.8, ls="--", label="trigger (t = 0)")
        if trigger is not None and trigger.mode in ("RISING", "FALLING") \
                and trigger.source in names:
            ax.axhline(trigger.level, color="r", lw=0.6, ls=":",
                       label=f"trigger level {trigger.level:g} {unit}".rstrip())
        ax.set_ylabel(f"{', '.join(names)} [{unit or '-'}]", fontsize=9)
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time from the trigger [ms]")
    period_ms = cap.decimation * cap.joint_period * 1e3
    fig.suptitle(f"trace of {', '.join(cap.signals)}: {cap.values.shape[0]} samples every "
                 f"{period_ms:g} ms\ntrigger: {trigger_text(trigger, source_unit)}",
                 fontsize=10)
    fig.tight_layout()
    return fig


def write_capture(cap: TraceCapture, path: Path, trigger: Trigger | None = None) -> None:
    """The capture written as CSV (a header of `t [s]` and each
    signal's `name [unit]`) or as the image of capture_figure; trigger: what was armed."""
    import numpy as np
    kind = output_kind(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "csv":
        cells = ["t [s]"] + [f"{n} [{u}]" if u else n for n, u in zip(cap.signals, cap.units)]
        np.savetxt(path, np.column_stack([cap.t, cap.values]), delimiter=",",
                   header=",".join(cells), comments="")
        return
    fig = capture_figure(cap, trigger)
    fig.savefig(path, format=kind)
