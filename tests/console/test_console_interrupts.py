"""Ctrl-C typed into the console in tmux (issue 15, defects 3 and 4): a foreground `run` and a
timed `record` end, clean up after themselves and say so; the shell goes on."""
from __future__ import annotations

import time
from pathlib import Path

from .tmux_console import loopback_console

TUNING = "hil/scenarios/tuning_session.toml"     # 20 s: long enough to be interrupted


def test_ctrl_c_in_a_foreground_run_disarms_and_puts_the_limits_back(tmp_path: Path) -> None:
    """The run loosens setpoint_max_age (50 -> 250 cycles) for itself; interrupted, the drive
    is IDLE, the console says so, and the limit is 50 again, so a `save` stores 50."""
    c = loopback_console(tmp_path)
    try:
        c.command("get setpoint_max_age", r"setpoint_max_age = 50\b")
        start = len(c.screen())
        c.send(f"run {TUNING}")
        c.wait_for(r"setpoint_max_age: 50 -> 250", 120, after=start)
        c.wait_for(r"t =\s+\d+\.\d\d s", 120, after=start)    # the task is RUNNING
        c.key("C-c")
        c.wait_for(r"run interrupted.*", 120, after=start)
        said = c.wait_for(r"^hdcon> $", 60, after=start)[start:]
        c.command("status", r"state IDLE\s+faults none", 30)
        out = c.command("get setpoint_max_age", r"setpoint_max_age = \d+", 30)
        assert "setpoint_max_age = 50" in out, out
        line = next(ln for ln in said.splitlines() if "run interrupted" in ln)
        assert "drive IDLE" in line and "drive RUNNING" not in line, said
        assert "run interrupted (Ctrl-C) at t = " in line, said
        assert "setpoint_max_age back to 50" in line, said
        c.command("save", r"saved: store #1", 30)
    finally:
        c.close()
    again = loopback_console(tmp_path)               # what was saved is what boots
    try:
        again.command("get setpoint_max_age", r"setpoint_max_age = 50\b", 30)
    finally:
        again.close()


def test_ctrl_c_in_a_timed_record_stops_the_recording(tmp_path: Path) -> None:
    log = tmp_path / "long.asc"
    c = loopback_console(tmp_path)
    try:
        c.send(f"record {log} 600")
        deadline = time.monotonic() + 60
        while not (log.exists() and log.stat().st_size > 2000):   # frames are coming in
            assert time.monotonic() < deadline, c.screen()[-2000:]
            time.sleep(0.2)
        c.key("C-c")
        c.wait_for(r"recording interrupted \(Ctrl-C\) after .* of 600 s: recorded .*long\.asc "
                   r"\(\d+ frames", 60)
        c.wait_for(r"^hdcon> $", 30)
        size = log.stat().st_size
        c.command("record stop", r"error: not recording", 30)
        c.command("status", r"state IDLE", 30)        # bus time passes: nothing more written
        c.command("status", r"state IDLE", 30)
        assert log.stat().st_size == size
        out = c.command(f"plotlog {log} {tmp_path / 'long.png'}", r"plot: .*long\.png|error: .*",
                        120)
        assert "error:" not in out and "time IDLE [s]" in out, out
    finally:
        c.close()
