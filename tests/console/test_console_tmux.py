"""The console tested as a person uses it: typed into tmux, read off the screen, against the
built-in loopback bench (the firmware in-process, its parameter store in a file)."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from protocol.parameter_table import load_parameters

from .session import full_session
from .tmux_console import HDCON, REPO, TmuxConsole

WRITABLE = sum(not p.read_only for p in load_parameters())   # what dump writes


def _console(tmp_path: Path, store: Path) -> TmuxConsole:
    return TmuxConsole(["--interface", "loopback", "--store", str(store)], tmp_path / "home")


def test_a_tuning_session_in_the_interactive_console(tmp_path: Path) -> None:
    store = tmp_path / "store.bin"
    c = _console(tmp_path, store)
    try:
        full_session(c, tmp_path, restart=lambda: _console(tmp_path, store))
    finally:
        c.close()
    history = (tmp_path / "home" / ".hdcon_history").read_text()
    assert "set rho1 80" in history, "the shell keeps its history"


def test_bad_input_never_ends_the_session_and_the_shell_explains(tmp_path: Path) -> None:
    """A broken log, a trace typo, an unknown option: an error line each and the shell goes on
    (a task may be running). Parameters explain themselves, dump and load round-trip."""
    garbage = tmp_path / "garbage.blf"
    garbage.write_bytes(b"not a log at all")
    dump = tmp_path / "tuned.toml"
    c = _console(tmp_path, tmp_path / "store.bin")
    try:
        c.wait_for(r"connected: .*drive IDLE", 30)
        c.command(f"plotlog {garbage}", r"error: .*garbage\.blf: not a readable \.blf log")
        c.command("trace arm rising force_normal", r"error: `trace arm rising` needs SIG and LEVEL")
        c.command("run --bogus", r"error: run does not take --bogus")
        c.command("help rho1", r"rho1: Sliding amplitude rho of joint 1 .*\n.*default 100; live")
        c.command("list changed", r"every parameter has its default value")
        c.command("set rho1 80", r"rho1 = 80 N m")
        c.command("list changed", r"rho1\s+80\*")
        c.command(f"dump {dump}", rf"dumped {WRITABLE} parameters \(1 not at their default\)")
        c.command("defaults", r"defaults restored")
        c.command(f"load {dump}", rf"loaded 1 changed of {WRITABLE} parameters")
        c.command("get RHO1", r"rho1 = 80 N m")
        c.command("run --background", r"in the background", 60)
        # the notice comes at a prompt; the 1.5 s task takes what the bench takes (never less
        # than real time, more on a busy machine), not a number of commands
        deadline = time.monotonic() + 120 * c.slow
        while "[run] the background task ended" not in c.screen():
            c.command("status", r"state \w+", 15)
            assert time.monotonic() < deadline, c.screen()[-2000:]
            time.sleep(0.5)
        assert "[run] the background task ended: completed" in c.screen(), c.screen()[-2000:]
        c.command("run result", r"faults seen", 30)
        c.command("quit", r"not saved: the defaults restored, rho1 changed since the last save",
                  15)                                  # `defaults`, then `load`: not saved
        c.send("quit")
        c.wait_for(r"CONSOLE-EXITED 0", 15)
    finally:
        c.close()


def _oneshot(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(HDCON), "--store", str(tmp_path / "store.bin"), *args],
                          cwd=REPO, capture_output=True, text=True, timeout=120,
                          env={"HOME": str(tmp_path), "PATH": "/usr/bin:/bin"})


def test_one_shot_subcommands_for_scripts(tmp_path: Path) -> None:
    r = _oneshot(tmp_path, "set", "rho2", "42")
    assert r.returncode == 0 and "rho2 = 42 N m" in r.stdout, r.stdout + r.stderr
    r = _oneshot(tmp_path, "get", "rho2")    # a new process: the loopback drive rebooted
    assert "rho2 = 100 N m" in r.stdout, "not saved, so not kept"
    r = _oneshot(tmp_path, "set", "rho2", "42", ";", "save")
    assert r.returncode == 0 and "saved: store #1" in r.stdout, r.stdout + r.stderr
    r = _oneshot(tmp_path, "get", "rho2", "store_state")
    assert "rho2 = 42 N m" in r.stdout and "store_state = loaded" in r.stdout, r.stdout
    r = _oneshot(tmp_path, "set", "rho2", "-1")
    assert r.returncode == 1 and "out of range: 0 .. 500 N m" in r.stderr, r.stderr
    r = _oneshot(tmp_path, "set", "nonsense", "1")
    assert r.returncode == 1 and "no parameter 'nonsense'" in r.stderr, r.stderr


def test_a_monitor_into_a_pipe_is_plain_snapshots(tmp_path: Path) -> None:
    r = _oneshot(tmp_path, "monitor", "2.5")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "\x1b" not in r.stdout, "no cursor codes into a pipe or a log"
    assert r.stdout.count("HDC drive monitor") >= 2, r.stdout


def test_connection_errors_say_what_to_do(tmp_path: Path) -> None:
    r = _oneshot(tmp_path, "--interface", "nosuchbus", "status")
    assert r.returncode == 2 and "no CAN interface 'nosuchbus': use one of" in r.stderr
    assert "socketcan" in r.stderr and "loopback" in r.stderr
    r = _oneshot(tmp_path, "--interface", "virtual", "--channel", "nobody", "status")
    assert r.returncode == 2 and "check that the drive is powered" in r.stderr, r.stderr


def test_a_store_file_of_another_geometry_is_refused_untouched(tmp_path: Path) -> None:
    store = tmp_path / "store.bin"
    store.write_bytes(b"\x00" * 100)
    r = _oneshot(tmp_path, "status")
    assert r.returncode == 2 and "4096-byte store file" in r.stderr, r.stderr
    assert store.read_bytes() == b"\x00" * 100


def test_the_console_script_is_installed() -> None:
    r = subprocess.run([sys.executable, "-m", "host.console", "--help"], capture_output=True,
                       text=True, cwd=REPO)
    assert r.returncode == 0 and "--interface" in r.stdout and "loopback" in r.stdout
