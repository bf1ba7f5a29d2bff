"""The paper's figures redrawn from a run: Fig. 6 (normal force), Fig. 7 (tangential
velocity), Fig. 8 (joint torques, with the saturation limits +-tau_max drawn and labelled)
with the dead-beat laws, Fig. 9 (normal force) with the discretised continuous-time laws.

force_plot / velocity_plot / torque_plot build the matplotlib Figure (for a test to read);
force_figure / velocity_figure / torque_figure write it as a PNG."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hil.bench.lockstep import RunRecord

__all__ = ["force_plot", "velocity_plot", "torque_plot", "force_figure", "velocity_figure",
           "torque_figure", "torque_limits"]

SIZE_IN = (7, 3.6)
DPI = 120


def _axes(title: str) -> tuple[Figure, Any]:
    fig = Figure(figsize=SIZE_IN, dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.set_title(title)
    return fig, ax


def _save(fig: Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)


def force_plot(rec: RunRecord, title: str) -> Figure:
    fig, ax = _axes(title)
    ax.plot(rec.t, rec.force_desired, "k--", lw=1.2, label="desired $F_d$")
    ax.plot(rec.t, rec.force_normal, lw=1.2, label="measured $F_c$ (sensor)")
    ax.set(xlabel="time [s]", ylabel="normal force [N]", xlim=(0, rec.t[-1]))
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def velocity_plot(rec: RunRecord, title: str) -> Figure:
    fig, ax = _axes(title)
    ax.plot(rec.t, rec.velocity_desired, "k--", lw=1.2, label="desired $v_d$")
    ax.plot(rec.t, rec.velocity_tangential, lw=1.2, label="tip velocity along the tangent")
    ax.set(xlabel="time [s]", ylabel="tangential velocity [m/s]", xlim=(0, rec.t[-1]))
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def torque_limits(rec: RunRecord) -> tuple[float, ...]:
    """The saturation limit of each joint [N m]: the record's per-joint tau_max if it has
    them, else its one torque_limit for every joint."""
    per_joint = getattr(rec, "tau_max", None)
    if per_joint is not None:
        return tuple(float(x) for x in per_joint)
    return (float(rec.torque_limit),) * rec.tau_cmd.shape[1]


def torque_plot(rec: RunRecord, title: str) -> Figure:
    """Fig. 8: the commanded joint torques and the +-tau_max the drive saturates them at,
    one labelled pair of lines per distinct limit (the joint's colour when they differ)."""
    fig, ax = _axes(title)
    lines = [ax.plot(rec.t, rec.tau_cmd[:, j], lw=0.9, label=f"joint {j + 1}")[0]
             for j in range(rec.tau_cmd.shape[1])]
    limits = torque_limits(rec)
    shared = len(set(limits)) == 1
    for j, limit in enumerate(limits[:1] if shared else limits):
        name = "tau_max" if shared else f"tau_max{j + 1}"
        colour = "grey" if shared else lines[j].get_color()
        label = f"$\\pm${name} = {limit:g} N m"
        for sign in (1, -1):
            ax.axhline(sign * limit, color=colour, ls=":", lw=1.1,
                       label=label if sign > 0 else None)
            ax.annotate(f"{'+' if sign > 0 else '-'}{name}", xy=(0.0, sign * limit),
                        xycoords=("axes fraction", "data"), xytext=(4, -10 if sign > 0 else 3),
                        textcoords="offset points", ha="left", fontsize=8, color=colour)
    # the legend in a band above +tau_max, where a saturated torque never goes
    top = max(max(limits), float(abs(rec.tau_cmd).max(initial=0.0)))
    ax.set(xlabel="time [s]", ylabel="joint torque [N m]", xlim=(0, rec.t[-1]),
           ylim=(-1.12 * top, 1.4 * top))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", fontsize=8, ncol=3, framealpha=0.9)
    return fig


def force_figure(rec: RunRecord, path: Path, title: str) -> None:
    _save(force_plot(rec, title), path)


def velocity_figure(rec: RunRecord, path: Path, title: str) -> None:
    _save(velocity_plot(rec, title), path)


def torque_figure(rec: RunRecord, path: Path, title: str) -> None:
    _save(torque_plot(rec, title), path)
