"""What the run figures say, read off the Figure objects (not pixels): every panel's quantity
and unit, the lines named by protocol/signals.toml, one colour per run in a comparison with
the run in the legend, a small drive-state strip, titles; the trace figure's title, trigger
markers and units (issue 15, pictures worth looking at)."""
from __future__ import annotations

import can
import numpy as np
from matplotlib.colors import to_rgba

from hil.plant.surface import LineSurface
from host.bus_log import decode_messages, read_bus_log
from host.drive_client import TraceCapture
from host.run_plots import RUN_COLOURS, compare_figure, run_figure
from host.trace_capture import capture_figure, parse_trigger

SURFACE = LineSurface((0.0, 0.6), (0.0, -1.0))


def _legend(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def test_a_run_figure_names_every_line_and_unit(synthetic):
    log = decode_messages(synthetic.messages)
    fig = run_figure(log, surface=SURFACE, title="t")
    force, velocity, torque, state = fig.axes
    assert [ax.get_ylabel() for ax in fig.axes] == \
        ["force [N]", "velocity [m/s]", "torque [N m]", "drive state"]
    assert _legend(force) == ["force_desired", "force_normal"]
    assert _legend(velocity) == ["velocity_desired", "velocity_tangential"]
    assert _legend(torque) == ["tau1", "tau2"]
    assert "[s]" in state.get_xlabel()
    assert force.get_title() == "t"
    # the drive state is a strip: a third of a signal panel, or less, labelled with the
    # names of the states the run was in
    h = [ax.get_position().height for ax in fig.axes]
    assert h[3] < h[0] / 2.5 and abs(h[0] - h[1]) < 1e-6
    assert [t.get_text() for t in state.get_yticklabels()] == log.states_seen


def test_a_comparison_has_one_colour_per_run_and_names_the_runs(bench_run):
    a = read_bus_log(bench_run.log_path, joint_period_s=1e-3).task_run(1e-2)
    b = read_bus_log(bench_run.log_path, joint_period_s=1e-3).task_run(1e-2)
    fig = compare_figure(a, b, labels=("before", "after"), surface=bench_run.scenario.surface)
    title = fig.axes[0].get_title()
    assert "before" in title and "after" in title and "0.6 s" in title
    for ax in fig.axes:
        for line in ax.get_lines():
            run = line.get_label().split(":")[0]
            assert run in ("before", "after"), line.get_label()
            want = RUN_COLOURS[0] if run == "before" else RUN_COLOURS[1]
            assert to_rgba(line.get_color()) == to_rgba(want), line.get_label()
    assert _legend(fig.axes[0]) == ["before: force_desired", "before: force_normal",
                                    "after: force_desired", "after: force_normal"]
    assert _legend(fig.axes[2]) == ["before: tau1", "before: tau2", "after: tau1",
                                    "after: tau2"]
    assert _legend(fig.axes[3]) == ["before", "after"]
    assert "0 = drive RUNNING" in fig.axes[3].get_xlabel()
    # run A is drawn wider under run B: two runs that overlay exactly still show both
    wa = {ln.get_linewidth() for ln in fig.axes[0].get_lines() if ln.get_label()[0] == "b"}
    wb = {ln.get_linewidth() for ln in fig.axes[0].get_lines() if ln.get_label()[0] == "a"}
    assert min(wa) > max(wb)


def _capture() -> TraceCapture:
    t = np.arange(1000)
    fd = np.where(t < 200, 10.0, 20.0)
    return TraceCapture(("force_normal", "force_desired", "tau1"), ("N", "N", "N m"), 2, 1e-3,
                        200, np.column_stack([fd + 0.1, fd, np.sin(t / 30)]))


def test_a_trace_figure_says_what_was_captured_on_what_trigger():
    fig = capture_figure(_capture(), parse_trigger(["step", "force_desired", "5", "--pre", "20"]))
    title = fig._suptitle.get_text()
    assert "force_normal, force_desired, tau1" in title and "every 2 ms" in title
    assert "a step of 5 N on force_desired, 20 % before it" in title
    force, torque = fig.axes
    assert force.get_ylabel() == "force_normal, force_desired [N]"
    assert torque.get_ylabel() == "tau1 [N m]"
    assert torque.get_xlabel() == "time from the trigger [ms]"
    for ax in fig.axes:                      # the trigger instant on every panel
        assert "trigger (t = 0)" in _legend(ax)
        marker = [ln for ln in ax.get_lines() if ln.get_label() == "trigger (t = 0)"][0]
        assert list(marker.get_xdata()) == [0.0, 0.0]
    t_ms = force.get_lines()[0].get_xdata()
    assert t_ms[0] == -400.0 and t_ms[1] - t_ms[0] == 2.0     # 200 samples before, 2 ms apart


def test_a_level_trigger_draws_its_level_on_its_signals_panel_only():
    fig = capture_figure(_capture(), parse_trigger(["rising", "force_normal", "15"]))
    force, torque = fig.axes
    assert "trigger level 15 N" in _legend(force)
    assert not any("level" in t for t in _legend(torque))
    level = [ln for ln in force.get_lines() if ln.get_label() == "trigger level 15 N"][0]
    assert list(level.get_ydata()) == [15.0, 15.0]
    assert "force_normal rising through 15 N" in fig._suptitle.get_text()
    unknown = capture_figure(_capture(), None)
    assert "trigger not known" in unknown._suptitle.get_text()


def test_a_log_begun_mid_run_says_its_zero_is_its_first_frame(bench_run):
    """A `record` begun while a task runs has no start of the run in it: its t = 0 is its
    first frame, and the axis says so instead of "0 = drive RUNNING"."""
    whole = read_bus_log(bench_run.log_path, joint_period_s=1e-3)
    assert whole.task_run(1e-2).time_origin == "0 = drive RUNNING"
    frames = list(can.LogReader(bench_run.log_path))
    t0 = frames[0].timestamp + whole.running_since() + 0.1      # 0.1 s into the run
    joined = decode_messages([m for m in frames if m.timestamp >= t0],
                             joint_period_s=1e-3).task_run(1e-2)
    assert joined.joined_running and "RUNNING already" in joined.time_origin
    fig = run_figure(joined)
    assert "the log's first frame, the drive RUNNING already" in fig.axes[3].get_xlabel()
