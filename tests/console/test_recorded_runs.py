"""Recorded runs, typed into the console in tmux: their time axis is the drive's cycle count
(issue 15, defect 1), an .asc log has times relative to its start (defect 2), and `record`
writes every format `plotlog` reads back, .mf4 included, refusing what it cannot (defect 7)."""
from __future__ import annotations

import re
from pathlib import Path

import can
import numpy as np

from .tmux_console import TmuxConsole

PAPER_TASK_S = 1.5       # hil/scenarios/paper_section5.toml: the console's default task
TUNING = "hil/scenarios/tuning_session.toml"
# an .asc event line: "<seconds> <channel> <id> Rx d <dlc> <bytes>"
ASC_EVENT = re.compile(r"^\s*(\d+\.\d+)\s+\d+\s+[0-9A-Fa-f]+x?\s+(Rx|Tx)\s", re.M)


def _console(tmp_path: Path, *args: str) -> TmuxConsole:
    c = TmuxConsole(["--interface", "loopback", "--store", str(tmp_path / "store.bin"),
                     *args], tmp_path / "home")
    c.wait_for(r"connected: .*drive IDLE", 60)
    return c


def _rows(text: str, label: str) -> list[list[str]]:
    """The cells after `label` of every table row that starts with it."""
    return [line[len(label):].split() for line in text.splitlines()
            if line.startswith(label)]


def _figure(text: str, label: str) -> list[str]:
    rows = _rows(text, label)
    assert rows, f"no row {label!r} in:\n{text}"
    return rows[-1]


def test_two_recordings_of_one_task_overlay_on_the_drive_clock(tmp_path: Path) -> None:
    """The same task recorded on a bench at 0.4x real time and on one at full speed: the
    wall clock differs by 2.5x, the drive's cycles do not. `compare` puts both on the drive's
    clock: the same duration (the task's), the same segments, sample for sample."""
    slow, fast = tmp_path / "slow.asc", tmp_path / "fast.blf"
    c = _console(tmp_path, "--speed", "0.4")
    try:
        out = c.command(f"run --record {slow}", r"faults seen", 300)
        assert "completed" in out, out
        assert _figure(out, "duration [s]") == ["1.5"], out    # `run`'s own summary
        c.send("quit")
        c.wait_for(r"CONSOLE-EXITED 0", 30)
    finally:
        c.close()
    c = _console(tmp_path)
    try:
        out = c.command(f"run --record {fast}", r"faults seen", 300)
        assert "completed" in out and _figure(out, "duration [s]") == ["1.5"], out
        out = c.command(f"compare {slow} {fast} {tmp_path / 'ab.png'}", r"plot: .*ab\.png", 120)
    finally:
        c.close()
    assert "times: drive cycles (SYNC) x 1 ms" in out, out
    assert _figure(out, "duration [s]") == [f"{PAPER_TASK_S:g}", f"{PAPER_TASK_S:g}", "0"], out
    assert _figure(out, "time RUNNING [s]") == ["1.5", "1.5", "0"], out
    segments = [_figure(out, f"seg {i} t [s]") for i in range(3)]
    assert segments == [["0.000..0.400"] * 2 + ["-"], ["0.400..1.000"] * 2 + ["-"],
                        ["1.000..1.500"] * 2 + ["-"]], out
    # the same dead-beat step in both: settled in 3 task samples
    assert _figure(out, "seg 1 force settle [samples]") == ["3", "3", "0"], out

    # sample for sample: the force samples of both runs at the same task instants
    from host.bus_log import read_bus_log
    a, b = (read_bus_log(p, joint_period_s=0.001).task_run(0.01) for p in (slow, fast))
    ta, tb = a.series("FORCE_MEAS", "fx").t, b.series("FORCE_MEAS", "fx").t
    assert len(ta) == len(tb) == round(PAPER_TASK_S / 0.01)
    assert max(abs(x - y) for x, y in zip(ta, tb)) < 1e-5, "each at its cycle's instant"
    assert a.duration_s == b.duration_s == PAPER_TASK_S

    # ... and so in the figure `compare` draws: both runs' lines at the same instants, over
    # the task's duration
    from hil.scenario import load_scenario
    from host.run_plots import compare_figure
    from host.run_summary import Arm
    task = load_scenario()
    fig = compare_figure(a, b, labels=("slow", "fast"), surface=task.surface,
                         arm=Arm(task.arm.l1, task.arm.l2))
    for ax, name in ((fig.axes[0], "force_normal"), (fig.axes[1], "velocity_tangential"),
                     (fig.axes[2], "tau1")):
        lines = {ln.get_label(): ln.get_xdata() for ln in ax.get_lines()}
        slow_x, fast_x = lines[f"slow: {name}"], lines[f"fast: {name}"]
        assert len(slow_x) == len(fast_x), (name, len(slow_x), len(fast_x))
        apart = np.flatnonzero(abs(slow_x - fast_x) >= 1e-5)
        assert not apart.size, f"{name}: samples {apart[:5]} at {slow_x[apart[:5]]} vs " \
            f"{fast_x[apart[:5]]}"
        assert -1e-9 <= min(slow_x) and max(slow_x) < PAPER_TASK_S, name


