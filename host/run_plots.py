"""PNG figures of recorded runs (matplotlib, Agg backend: no display needed).

    plot_run(log, "run.png", surface=surface)           # force, velocity, torques, drive state
    plot_compare(log_a, log_b, "ab.png", labels=("before", "after"))

The force and velocity are those of host.run_summary.task_signals (|F| and |v| without a
surface, F.n and v.t with one). Times are seconds since the first frame of each log. The
drive-state axis is labelled with the DBC's state names. Every figure is exactly
``size_px`` pixels (width, height).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hil.plant.surface import Surface  # noqa: E402
from host.bus_log import RunLog  # noqa: E402
from host.run_summary import Arm, TaskSignals, task_signals  # noqa: E402

__all__ = ["plot_run", "plot_compare", "DEFAULT_SIZE_PX", "DPI"]

DEFAULT_SIZE_PX = (1200, 1000)
DPI = 100


def _figure(rows: int, size_px: tuple[int, int]) -> tuple[plt.Figure, np.ndarray]:
    w, h = size_px
    if w < 100 or h < 100:
        raise ValueError(f"size_px = {size_px}: at least 100 x 100 pixels")
    fig, axes = plt.subplots(rows, 1, figsize=(w / DPI, h / DPI), dpi=DPI, sharex=True)
    return fig, np.atleast_1d(axes)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, format="png")   # no bbox_inches: the size stays size_px
    plt.close(fig)
    return path


def _state_steps(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
    if not log.state_changes:
        return np.array([]), np.array([])
    t = [c.t for c in log.state_changes] + [log.t_end]
    v = [c.value for c in log.state_changes]
    return np.asarray(t), np.asarray(v + v[-1:])


def _force_axis(ax: plt.Axes, sig: TaskSignals, label: str = "", style: str = "-") -> None:
    ax.step(sig.setpoint_t, sig.f_d, "--", where="post", lw=1.0,
            label=f"F_d {label}".strip(), color="k" if not label else None)
    ax.plot(sig.force_t, sig.force, style, lw=1.2, label=f"{sig.force_label} {label}".strip())
    ax.set_ylabel("force [N]")


def _velocity_axis(ax: plt.Axes, sig: TaskSignals, label: str = "", style: str = "-") -> None:
    vd = sig.v_d if sig.has_surface else np.abs(sig.v_d)
    ax.step(sig.setpoint_t, vd, "--", where="post", lw=1.0,
            label=f"v_d {label}".strip(), color="k" if not label else None)
    ax.plot(sig.joint_t, sig.velocity, style, lw=1.0,
            label=f"{sig.velocity_label} {label}".strip())
    ax.set_ylabel("velocity [m/s]")


def _torque_axis(ax: plt.Axes, log: RunLog, label: str = "", style: str = "-") -> None:
    for j in (1, 2):
        t, tau = log.series("TORQUE_CMD", f"tau{j}")
        ax.plot(t, tau, style, lw=0.9, label=f"tau{j} {label}".strip())
    ax.set_ylabel("torque [N m]")


def _state_axis(ax: plt.Axes, logs: list[tuple[RunLog, str]]) -> None:
    names: dict[int, str] = {}
    for log, label in logs:
        names.update(log.state_names)
        t, v = _state_steps(log)
        if len(t):
            ax.step(t, v, where="post", lw=1.5, label=label or None)
    ticks = sorted(names)
    ax.set_yticks(ticks, [names[k] for k in ticks])
    if ticks:
        ax.set_ylim(min(ticks) - 0.5, max(ticks) + 0.5)
    ax.set_ylabel("drive state")
    aligned = all(log.t_origin != 0.0 for log, _ in logs)
    ax.set_xlabel("task time: since the drive became RUNNING [s]" if aligned
                  else "time since the first frame [s]")


def _finish(axes: np.ndarray) -> None:
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")


def plot_run(log: RunLog, path: str | Path, *, surface: Surface | None = None,
             arm: Arm = Arm(), title: str | None = None,
             size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> Path:
    """One run: force vs F_d, velocity vs v_d, torques, drive state. Returns the PNG path."""
    sig = task_signals(log, surface=surface, arm=arm)
    fig, axes = _figure(4, size_px)
    _force_axis(axes[0], sig)
    _velocity_axis(axes[1], sig)
    _torque_axis(axes[2], log)
    _state_axis(axes[3], [(log, "")])
    axes[0].set_title(title if title is not None else f"run {Path(log.source).name}")
    _finish(axes)
    return _save(fig, path)


def plot_compare(a: RunLog, b: RunLog, path: str | Path, *,
                 labels: tuple[str, str] = ("A", "B"), surface: Surface | None = None,
                 arm: Arm = Arm(), title: str | None = None,
                 size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> Path:
    """Two runs overlaid (A solid, B dotted) on the same four axes, each on its task time
    (t = 0 where its drive became RUNNING). Returns the PNG path."""
    a, b = a.aligned_to_running(), b.aligned_to_running()
    fig, axes = _figure(4, size_px)
    for log, label, style in ((a, labels[0], "-"), (b, labels[1], ":")):
        sig = task_signals(log, surface=surface, arm=arm)
        _force_axis(axes[0], sig, label, style)
        _velocity_axis(axes[1], sig, label, style)
        _torque_axis(axes[2], log, label, style)
    _state_axis(axes[3], [(a, labels[0]), (b, labels[1])])
    axes[0].set_title(title if title is not None else
                      f"{labels[0]}: {Path(a.source).name}  vs  {labels[1]}: {Path(b.source).name}")
    _finish(axes)
    return _save(fig, path)
