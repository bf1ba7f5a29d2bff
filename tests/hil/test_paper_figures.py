"""The paper's figures as Figure objects (hil.experiments.figures): Fig. 8 draws the torque
saturation +-tau_max and says so in its legend and on the lines (issue 15); every figure has
its title, axis quantities and units."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from hil.experiments.figures import force_plot, torque_plot, velocity_plot


def _record(tau_max: tuple[float, float] | None = None) -> SimpleNamespace:
    t = np.arange(150) * 0.01
    rec = SimpleNamespace(t=t, force_desired=np.where(t < 0.4, 10.0, 20.0),
                          force_normal=np.where(t < 0.43, 10.0, 20.0),
                          velocity_desired=np.full(150, 0.2), velocity_tangential=np.full(150, 0.2),
                          tau_cmd=np.column_stack([200 * np.sin(t * 9), 50 * np.cos(t * 5)]),
                          torque_limit=250.0)
    if tau_max is not None:
        rec.tau_max = tau_max
    return rec


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_fig8_labels_the_saturation_limits():
    ax = torque_plot(_record(), "Joint torques").axes[0]
    assert ax.get_title() == "Joint torques"
    assert ax.get_ylabel() == "joint torque [N m]" and ax.get_xlabel() == "time [s]"
    assert _legend(ax) == ["joint 1", "joint 2", "$\\pm$tau_max = 250 N m"]
    levels = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == ":")
    assert levels == [-250.0, 250.0]
    assert sorted(t.get_text() for t in ax.texts) == ["+tau_max", "-tau_max"]
    lo, hi = ax.get_ylim()
    assert lo < -250.0 and hi > 250.0, "both limits inside the axes"


def test_fig8_draws_each_joints_limit_when_they_differ():
    ax = torque_plot(_record((300.0, 80.0)), "t").axes[0]
    assert _legend(ax)[2:] == ["$\\pm$tau_max1 = 300 N m", "$\\pm$tau_max2 = 80 N m"]
    joint = {ln.get_label(): ln.get_color() for ln in ax.get_lines()}
    limit2 = [ln for ln in ax.get_lines() if ln.get_label() == "$\\pm$tau_max2 = 80 N m"][0]
    assert limit2.get_color() == joint["joint 2"]
    assert sorted(t.get_text() for t in ax.texts) == ["+tau_max1", "+tau_max2", "-tau_max1",
                                                      "-tau_max2"]


def test_figs_6_and_7_name_their_quantities():
    f = force_plot(_record(), "Normal force").axes[0]
    v = velocity_plot(_record(), "Velocity").axes[0]
    assert f.get_ylabel() == "normal force [N]" and f.get_title() == "Normal force"
    assert v.get_ylabel() == "tangential velocity [m/s]"
    assert _legend(f) == ["desired $F_d$", "measured $F_c$ (sensor)"]