def _asc_times(path: Path) -> list[float]:
    return [float(m.group(1)) for m in ASC_EVENT.finditer(path.read_text())]


def test_asc_recordings_count_from_their_start_and_never_go_back(tmp_path: Path) -> None:
    """The console stamps its own frames after sending them, the bus stamps the ones it
    receives: in the order the console saw them, time went backwards now and then, and
    python-can's ASC writer wrote a frame older than the first with its Unix time (1.8e9 s).
    Both `record` and `run --record` write times from 0, in order; `plotlog` reads them."""
    c = _console(tmp_path)
    bg, run = tmp_path / "background.asc", tmp_path / "run.asc"
    try:
        c.command(f"run {TUNING} --background", r"in the background", 120)
        c.command(f"record {bg} 2", r"recorded .*background\.asc", 60)
        c.command("run stop", r"task stopped|error: no task is running", 60)
        c.command("status", r"state IDLE", 30)
        c.command(f"run --record {run}", r"faults seen", 300)
        out = c.command(f"plotlog {bg} {tmp_path / 'bg.png'}", r"plot: .*bg\.png", 120)
    finally:
        c.close()
    for path in (bg, run):
        times = _asc_times(path)
        assert len(times) > 1000, path
        backwards = sum(1 for x, y in zip(times, times[1:]) if y < x)
        assert backwards == 0, f"{path.name}: {backwards} frames stamped before the one before"
        assert max(times) < 60.0, f"{path.name}: an absolute timestamp {max(times)} s"
        assert times[0] == 0.0
        frames = list(can.LogReader(path))       # python-can reads it back whole
        assert len(frames) == len(times)
    # 2 s of wall clock at (at most) real time: about 2 s of drive cycles (the recording
    # starts and stops a few ms around its 2 s, and the bench catches up after a stall), not
    # the 1.8e9 s of an absolute timestamp
    assert 0.0 < float(_figure(out, "duration [s]")[0]) < 2.5, out


def test_every_recording_format_is_written_and_read_back(tmp_path: Path) -> None:
    """.blf .asc .log .csv .trc and .mf4 (asammdf) are recorded and summarised by `plotlog`;
    .txt (a printout python-can cannot read) and a folder that does not exist are refused
    with what to do, and nothing is created."""
    formats = (".mf4", ".blf", ".asc", ".log", ".csv", ".trc")
    c = _console(tmp_path)
    said: dict[str, str] = {}
    counted: dict[str, int] = {}
    missing = tmp_path / "no_such_folder" / "x.blf"
    try:
        out = c.command(f"record {tmp_path / 'notes.txt'} 1", r"error: .*|recorded .*", 30)
        assert "cannot record .txt files" in out and "printout" in out, out
        assert "plotlog" in out and ".blf" in out, out
        out = c.command(f"record {missing}", r"error: .*|recording to .*", 30)
        assert "no_such_folder' does not exist" in out and "mkdir -p" in out, out
        out = c.command(f"run --record {missing}", r"error: .*|faults seen", 300)
        assert "does not exist" in out and "running" not in out, out    # before the task
        c.command(f"run {TUNING} --background", r"in the background", 120)
        for suffix in formats:
            path = tmp_path / f"rec{suffix}"
            out = c.command(f"record {path} 1",
                            rf"recorded .*rec\{suffix} \((\d+) frames|error: .*", 60)
            assert "error:" not in out, out
            counted[suffix] = frames = int(re.findall(r"\((\d+) frames", out)[-1])
            assert sum(1 for _ in can.LogReader(path)) == frames, suffix
            said[suffix] = c.command(f"plotlog {path} {tmp_path / (suffix[1:] + '.png')}",
                                     r"plot: .*\.png|error: .*", 120)
        c.command("run stop", r"task stopped|error: no task is running", 60)
    finally:
        c.close()
    assert not (tmp_path / "notes.txt").exists() and not missing.parent.exists()
    for suffix in formats:
        assert "time RUNNING [s]" in said[suffix] and "error:" not in said[suffix], said[suffix]
    # the MDF4 file is one asammdf itself opens (as its GUI does), every frame in it
    from asammdf import MDF
    with MDF(tmp_path / "rec.mf4") as mdf:
        ids = mdf.get("CAN_DataFrame.ID").samples
    assert len(ids) == counted[".mf4"] and 0x080 in set(int(i) for i in ids)   # SYNC
