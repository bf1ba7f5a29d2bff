"""PNG figures of recorded runs (matplotlib's object API on the Agg canvas: no display).

    plot_run(log, "run.png", surface=surface)           # force, velocity, torques, drive state
    plot_compare(log_a, log_b, "ab.png", labels=("before", "after"))
    fig = run_figure(log)                                # the same, as a Figure, not saved

The force and velocity are those of host.run_summary.task_signals (force_magnitude and
tip_speed without a surface, force_normal and velocity_tangential with one), every line
named by protocol/signals.toml and every axis in its unit. Times are those of the log: on
the drive's clock from RUNNING for what the console reads (the axis says which). In a
comparison each run has one colour (measured solid, set-point dashed, tau2 dash-dotted) and
the legend names the run; the drive-state panel is a strip under the three others, labelled
with the DBC's state names. Every figure is exactly ``size_px`` pixels (width, height).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hil.plant.surface import Surface
from host.bus_log import RunLog
from host.run_summary import Arm, TaskSignals, task_signals
from protocol import signals

__all__ = ["plot_run", "plot_compare", "run_figure", "compare_figure", "DEFAULT_SIZE_PX", "DPI",
           "RUN_COLOURS"]

DEFAULT_SIZE_PX = (1200, 1000)
DPI = 100
PANEL_HEIGHTS = (3, 3, 3, 1)     # force, velocity, torques, drive state (a strip)
RUN_COLOURS = ("C0", "C3")       # run A, run B of a comparison: blue, red
# run A wide and light under run B: two runs that overlay sample on sample show both
RUN_WIDTHS = (2.4, 1.0)


def _figure(size_px: tuple[int, int]) -> tuple[Figure, np.ndarray]:
    w, h = size_px
    if w < 100 or h < 100:
        raise ValueError(f"size_px = {size_px}: at least 100 x 100 pixels")
    fig = Figure(figsize=(w / DPI, h / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(PANEL_HEIGHTS), 1, sharex=True,
                        gridspec_kw={"height_ratios": PANEL_HEIGHTS})
    return fig, np.atleast_1d(axes)


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format="png")   # no bbox_inches: the size stays size_px
    return path


def _state_steps(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
    if not log.state_changes:
        return np.array([]), np.array([])
    t = [c.t for c in log.state_changes] + [log.t_end]
    v = [c.value for c in log.state_changes]
    return np.asarray(t), np.asarray(v + v[-1:])


def _name(run: str, signal: str) -> str:
    return f"{run}: {signal}" if run else signal


def _axis_label(quantity: str, signal: str) -> str:
    return f"{quantity} [{signals.unit(signal)}]"


def _force_axis(ax: Axes, sig: TaskSignals, run: str = "", colour: str | None = None,
                lw: float = 1.2) -> None:
    ax.step(sig.setpoint_t, sig.f_d, "--", where="post", lw=lw * 0.8, color=colour or "k",
            label=_name(run, "force_desired"))
    ax.plot(sig.force_t, sig.force, "-", lw=lw, color=colour, label=_name(run, sig.force_label))
    ax.set_ylabel(_axis_label("force", sig.force_label))


def _velocity_axis(ax: Axes, sig: TaskSignals, run: str = "", colour: str | None = None,
                   lw: float = 1.0) -> None:
    ax.step(sig.setpoint_t, sig.velocity_desired, "--", where="post", lw=lw * 0.8,
            color=colour or "k", label=_name(run, "velocity_desired"))
    ax.plot(sig.joint_t, sig.velocity, "-", lw=lw, color=colour,
            label=_name(run, sig.velocity_label))
    ax.set_ylabel(_axis_label("velocity", sig.velocity_label))


def _torque_axis(ax: Axes, log: RunLog, run: str = "", colour: str | None = None,
                 lw: float = 0.9) -> None:
    for j, style in ((1, "-"), (2, "-." if colour else "-")):
        t, tau = log.series("TORQUE_CMD", f"tau{j}")
        ax.plot(t, tau, style, lw=lw, color=colour, label=_name(run, f"tau{j}"))
    ax.set_ylabel(_axis_label("torque", "tau1"))


def _state_axis(ax: Axes, logs: list[tuple[RunLog, str, str | None]]) -> None:
    names: dict[int, str] = {}
    for i, (log, run, colour) in enumerate(logs):
        names.update(log.state_names)
        t, v = _state_steps(log)
        if len(t):
            lw = RUN_WIDTHS[i] if len(logs) > 1 else 1.5
            ax.step(t, v, where="post", lw=lw, color=colour, label=run or None)
    seen = sorted({c.value for log, _, _ in logs for c in log.state_changes})
    ticks = seen or sorted(names)          # the states the runs were in: a strip stays legible
    ax.set_yticks(ticks, [names.get(k, f"STATE_{k}") for k in ticks], fontsize=8)
    if ticks:
        ax.set_ylim(min(ticks) - 0.5, max(ticks) + 0.5)
    ax.set_ylabel("drive state", fontsize=9)
    origins = sorted({log.time_origin if log.task_time or log.t_origin != 0.0
                      else "since the first frame" for log, _, _ in logs})
    bases = sorted({log.time_base for log, _, _ in logs})
    ax.set_xlabel(f"time [s], {' / '.join(origins)}; {' / '.join(bases)}")


def _finish(fig: Figure, axes: np.ndarray) -> None:
    for ax in axes[:-1]:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
    axes[-1].grid(alpha=0.3)
    if len(axes[-1].get_legend_handles_labels()[0]) > 1:
        axes[-1].legend(loc="best", fontsize="x-small")
    fig.tight_layout()


def run_figure(log: RunLog, *, surface: Surface | None = None, arm: Arm = Arm(),
               title: str | None = None, size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> Figure:
    """One run: force against its set-point, velocity against its set-point, the joint
    torques, and the drive state."""
    sig = task_signals(log, surface=surface, arm=arm)
    fig, axes = _figure(size_px)
    _force_axis(axes[0], sig)
    _velocity_axis(axes[1], sig)
    _torque_axis(axes[2], log)
    _state_axis(axes[3], [(log, "", None)])
    axes[0].set_title(title if title is not None else
                      f"run {Path(log.source).name}: {log.duration_s:g} s")
    _finish(fig, axes)
    return fig


def compare_figure(a: RunLog, b: RunLog, *, labels: tuple[str, str] = ("A", "B"),
                   surface: Surface | None = None, arm: Arm = Arm(), title: str | None = None,
                   size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> Figure:
    """Two runs overlaid on the same four axes, one colour per run (RUN_COLOURS; A wide
    under B, so runs that overlay show both), each on its task time (t = 0 where its drive
    became RUNNING)."""
    a, b = a.aligned_to_running(), b.aligned_to_running()
    fig, axes = _figure(size_px)
    for log, run, colour, lw in zip((a, b), labels, RUN_COLOURS, RUN_WIDTHS):
        sig = task_signals(log, surface=surface, arm=arm)
        _force_axis(axes[0], sig, run, colour, lw)
        _velocity_axis(axes[1], sig, run, colour, lw)
        _torque_axis(axes[2], log, run, colour, lw)
    _state_axis(axes[3], [(a, labels[0], RUN_COLOURS[0]), (b, labels[1], RUN_COLOURS[1])])
    axes[0].set_title(title if title is not None else
                      f"{labels[0]} ({Path(a.source).name}, {a.duration_s:g} s) vs "
                      f"{labels[1]} ({Path(b.source).name}, {b.duration_s:g} s)")
    _finish(fig, axes)
    return fig


def plot_run(log: RunLog, path: str | Path, *, surface: Surface | None = None,
             arm: Arm = Arm(), title: str | None = None,
             size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> Path:
    """run_figure written as a PNG. Returns its path."""
    return _save(run_figure(log, surface=surface, arm=arm, title=title, size_px=size_px), path)


def plot_compare(a: RunLog, b: RunLog, path: str | Path, *,
                 labels: tuple[str, str] = ("A", "B"), surface: Surface | None = None,
                 arm: Arm = Arm(), title: str | None = None,
                 size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> Path:
    """compare_figure written as a PNG. Returns its path."""
    return _save(compare_figure(a, b, labels=labels, surface=surface, arm=arm, title=title,
                                size_px=size_px), path)
