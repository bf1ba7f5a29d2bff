"""The console's live `plot` (issue 15, defect 5): round y labels in the signal's unit that
never magnify sensor noise, a legend naming the measured signal and its set-point, and a
time axis; checked on the lines host.live_charts draws (the tmux test sees them on screen)."""
from __future__ import annotations

import math
import re
from collections import deque

import pytest

from host.live_charts import CHARTS, render_chart
from host.monitor_view import HISTORY_KEYS
from host.terminal_plot import REFERENCE_CHAR, Trace, strip_chart, tick_text, y_axis

LABEL = re.compile(r"^\s*(-?\d+(?:\.\d+)?) \u2524")


def y_labels(lines: list[str]) -> list[float]:
    return [float(m.group(1)) for ln in lines if (m := LABEL.match(ln))]


def history(**values: list[float]) -> dict[str, deque[float]]:
    h = {k: deque(maxlen=200) for k in HISTORY_KEYS}
    for key, v in values.items():
        h[key].extend(v)
    return h


def even(labels: list[float]) -> bool:
    steps = {round(a - b, 9) for a, b in zip(labels, labels[1:])}
    return len(steps) == 1 and steps.pop() > 0


def test_force_noise_at_idle_reads_round_newtons_not_twenty_twenty_twenty():
    """A force of 20 N +- 2 mN of sensor noise (defect 5: all three labels read `20`): five
    distinct round labels, 1 N apart or more, the signal inside."""
    noise = [20.0 + 0.002 * math.sin(i) for i in range(150)]
    lines = render_chart("force", history(force=noise, force_desired=[math.nan] * 150),
                         surface=True, period_s=0.01)
    labels = y_labels(lines)
    assert len(labels) == 5 and even(labels), labels
    assert labels[0] - labels[-1] >= CHARTS["force"].min_span
    assert labels[-1] < 20.0 < labels[0]
    assert "[N]" in lines[1] and "force_normal" in lines[1]
    assert "force_desired: none yet" in lines[1]       # at IDLE no set-point is sent


def test_velocity_at_idle_has_a_symmetric_axis_round_to_the_millimetre():
    """v = 0 exactly (defect 5: `1 / 0.09091 / -1`): +-0.05 m/s in steps of 0.025, 0 on
    the middle row."""
    lines = render_chart("velocity", history(velocity=[0.0] * 200), surface=True,
                         period_s=0.01)
    assert y_labels(lines) == [0.05, 0.025, 0.0, -0.025, -0.05]
    middle = [ln for ln in lines if LABEL.match(ln) and float(LABEL.match(ln).group(1)) == 0]
    assert middle and set(middle[0].split("\u2524")[1]) == {"\u2824"}   # the data, on its row
    assert "[m/s]" in lines[1] and "velocity_tangential" in lines[1]


def test_a_running_task_shows_the_set_point_named_and_dotted():
    """The set-point is dotted wherever the measured line leaves it room (where the two
    are one cell, the measured one is drawn): here a force 3 N short of its 20 N."""
    f_d = [10.0] * 100 + [20.0] * 100
    f = [10.0] * 100 + [15.0, 23.0, 21.5, 20.5] + [17.0] * 96
    lines = render_chart("force", history(force=f, force_desired=f_d), surface=True,
                         period_s=0.01)
    assert "force_desired" in lines[1] and "none yet" not in lines[1]
    dotted = [ln for ln in lines[2:] if REFERENCE_CHAR in ln]
    assert len(dotted) == 1 and LABEL.match(dotted[0]) and "20" in dotted[0].split()[0]
    labels = y_labels(lines)
    assert labels[-1] <= 10.0 and labels[0] >= 23.0 and even(labels), labels


def test_the_time_axis_counts_seconds_back_to_now():
    lines = render_chart("force", history(force=[1.0] * 200), surface=False, period_s=0.01)
    axis, text = lines[-2], lines[-1]
    assert axis.lstrip().startswith("\u2514")
    assert text.rstrip().endswith("now")
    assert re.findall(r"-\d\.\d s", text) == ["-1.5 s", "-1.0 s", "-0.5 s"]
    # each label is under its tick mark
    for label in re.finditer(r"-\d\.\d s", text):
        centre = label.start() + len(label.group()) // 2
        assert "\u252c" in axis[centre - 1:centre + 2], (axis, text)
    assert "force_magnitude" in lines[1]               # no surface: |F|


def test_torques_are_two_charts_lined_up_with_one_time_axis():
    lines = render_chart("torque", history(tau1=[55.2] * 50, tau2=[-3.0] * 50), surface=True,
                         period_s=0.005)
    legends = [ln for ln in lines if ln.startswith("[N m]")]
    assert [ln.split()[-1] for ln in legends] == ["tau1", "tau2"]
    axes = {ln.index("\u2524") for ln in lines if "\u2524" in ln}
    assert len(axes) == 1, "both charts' y axes in one column"
    assert sum("now" in ln for ln in lines) == 1
    assert "Ts = 5 ms" in lines[0]


def test_every_line_fits_the_width_the_redraw_counts_on():
    for what in CHARTS:
        lines = render_chart(what, history(), surface=True, period_s=0.01, width=72)
        assert all(len(ln) <= 72 for ln in lines), what


@pytest.mark.parametrize("lo, hi, span, expect", [
    (0.0, 0.0, 0.1, (-0.05, 0.05, 0.025)),
    (19.998, 20.002, 5.0, (16.0, 24.0, 2.0)),
    (10.0, 20.0, 5.0, (10.0, 20.0, 2.5)),
    (10.0, 20.2, 5.0, (10.0, 30.0, 5.0)),
    (None, None, 10.0, (-5.0, 5.0, 2.5)),
    (-480.0, 250.0, 10.0, (-500.0, 500.0, 250.0)),
])
def test_y_axis_is_round_steps_holding_the_data(lo, hi, span, expect):
    got = y_axis(lo, hi, span, 4)
    assert got == pytest.approx(expect)
    if lo is not None:
        assert got[0] <= lo and hi <= got[1]


def test_labels_have_the_decimals_of_their_step():
    assert [tick_text(v, 0.025) for v in (0.05, 0.0, -0.025)] == ["0.050", "0.000", "-0.025"]
    assert tick_text(-1e-17, 2.5) == "0.0" and tick_text(20.0, 2.0) == "20"
    with pytest.raises(ValueError):
        strip_chart([Trace("x", [1.0])], unit="N", min_span=1, period_s=0, capacity=10,
                    width=40, height=5)
