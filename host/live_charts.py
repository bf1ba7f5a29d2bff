"""What the console's `plot` draws: a live strip chart of the force, the velocity or the two
joint torques, from a host.monitor_view.TelemetryTracker's histories (one sample per task
period), named and in the units of protocol/signals.toml.

    lines = render_chart("force", tracker.history, surface=True, period_s=0.01)

Each chart's y axis spans at least its MIN_SPAN, so that at IDLE (a force of a few mN of
sensor noise, a velocity of exactly 0) the axis reads round values around the signal instead
of magnifying the noise to full height: five times the settling bands of a step (1 N, 0.02
m/s) for the task quantities, 10 N m for a torque.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from protocol import signals

from .terminal_plot import Trace, strip_chart

__all__ = ["Chart", "CHARTS", "render_chart", "WIDTH"]

WIDTH = 72
TASK_HEIGHT = 13          # 4 steps of 3 rows: every y label on its row
TORQUE_HEIGHT = 7         # 2 steps of 3 rows, two charts


@dataclass(frozen=True)
class Chart:
    history: tuple[str, ...]          # TelemetryTracker.history keys, measured first
    names: tuple[str, ...]            # their protocol/signals.toml names, with a surface
    names_free: tuple[str, ...]       # ... and without one (|F|, |v|)
    min_span: float
    reference: bool                   # the last one is a set-point, drawn dotted


CHARTS: dict[str, Chart] = {
    "force": Chart(("force", "force_desired"), ("force_normal", "force_desired"),
                   ("force_magnitude", "force_desired"), 5.0, True),
    "velocity": Chart(("velocity", "velocity_desired"), ("velocity_tangential",
                      "velocity_desired"), ("tip_speed", "velocity_desired"), 0.1, True),
    "torque": Chart(("tau1", "tau2"), ("tau1", "tau2"), ("tau1", "tau2"), 10.0, False),
}


def render_chart(what: str, history: Mapping[str, Sequence[float]], *, surface: bool,
                 period_s: float, capacity: int | None = None, width: int = WIDTH
                 ) -> list[str]:
    """The chart's lines (each at most `width` characters): a head line, then the chart(s).
    capacity: the window in samples (default: the history's maxlen, else its length)."""
    chart = CHARTS[what]
    names = chart.names if surface else chart.names_free
    series = [history[k] for k in chart.history]
    if capacity is None:
        capacity = getattr(series[0], "maxlen", None) or max(2, len(series[0]))
    head = (f"plot {what}: the last {capacity} task samples, {capacity * period_s:.3g} s at "
            f"Ts = {period_s * 1e3:g} ms; Ctrl-C ends")[:width]
    unit = signals.unit(names[0])
    common = {"unit": unit, "min_span": chart.min_span, "period_s": period_s,
              "capacity": capacity, "width": width}
    if chart.reference:
        return [head] + strip_chart([Trace(names[0], series[0])], height=TASK_HEIGHT,
                                    reference=Trace(names[1], series[1]), **common)
    out = [head]
    for i, (name, values) in enumerate(zip(names, series)):   # one chart per joint: two
        out += strip_chart([Trace(name, values)], height=TORQUE_HEIGHT, intervals=2,
                           time_axis=i == len(names) - 1, label_width=6,   # lined up
                           **common)      # braille lines look alike
    return out
