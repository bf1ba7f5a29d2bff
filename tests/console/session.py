"""The console session a tuning engineer types, with what they must see: one script, run
against the loopback bench (tests/console) and against hdc-drive on vcan (tests/vcan)."""
from __future__ import annotations

import re
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .tmux_console import TmuxConsole

TUNING = "hil/scenarios/tuning_session.toml"


def _cycles(text: str) -> list[int]:
    return [int(c) for c in re.findall(r"cycle\s+(\d+)", text)]


def parameters_and_refusals(c: TmuxConsole) -> None:
    c.wait_for(r"connected: .*drive IDLE", 30)
    out = c.command("list sliding", r"tau_max2")
    assert re.search(r"rho1\s+100\s+0 \.\. 500 N m\s+live\s+sliding", out), out
    assert re.search(r"nominal_model\s+paper\s+paper \| full\s+locked", out), out
    # tab completion: "rh" completes to the common prefix "rho"
    c.send("get rh", enter=False)
    c.key("Tab")
    c.wait_for(r"hdcon> get rho$", 5)
    c.send("2")
    c.wait_for(r"rho2 = 100 N m", 10)
    c.command("set rho1 80", r"rho1 = 80 N m")
    out = c.command("set rho1 9999", r"error: .*out of range: 0 \.\. 500 N m")
    c.command("get rho1", r"rho1 = 80 N m")
    c.command("set law sideways", r"error: law takes deadbeat \| continuous")


def state_machine(c: TmuxConsole) -> None:
    """Arm and disarm; an emergency stop latches, is explained, and clears back to IDLE."""
    c.command("arm", r"drive ARMED", 15)
    c.command("disarm", r"drive IDLE", 15)
    c.command("estop", r"emergency stop sent; drive ESTOP", 15)
    out = c.command("status", r"ESTOP: EMERGENCY_STOP received; check .*\n", 15)
    assert re.search(r"state ESTOP\s+faults ESTOP", out), out
    c.command("arm", r"error: .*ARMED.*`clear` clears it", 15)   # ESTOP is latched
    c.command("clear", r"drive IDLE", 15)
    c.command("status", r"state IDLE\s+faults none", 15)


