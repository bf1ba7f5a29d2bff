"""The live `plot`, typed in tmux (issue 15, defect 5): y labels in the signal's unit on
round steps (not `20 / 20 / 20` for mN of force noise, not `1 / 0.09091 / -1` for a velocity
of 0 at IDLE), a legend naming the measured signal and its set-point, a time axis."""
from __future__ import annotations

import math
import re
from pathlib import Path

from .tmux_console import TmuxConsole

TUNING = "hil/scenarios/tuning_session.toml"
LABEL = re.compile(r"^\s*(-?\d+(?:\.\d+)?) \u2524", re.M)


def _chart(c: TmuxConsole, command: str) -> str:
    """What the screen shows of the chart after `command` has ended (redrawn in place)."""
    c.command(command, r"now", 60)
    screen = c.screen()
    chart = screen[screen.rfind(f"hdcon> {command}"):]
    return chart[:chart.find("\nhdcon> ", 1)]


def _labels(chart: str) -> list[float]:
    return [float(x) for x in LABEL.findall(chart)]


def _even_round_steps(labels: list[float]) -> bool:
    steps = {round(a - b, 9) for a, b in zip(labels, labels[1:])}
    if len(steps) != 1 or (step := steps.pop()) <= 0:
        return False
    mantissa = step / 10 ** math.floor(math.log10(step))
    return any(abs(mantissa - m) < 1e-6 for m in (1, 2, 2.5, 5))


def test_live_plot_is_readable_at_idle_and_while_running(tmp_path: Path) -> None:
    c = TmuxConsole(["--interface", "loopback", "--store", str(tmp_path / "store.bin")],
                    tmp_path / "home", width=100, height=60)
    try:
        c.wait_for(r"connected: .*drive IDLE", 60)
        velocity = _chart(c, "plot velocity 2")
        force_idle = _chart(c, "plot force 2")
        torque = _chart(c, "plot torque 2")
        c.command(f"run {TUNING} --background", r"in the background", 120)
        force_run = _chart(c, "plot force 3")
        c.command("run stop", r"task stopped|error: no task is running", 60)
    finally:
        c.close()

    # at IDLE the velocity is 0: a symmetric axis around it, its middle label 0
    assert _labels(velocity) == [0.05, 0.025, 0.0, -0.025, -0.05], velocity
    assert "0.09091" not in velocity
    assert re.search(r"\[m/s\]\s+\S+ velocity_tangential\s+\S+ velocity_desired: none yet",
                     velocity), velocity
    for chart, span in ((force_idle, 5.0), (force_run, 5.0)):
        labels = _labels(chart)
        assert len(labels) == 5 and _even_round_steps(labels), chart
        assert labels[0] - labels[-1] >= span, chart
        assert re.search(r"\[N\]\s+\S+ force_normal\s+\S+ force_desired", chart), chart
    assert "none yet" not in force_run, "the task's F_d is in the legend, and drawn"
    assert "Ts = 10 ms" in force_run
    # a time axis under each chart: seconds before now
    for chart in (velocity, force_idle, force_run, torque):
        assert re.search(r"-1\.0 s\s+-0\.5 s\s+now", chart), chart
        assert chart.count("Ctrl-C ends") == 1, f"redrawn in place, not scrolled:\n{chart}"
    assert re.findall(r"\[N m\]\s+\S+ (tau\d)", torque) == ["tau1", "tau2"], torque
