"""The paper's figures redrawn from a run: Fig. 6 (normal force), Fig. 7 (tangential
velocity), Fig. 8 (joint torques) with the dead-beat laws, Fig. 9 (normal force) with the
discretised continuous-time laws."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hil.bench.lockstep import RunRecord  # noqa: E402


def _save(fig: plt.Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def force_figure(rec: RunRecord, path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(rec.t, rec.force_desired, "k--", lw=1.2, label="desired $F_d$")
    ax.plot(rec.t, rec.force_normal, lw=1.2, label="measured $F_c$ (sensor)")
    ax.set(xlabel="time [s]", ylabel="normal force [N]", title=title, xlim=(0, rec.t[-1]))
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    _save(fig, path)


def velocity_figure(rec: RunRecord, path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(rec.t, rec.velocity_desired, "k--", lw=1.2, label="desired $v_d$")
    ax.plot(rec.t, rec.velocity_tangential, lw=1.2, label="tip velocity along the tangent")
    ax.set(xlabel="time [s]", ylabel="tangential velocity [m/s]", title=title,
           xlim=(0, rec.t[-1]))
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    _save(fig, path)


def torque_figure(rec: RunRecord, path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for j in range(rec.tau_cmd.shape[1]):
        ax.plot(rec.t, rec.tau_cmd[:, j], lw=0.9, label=f"joint {j + 1}")
    for s in (1, -1):
        ax.axhline(s * rec.torque_limit, color="grey", ls=":", lw=1)
    ax.set(xlabel="time [s]", ylabel="joint torque [N m]", title=title, xlim=(0, rec.t[-1]))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    _save(fig, path)