def tune_while_running(c: TmuxConsole, out_dir: Path) -> None:
    """A slow task in the background; a locked parameter refused, a live one taken; a recorded
    log plotted; the live monitor updating; a trace of a force step.

    Nothing here races the task's clock: the bench never runs faster than real time, so what
    is done within a few commands of `run` (the prompt comes back once the drive is RUNNING)
    happens early in its 20 s, and the steps that take long on a busy machine (the trace's
    downloads and plot) come after anything that needs the task still running."""
    out = c.command(f"run {TUNING} --background", r"in the background|error: .*", 60)
    assert "in the background" in out, out
    c.command("status", r"state RUNNING", 30)
    c.command("set ts 0.005", r"refused while the drive is RUNNING: ts is locked", 15)
    c.command("get ts", r"ts = 0\.01 s")
    c.command("set rho2 90", r"rho2 = 90 N m")          # live: taken while running

    # a trace of the task's next force step (10 -> 20 N at t = 4 s, every 4 s), armed early
    c.command("trace setup force_normal force_desired", r"trace: force_normal, force_desired")
    c.command("trace arm step force_desired 5 --pre 20", r"trace armed: step on force_desired")

    # a log recorded while the drive runs: its window holds RUNNING time
    log = out_dir / "tuning.blf"
    c.command(f"record {log} 1.5", r"recorded .*tuning\.blf", 30)
    out = c.command(f"plotlog {log} {out_dir / 'tuning.png'}", r"plot: .*tuning\.png", 60)
    assert re.search(r"time RUNNING \[s\]", out), out
    assert (out_dir / "tuning.png").stat().st_size > 10_000

    # the monitor redraws in place: the cycle it shows must advance while we watch
    c.send("monitor 4")
    mark = "hdcon> monitor 4"
    first = c.wait_for(r"monitor 4\n(.*\n)*.*cycle\s+\d+", 10)
    seen = _cycles(first[first.rfind(mark):])[-1:]
    until = time.monotonic() + 20 * c.slow
    while time.monotonic() < until:          # what it shows while it runs (4 s)
        now = c.screen()
        now = now[now.rfind(mark):]
        seen += _cycles(now)[-1:]
        if "hdcon> " in now[len(mark):]:
            break
        time.sleep(0.2)
    final = c.wait_for(r"monitor 4\n(.*\n)*hdcon> $", 20)
    final = final[final.rfind(mark):]
    seen.append(_cycles(final)[-1])
    assert max(seen) > seen[0], seen
    assert "state  RUNNING" in final and "faults none" in final, final
    assert final.count("HDC drive monitor") == 1, f"the monitor must redraw in place:\n{final}"

    deadline = time.monotonic() + 90 * c.slow
    while True:
        out = c.command("trace status", r"trace \w+:")
        if "trace DONE" in out:
            break
        assert time.monotonic() < deadline, out
        time.sleep(1.0)
    csv = out_dir / "step.csv"
    c.command(f"trace get {csv}", r"trace: 2048 samples of force_normal, force_desired", 120)
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    t, f, fd = data[:, 0], data[:, 1], data[:, 2]
    assert abs(t[0] + 0.409) < 1e-9 and np.all(np.diff(t) > 0)  # 20 % before the trigger
    step = np.flatnonzero(np.abs(np.diff(fd)) > 5.0)
    assert len(step) == 1, "one set-point step in the capture"
    assert abs(fd[step[0]] - fd[step[0] + 1]) == 10.0
    after = f[t > 0.2]                       # 20 task periods after the step: settled
    assert np.all(np.abs(after - fd[t > 0.2]) < 1.0), "the force follows F_d after the step"
    c.command(f"trace get {out_dir / 'step.png'}", r"-> .*step\.png", 120)
    assert (out_dir / "step.png").stat().st_size > 10_000

    # the task is stopped, or (a slow console on a fast bench) has completed its 20 s
    out = c.command("run stop", r"task stopped|error: no task is running", 30)
    if "no task is running" in out:
        assert "[run] the background task ended: completed" in c.screen(), c.screen()[-3000:]
    c.command("status", r"state IDLE", 15)


def paper_task_and_compare(c: TmuxConsole, out_dir: Path) -> None:
    """The paper's task from the console, twice with different rho, and the two compared."""
    a, b = out_dir / "paper_rho80.asc", out_dir / "paper_rho100.asc"
    out = c.command(f"run --record {a}", r"faults seen", 240)
    assert "completed" in out, out
    # the dead-beat force loop: the 10 -> 20 N step settles in 3 samples, as designed
    assert re.search(r"seg 1 force settle \[samples\]\s+3\b", out), out
    assert re.search(r"seg 2 vel settle \[samples\]\s+2\b", out), out
    c.command("set rho1 100", r"rho1 = 100 N m")
    c.command(f"run --record {b}", r"faults seen", 240)
    out = c.command(f"compare {a} {b} {out_dir / 'compare.png'}", r"plot: .*compare\.png", 60)
    assert "paper_rho80" in out and "paper_rho100" in out, out
    assert (out_dir / "compare.png").stat().st_size > 10_000


def save_and_quit(c: TmuxConsole) -> int:
    out = c.command("save", r"saved: store #(\d+)", 15)
    seq = int(re.findall(r"saved: store #(\d+)", out)[-1])
    c.send("quit")
    c.wait_for(r"CONSOLE-EXITED 0", 15)
    return seq


def full_session(c: TmuxConsole, out_dir: Path,
                 restart: Callable[[], TmuxConsole] | None = None) -> None:
    parameters_and_refusals(c)
    state_machine(c)
    tune_while_running(c, out_dir)
    paper_task_and_compare(c, out_dir)
    c.command("set rho1 77", r"rho1 = 77 N m")
    seq = save_and_quit(c)
    if restart is not None:
        again = restart()
        try:
            again.wait_for(rf"parameters: loaded \(store #{seq}\)", 30)
            again.command("get rho1 rho2", r"rho2 = 90 N m")
            assert "rho1 = 77 N m" in again.screen()
        finally:
            again.close()
