"""The console tested as a person uses it: typed into tmux, read off the screen, against the
built-in loopback bench (the firmware in-process, its parameter store in a file)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from .session import full_session
from .tmux_console import HDCON, REPO, TmuxConsole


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
    assert r.returncode == 1 and "out of range: 0 .. 500 N m" in r.stdout, r.stdout
    r = _oneshot(tmp_path, "set", "nonsense", "1")
    assert r.returncode == 1 and "no parameter 'nonsense'" in r.stdout, r.stdout


def test_connection_errors_say_what_to_do(tmp_path: Path) -> None:
    r = _oneshot(tmp_path, "--interface", "nosuchbus", "status")
    assert r.returncode == 2 and "no CAN interface 'nosuchbus': use one of" in r.stderr
    assert "socketcan" in r.stderr and "loopback" in r.stderr
    r = _oneshot(tmp_path, "--interface", "virtual", "--channel", "nobody", "status")
    assert r.returncode == 2 and "check that the drive is powered" in r.stdout, r.stdout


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
