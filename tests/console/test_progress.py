"""Progress on the console's long commands (issue 15): `record N` and `trace get` redraw one
line while they work on a terminal (seen in the pane's raw output, carriage returns and
all), erase it before their result, and print none of it when stdout is not a terminal."""
from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

from .tmux_console import HDCON, REPO, TmuxConsole

ERASE = "\r\x1b[2K"


def test_record_and_trace_get_show_progress_on_a_terminal(tmp_path: Path) -> None:
    raw = tmp_path / "pane.raw"
    c = TmuxConsole(["--interface", "loopback", "--store", str(tmp_path / "store.bin")],
                    tmp_path / "home")
    try:
        c.wait_for(r"connected: .*drive IDLE", 60)
        c._tmux("pipe-pane", "-t", "c", "-o", f"cat >> {raw}")   # every byte the pane gets
        out = c.command(f"record {tmp_path / 'x.blf'} 2", r"recorded .*x\.blf \(\d+ frames", 60)
        c.command("trace setup tau1 tau2", r"trace: tau1, tau2", 30)
        c.command("trace arm immediate", r"trace armed", 30)
        deadline = time.monotonic() + 120
        while "trace DONE" not in c.command("trace status", r"trace \w+:", 30):
            assert time.monotonic() < deadline, "the capture never completed"
            time.sleep(0.5)
        c.command(f"trace get {tmp_path / 't.csv'}", r"trace: \d+ samples .*t\.csv", 300)
        time.sleep(0.5)                              # the pipe's last bytes
        screen = c.screen()
    finally:
        c.close()
    stream = raw.read_bytes().decode("utf-8", "replace")
    seconds = [float(x) for x in re.findall(
        re.escape(ERASE) + r"  recording x\.blf: (\d+\.\d) of 2 s, [\d,]+ frames", stream)]
    assert len(set(seconds)) >= 3 and seconds == sorted(seconds), seconds
    assert re.search(r"recorded .*x\.blf \(\d+ frames", out), out
    percent = [int(x) for x in re.findall(re.escape(ERASE) + r"  trace get:\s+(\d+) % ",
                                          stream)]
    assert percent and percent == sorted(percent) and percent[-1] == 100, percent
    # the line is erased before the result: the screen keeps the results alone
    assert "recording x.blf:" not in screen and "trace get:" not in screen, screen[-2000:]


def test_a_pipe_gets_the_result_without_progress(tmp_path: Path) -> None:
    done = subprocess.run(
        [str(HDCON), "--interface", "loopback", "--store", str(tmp_path / "store.bin"),
         "record", str(tmp_path / "x.blf"), "1"], cwd=REPO, capture_output=True, text=True,
        timeout=300, env={"HOME": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stdout + done.stderr
    assert re.search(r"recorded .*x\.blf \(\d+ frames", done.stdout), done.stdout
    assert "\r" not in done.stdout and "\x1b" not in done.stdout
    assert "recording x.blf:" not in done.stdout
