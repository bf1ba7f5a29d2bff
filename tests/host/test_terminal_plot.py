"""host.terminal_plot: extremes land on the top/bottom rows at the right columns."""
from __future__ import annotations

import math

import pytest

from host.terminal_plot import BRAILLE_BASE, REFERENCE_CHAR, SPARK_CHARS, plot, sparkline

WIDTH, HEIGHT = 40, 6


def _area(lines, label_width):
    return [ln[label_width + 2:] for ln in lines]


def _label_width(lines):
    return lines[0].index("\u2524") - 1


def test_grid_size_and_labels():
    lines = plot([[1.0, 5.0, 3.0]], WIDTH, HEIGHT)
    assert len(lines) == HEIGHT and all(len(ln) == WIDTH for ln in lines)
    assert lines[0].split()[0] == "5" and lines[-1].split()[0] == "1"
    assert lines[0][_label_width(lines) + 1] == "\u2524"
    assert lines[1][_label_width(lines) + 1] == "\u2502"


def test_max_on_the_top_row_min_on_the_bottom_row_at_their_columns():
    lines = plot([[0.0]], WIDTH, HEIGHT, y_min=-10, y_max=10)   # to learn the label width
    cols = WIDTH - _label_width(lines) - 2
    values = [0.0] * (2 * cols)          # one sample per braille dot column
    values[2 * 7 + 1] = 10.0             # in character column 7, right dot column
    values[2 * 20] = -10.0               # in character column 20, left dot column
    area = _area(plot([values], WIDTH, HEIGHT, y_min=-10, y_max=10), _label_width(lines))
    top = [c for c, ch in enumerate(area[0]) if ch != " "]
    bottom = [c for c, ch in enumerate(area[-1]) if ch != " "]
    assert top == [7] and bottom == [20]
    assert ord(area[0][7]) - BRAILLE_BASE & 0x08          # top-right dot of the cell
    assert ord(area[-1][20]) - BRAILLE_BASE & 0x40        # bottom-left dot of the cell


def test_auto_range_and_block_mode():
    values = [3.0, 3.0, 9.0, 3.0, -1.0, 3.0]
    lines = plot([values], 30, 4, mode="block")
    lw = _label_width(lines)
    area = _area(lines, lw)
    assert lines[0].split()[0] == "9" and lines[-1].split()[0] == "-1"
    cols = 30 - lw - 2
    col_max = round(2 * (cols - 1) / 5)
    col_min = round(4 * (cols - 1) / 5)
    # the joining lines pass through the edge rows, but only the extremes reach the very top
    # (upper half block) and the very bottom (lower half block) sub-row
    assert area[0][col_max] == "\u2580"
    assert [c for c, ch in enumerate(area[0]) if ch in "\u2580\u2588"] == [col_max]
    assert area[-1][col_min] == "\u2584"
    assert [c for c, ch in enumerate(area[-1]) if ch in "\u2584\u2588"] == [col_min]


def test_reference_line_and_gaps():
    lines = plot([[0.0, math.nan, 10.0]], WIDTH, 5, reference=5.0, y_min=0, y_max=10)
    area = _area(lines, _label_width(lines))
    assert set(area[2]) == {REFERENCE_CHAR}                # 5 is the middle row, no data there
    assert area[1].strip() == "" and area[3].strip() == ""   # no line drawn across the NaN


def test_several_series_and_errors():
    lines = plot([[0.0, 0.0], [1.0, 1.0]], 20, 3)
    area = _area(lines, _label_width(lines))
    assert area[0].strip() and area[-1].strip()
    with pytest.raises(ValueError):
        plot([[1.0]], 5, 4)
    with pytest.raises(ValueError):
        plot([[1.0]], 40, 1)


def test_sparkline():
    s = sparkline([0.0, 1.0, 2.0, 7.0], 6)
    assert s == "  " + SPARK_CHARS[0] + SPARK_CHARS[1] + SPARK_CHARS[2] + SPARK_CHARS[7]
    assert sparkline(list(range(100)), 10)[-1] == SPARK_CHARS[-1]
    assert len(sparkline(list(range(100)), 10)) == 10
    assert sparkline([math.nan, 1.0], 2) == " " + SPARK_CHARS[0]
    assert sparkline([], 3) == "   "
