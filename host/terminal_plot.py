"""Plots for a terminal as plain strings: pure functions, no curses, so that a console can
redraw them in place with ANSI cursor codes.

    lines = plot([force_history], width=60, height=8, reference=f_d_history)
    sparkline(force_history, 40)

``plot`` draws into a fixed ``width`` x ``height`` character grid (every line exactly ``width``
characters, ``height`` lines): a y-axis with the max label on the top row, the min label on
the bottom row and the middle value on the middle row, then the plot area. In braille mode a
character cell holds 2 x 4 dots, in block mode 1 x 2 (half blocks). The samples of a series are
spread evenly over the dot columns (the first at the left edge, the last at the right edge) and
consecutive samples are joined by a line, so a max or a min is never lost. The y range is the
min/max of all the series and the reference unless given; values outside a given range are
clipped to the edge, NaN and inf are gaps. The reference (a number or a series) is drawn as
``REFERENCE_CHAR`` in the cells that hold no data dot. Given ``ticks`` (values in the range),
the y labels are those values, on the rows they fall on, instead of max / middle / min.

``strip_chart`` is what a live view draws: a legend with the unit, the plot on a y range of
round steps that is never narrower than the signal's ``min_span`` (sensor noise of a few mN
must not fill the screen as if it were a step), and a time axis in seconds, 0 = now, over a
fixed window of ``capacity`` samples (the newest at the right edge, whatever has come so far).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

__all__ = ["plot", "sparkline", "strip_chart", "Trace", "y_axis", "tick_text", "REFERENCE_CHAR",
           "SPARK_CHARS", "DATA_MARK"]

BRAILLE_BASE = 0x2800
# dot bit of braille cell position (column 0..1, row 0..3)
_BRAILLE_BITS = ((0x01, 0x02, 0x04, 0x40), (0x08, 0x10, 0x20, 0x80))
REFERENCE_CHAR = "\u2508"   # light quadruple dash
SPARK_CHARS = "\u2581\u2582\u2583\u2584\u2585\u2586\u2587\u2588"
DATA_MARK = "\u2824\u2824"      # two braille cells of a level line: the legend's sample of data
NICE_STEPS = (1.0, 2.0, 2.5, 5.0)   # axis steps: these times a power of ten
Mode = Literal["braille", "block"]


def _finite(x: float) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _label(x: float) -> str:
    return f"{x:.4g}"


def _points(values: Sequence[float], n_cols: int) -> list[tuple[int, float | None]]:
    """(dot column, value) of every sample, spread over n_cols dot columns."""
    n = len(values)
    if n == 0:
        return []
    if n == 1:
        return [(n_cols - 1, values[0] if _finite(values[0]) else None)]
    return [(round(i * (n_cols - 1) / (n - 1)), v if _finite(v) else None)
            for i, v in enumerate(values)]


def plot(series: Sequence[Sequence[float]], width: int, height: int, *,
         reference: float | Sequence[float] | None = None, y_min: float | None = None,
         y_max: float | None = None, mode: Mode = "braille",
         ticks: Sequence[float] | None = None, label_width: int = 0) -> list[str]:
    """Render the series into `height` lines of exactly `width` characters (see module doc);
    label_width: the least width of the y labels (charts stacked one above another line up)."""
    if height < 2:
        raise ValueError(f"height = {height}: a plot needs at least 2 rows (max and min label)")
    if mode not in ("braille", "block"):
        raise ValueError(f"mode = {mode!r}: use 'braille' or 'block'")
    ref_series: Sequence[float] | None
    if reference is None:
        ref_series = None
    elif isinstance(reference, (int, float)):
        ref_series = [float(reference)]
    else:
        ref_series = list(reference)
    data = [v for s in series for v in s if _finite(v)]
    data += [v for v in (ref_series or []) if _finite(v)]
    lo = y_min if y_min is not None else (min(data) if data else 0.0)
    hi = y_max if y_max is not None else (max(data) if data else 1.0)
    if hi < lo:
        raise ValueError(f"y_max = {hi} is below y_min = {lo}")
    if hi == lo:   # a flat line sits in the middle
        pad = abs(hi) * 0.5 if hi else 1.0
        lo, hi = lo - pad, hi + pad

    if ticks:
        step = min((abs(b - a) for a, b in zip(ticks, ticks[1:]) if b != a), default=hi - lo)
        labels = {round((hi - v) / (hi - lo) * (height - 1)): tick_text(v, step)
                  for v in ticks if lo <= v <= hi}
    else:
        labels = {0: _label(hi), height - 1: _label(lo)}
        if height >= 3:
            labels[(height - 1) // 2] = _label(hi - (hi - lo) * ((height - 1) // 2)
                                               / (height - 1))
    lw = max([label_width] + [len(s) for s in labels.values()])
    cols = width - lw - 2
    if cols < 1:
        raise ValueError(f"width = {width} leaves no room for the plot beside {lw}-character "
                         "labels")
    sub_x, sub_y = (2, 4) if mode == "braille" else (1, 2)
    dots_x, dots_y = cols * sub_x, height * sub_y

    def row_of(v: float) -> int:
        v = min(max(v, lo), hi)
        return round((hi - v) / (hi - lo) * (dots_y - 1))

    dots: set[tuple[int, int]] = set()
    for s in series:
        prev: tuple[int, int] | None = None
        for x, v in _points(list(s), dots_x):
            if v is None:
                prev = None
                continue
            p = (x, row_of(v))
            if prev is None:
                dots.add(p)
            else:   # join to the previous sample
                steps = max(abs(p[0] - prev[0]), abs(p[1] - prev[1]), 1)
                for k in range(steps + 1):
                    dots.add((round(prev[0] + (p[0] - prev[0]) * k / steps),
                              round(prev[1] + (p[1] - prev[1]) * k / steps)))
            prev = p

    ref_cells: set[tuple[int, int]] = set()   # (char column, char row)
    if ref_series:
        if len(ref_series) == 1:
            pts = [(x, ref_series[0]) for x in range(dots_x)]
        else:
            pts = [(x, v) for x, v in _points(ref_series, dots_x) if v is not None]
        for x, v in pts:
            if _finite(v) and lo <= v <= hi:
                ref_cells.add((x // sub_x, row_of(v) // sub_y))

    grid: list[list[int]] = [[0] * cols for _ in range(height)]
    for x, y in dots:
        c, r = x // sub_x, y // sub_y
        if mode == "braille":
            grid[r][c] |= _BRAILLE_BITS[x % 2][y % 4]
        else:
            grid[r][c] |= 1 << (y % 2)   # bit 0 upper half, bit 1 lower half
    block = {0: " ", 1: "\u2580", 2: "\u2584", 3: "\u2588"}
    lines = []
    for r in range(height):
        chars = []
        for c in range(cols):
            bits = grid[r][c]
            if bits == 0:
                chars.append(REFERENCE_CHAR if (c, r) in ref_cells else " ")
            elif mode == "braille":
                chars.append(chr(BRAILLE_BASE + bits))
            else:
                chars.append(block[bits])
        axis = "\u2524" if r in labels else "\u2502"
        lines.append(f"{labels.get(r, ''):>{lw}} {axis}" + "".join(chars))
    return lines


def sparkline(values: Sequence[float], width: int, *, y_min: float | None = None,
              y_max: float | None = None) -> str:
    """One line of exactly `width` characters: the last `width` values (older ones dropped),
    right-aligned, lowest as the lowest block, highest as the full block; NaN is a space."""
    if width < 1:
        raise ValueError(f"width = {width}: must be at least 1")
    vals = list(values)[-width:]
    finite = [v for v in vals if _finite(v)]
    if not finite:
        return " " * width
    lo = y_min if y_min is not None else min(finite)
    hi = y_max if y_max is not None else max(finite)
    top = len(SPARK_CHARS) - 1
    out = []
    for v in vals:
        if not _finite(v):
            out.append(" ")
        elif hi <= lo:
            out.append(SPARK_CHARS[0])
        else:
            level = round((min(max(v, lo), hi) - lo) / (hi - lo) * top)
            out.append(SPARK_CHARS[level])
    return "".join(out).rjust(width)


# ----------------------------------------------------------------------------- strip charts
def _decimals(step: float) -> int:
    """Decimals that write every multiple of `step` exactly (0.25 -> 2, 5 -> 0)."""
    for d in range(7):
        scaled = step * 10 ** d
        if abs(scaled - round(scaled)) < 1e-6 * max(1.0, scaled):
            return d
    return 6


def tick_text(value: float, step: float) -> str:
    """An axis label: `value` with the decimals its step needs, never "-0"."""
    if abs(value) < abs(step) * 1e-6:
        value = 0.0
    return f"{value:.{_decimals(abs(step))}f}"


def y_axis(lo: float | None, hi: float | None, min_span: float, intervals: int
           ) -> tuple[float, float, float]:
    """(bottom, top, step) of a y axis of `intervals` round steps (1, 2, 2.5 or 5 x 10^n) that
    holds lo .. hi and spans at least `min_span`, centred on the data when they span less.
    lo = hi = None (no data yet) centres it on 0."""
    if not (min_span > 0 and math.isfinite(min_span)) or intervals < 1:
        raise ValueError(f"min_span = {min_span}, intervals = {intervals}: need > 0 and >= 1")
    if lo is None or hi is None:
        lo = hi = 0.0
    if hi < lo:
        raise ValueError(f"hi = {hi} is below lo = {lo}")
    if hi - lo < min_span:
        mid = (lo + hi) / 2
        lo, hi = mid - min_span / 2, mid + min_span / 2
    exponent = math.floor(math.log10((hi - lo) / intervals))
    while True:
        for m in NICE_STEPS:
            step = m * 10.0 ** exponent
            bottom = math.floor(lo / step + 1e-9) * step
            if bottom + intervals * step >= hi - 1e-9 * step:
                return bottom, bottom + intervals * step, step
        exponent += 1


@dataclass(frozen=True)
class Trace:
    """One line of a strip chart: its name (the signal's, for the legend) and samples."""

    name: str
    values: Sequence[float]


def _window(values: Sequence[float], capacity: int) -> list[float]:
    """The last `capacity` samples, NaN-padded on the left: the newest is always at the
    right edge and one column is always the same time ago."""
    vals = list(values)[-capacity:]
    return [math.nan] * (capacity - len(vals)) + vals


def _time_axis(width: int, label_width: int, capacity: int, period_s: float,
               mode: Mode) -> list[str]:
    """Two lines under a plot of `capacity` samples `period_s` apart, the newest at the right
    edge: tick marks, and their times in seconds (negative: ago; `now` at the right edge)."""
    cols = width - label_width - 2
    sub_x = 2 if mode == "braille" else 1
    span = (capacity - 1) * period_s
    if span <= 0:
        return []
    step = y_axis(-span, 0.0, span, 4)[2]
    ticks = [-k * step for k in range(int(span / step + 1e-9) + 1)]
    axis = ["\u2500"] * cols
    text = [" "] * (width + 8)
    for t in ticks:
        col = round((t + span) / span * (cols * sub_x - 1)) // sub_x
        axis[col] = "\u252c"
        label = "now" if t == 0 else f"{tick_text(t, step)} s"
        at = label_width + 2 + col
        start = min(max(0, at - len(label) // 2), width - len(label)) if t else width - len(label)
        if all(c == " " for c in text[max(0, start - 1):start + len(label) + 1]):
            text[start:start + len(label)] = label
    return [" " * (label_width + 1) + "\u2514" + "".join(axis), "".join(text[:width])]


def strip_chart(traces: Sequence[Trace], *, unit: str, min_span: float, period_s: float,
                capacity: int, width: int, height: int, reference: Trace | None = None,
                intervals: int = 4, time_axis: bool = True, mode: Mode = "braille",
                label_width: int = 0) -> list[str]:
    """A live chart as lines of at most `width` characters: a legend line (the unit, each
    trace's name, the reference's dotted), `height` plot lines with round y labels (a
    y_axis of `intervals` steps: make (height - 1) a multiple of it so each label sits on
    its row) and, with time_axis, two lines of seconds before now (module doc)."""
    if capacity < 2 or not period_s > 0:
        raise ValueError(f"capacity = {capacity}, period_s = {period_s}: need >= 2 and > 0")
    windows = [_window(t.values, capacity) for t in traces]
    ref = _window(reference.values, capacity) if reference is not None else None
    data = [v for w in windows + ([ref] if ref else []) for v in w if _finite(v)]
    lo, hi, step = y_axis(min(data) if data else None, max(data) if data else None, min_span,
                          intervals)
    ticks = [lo + i * step for i in range(intervals + 1)]
    lines = plot(windows, width, height, reference=ref, y_min=lo, y_max=hi, mode=mode,
                 ticks=ticks, label_width=label_width)
    legend = [f"[{unit}]" if unit else "[-]"] + [f"{DATA_MARK} {t.name}" for t in traces]
    if reference is not None:
        sent = ref is not None and any(_finite(v) for v in ref)
        legend.append(f"{REFERENCE_CHAR * 2} {reference.name}" + ("" if sent else ": none yet"))
    out = ["   ".join(legend)[:width]] + lines
    if time_axis:
        out += _time_axis(width, lines[0].index("\u2524") - 1, capacity, period_s, mode)
    return out
