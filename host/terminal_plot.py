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
``REFERENCE_CHAR`` in the cells that hold no data dot.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

__all__ = ["plot", "sparkline", "REFERENCE_CHAR", "SPARK_CHARS"]

BRAILLE_BASE = 0x2800
# dot bit of braille cell position (column 0..1, row 0..3)
_BRAILLE_BITS = ((0x01, 0x02, 0x04, 0x40), (0x08, 0x10, 0x20, 0x80))
REFERENCE_CHAR = "\u2508"   # light quadruple dash
SPARK_CHARS = "\u2581\u2582\u2583\u2584\u2585\u2586\u2587\u2588"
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
         y_max: float | None = None, mode: Mode = "braille") -> list[str]:
    """Render the series into `height` lines of exactly `width` characters (see module doc)."""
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

    labels = {0: _label(hi), height - 1: _label(lo)}
    if height >= 3:
        labels[(height - 1) // 2] = _label(hi - (hi - lo) * ((height - 1) // 2) / (height - 1))
    lw = max(len(s) for s in labels.values())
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
