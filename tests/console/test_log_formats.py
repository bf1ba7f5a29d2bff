"""`record` in every format python-can writes, typed in tmux: a task run recorded by
`run --record` in the format while a background `record` writes the same bus as candump .log
(the source), then `plotlog` on it. The recording decodes to the source's run signal for
signal, sample for sample, and `plotlog` reads it as the task ran (issue 15: every log format
read back by `plotlog` / `compare` with the same decoded signals). `export` writes the decoded
run as CSV, MF4 and MCAP, each opened here with its reader library. The .log is also what
`cantools plot` reads (the README's command, run here without a display)."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from .tmux_console import REPO, TmuxConsole

FORMATS = (".blf", ".asc", ".log", ".trc", ".csv", ".mf4")
EXPORTS = (".csv", ".mf4", ".mcap")       # `export`: the decoded run
TASK_S, JOINT_S, PAPER_TASK_S = 0.01, 0.001, 1.5


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    """One console: for each format a recorded paper task, and what `plotlog` said of it."""
    out = tmp_path_factory.mktemp("formats")
    c = TmuxConsole(["--interface", "loopback", "--store", str(out / "store.bin")],
                    out / "home")
    said: dict[str, str] = {}
    try:
        c.wait_for(r"connected: .*drive IDLE", 60)
        for suffix in FORMATS:
            name = suffix[1:]
            c.command(f"record {out / f'source_{name}.log'}", r"recording to .*|error: .*", 30)
            run = c.command(f"run --record {out / f'run{suffix}'}",   # this run's summary
                            r"running .*\n(.*\n)*.*faults seen|error: .*", 300)
            assert "completed" in run, run
            c.command("record stop", r"recorded .*source_", 60)
            said[suffix] = c.command(f"plotlog {out / f'run{suffix}'} {out / f'{name}.png'}",
                                     r"plot: .*\.png|error: .*", 120)
        for suffix in EXPORTS:
            said[f"export{suffix}"] = c.command(
                f"export {out / 'run.blf'} {out / f'x{suffix}'}",
                rf"exported .* -> .*x\{suffix}$|error: .*x\{suffix}", 120)
        said["export.txt"] = c.command(f"export {out / 'run.blf'} {out / 'x.txt'}",
                                       r"exported .* -> .*x\.txt$|error: .*x\.txt", 60)
    finally:
        c.close()
    return out, said


def _row(text: str, label: str) -> list[str]:
    rows = [ln[len(label):].split() for ln in text.splitlines() if ln.startswith(label)]
    assert rows, f"no row {label!r} in:\n{text}"
    return rows[-1]


@pytest.mark.parametrize("suffix", FORMATS)
def test_a_recorded_run_reads_back_as_its_source(session, suffix: str) -> None:
    from host.bus_log import read_bus_log
    out, said = session
    text = said[suffix]
    assert "error:" not in text, text
    assert "times: drive cycles (SYNC) x 1 ms; the run: 0 = drive RUNNING" in text, text
    assert _row(text, "duration [s]") == [f"{PAPER_TASK_S:g}"], text
    assert [_row(text, f"seg {i} t [s]") for i in range(3)] == \
        [["0.000..0.400"], ["0.400..1.000"], ["1.000..1.500"]], text

    run = read_bus_log(out / f"run{suffix}", joint_period_s=JOINT_S).task_run(TASK_S)
    source = read_bus_log(out / f"source_{suffix[1:]}.log",
                          joint_period_s=JOINT_S).task_run(TASK_S)
    assert run.duration_s == pytest.approx(PAPER_TASK_S)
    assert run.e2e_rejects == 0
    # the background recording goes on after the task's end (until `record stop`; the drive
    # runs until the host's DISARM lands): compared over the task's window
    compared = 0
    for message, by_signal in source.signals.items():
        for name, whole in by_signal.items():
            keep = whole.t < run.duration_s - 1e-9
            want = type(whole)(whole.t[keep], whole.y[keep])
            got = run.series(message, name)
            np.testing.assert_allclose(got.t, want.t, rtol=0, atol=1e-9,
                                       err_msg=f"{message}.{name} t")
            np.testing.assert_array_equal(got.y, want.y, err_msg=f"{message}.{name}")
            compared += len(want) > 0
    assert compared >= 15
    assert len(run.series("FORCE_MEAS", "fy")) == round(PAPER_TASK_S / TASK_S)


def test_the_mf4_recording_opens_in_asammdf(session) -> None:
    from asammdf import MDF
    import can
    out, _ = session
    frames = sum(1 for _ in can.LogReader(out / "run.mf4"))
    with MDF(out / "run.mf4") as mdf:
        ids = mdf.get("CAN_DataFrame.ID").samples
    assert len(ids) == frames and 0x080 in {int(i) for i in ids}     # SYNC among them


def test_cantools_plot_reads_the_candump_log(session) -> None:
    """The README's command: `cantools plot` decodes our .log with the DBC, headless with
    -o (a PNG instead of a window); it names no line it could not parse or decode."""
    out, _ = session
    png = out / "cantools.png"
    with open(out / "run.log", "rb") as log:
        done = subprocess.run(
            [sys.executable, "-m", "cantools", "plot", "protocol/hdc.dbc",
             "FORCE_MEAS.fy", "TASK_SETPOINT.f_d", "-", "TORQUE_CMD.tau*", "-o", str(png)],
            stdin=log, capture_output=True, text=True, cwd=REPO, timeout=300,
            env={**os.environ, "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stderr
    assert not re.search(r"[Ff]ailed|invalid|[Uu]nknown", done.stdout + done.stderr), \
        done.stdout + done.stderr
    assert png.stat().st_size > 10_000


def test_export_writes_the_decoded_run_for_other_tools(session) -> None:
    """`export` of the .blf run: CSV with units in its header, MF4 that asammdf opens, MCAP
    that the mcap reader opens, each with the run's signals on the drive's clock."""
    import json

    from asammdf import MDF
    from mcap.reader import make_reader

    from protocol import signals
    out, said = session
    for suffix in EXPORTS:
        text = said[f"export{suffix}"]
        assert re.search(rf"exported \d+ signals .* -> .*x\{suffix}", text), text
    assert "error: " in said["export.txt"] and ".csv, .mf4, .mcap" in said["export.txt"]
    assert not (out / "x.txt").exists()

    header = (out / "x.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(out / "x.csv", delimiter=",", skiprows=1)
    assert header[0] == "t [s]" and "force_normal [N]" in header and "tau1 [N m]" in header
    assert all(signals.column(cell.partition(" [")[0]) == cell for cell in header)
    assert data.shape[0] == round(PAPER_TASK_S / JOINT_S)
    assert np.allclose(data[:, 0], np.arange(data.shape[0]) * JOINT_S)
    f_d = data[:, header.index("force_desired [N]")]
    assert f_d[300] == 10.0 and f_d[500] == 20.0           # the task's step at 0.4 s

    with MDF(out / "x.mf4") as mdf:
        force = mdf.get("force_normal")
        assert force.unit == "N" and len(force.samples) == round(PAPER_TASK_S / TASK_S)
        assert np.allclose(force.timestamps, np.arange(len(force.samples)) * TASK_S)
        assert mdf.get("velocity_desired").unit == "m/s"

    with open(out / "x.mcap", "rb") as f:
        reader = make_reader(f)
        stamps = [m.log_time for _, ch, m in reader.iter_messages()
                  if ch.topic == "/hdc/FORCE_MEAS"]
        summary = reader.get_summary()
    assert stamps == [k * 10_000_000 for k in range(round(PAPER_TASK_S / TASK_S))]
    units = {name: prop["unit"] for s in summary.schemas.values()
             for name, prop in json.loads(s.data)["properties"].items()}
    assert units["force_y"] == "N" and units["tau2"] == "N m" and units["qd1"] == "rad/s"
