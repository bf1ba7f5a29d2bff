"""Driving the console as a person does: in a tmux pane, with send-keys and capture-pane.

Shared by the loopback tests (tests/console) and the vcan tests (tests/vcan), so the same
session is typed against the in-process bench and against hdc-drive on vcan0."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
HDCON = Path(sys.executable).parent / "hdcon"


def tmux_available() -> bool:
    return shutil.which("tmux") is not None


class TmuxConsole:
    """One hdcon session in a detached tmux server of its own (its own socket)."""

    def __init__(self, args: list[str], home: Path, *, width: int = 120, height: int = 60,
                 slow: float = 1.0, env: dict[str, str] | None = None) -> None:
        """env: more environment variables for the console (e.g. python-can's CAN_INTERFACE)."""
        self.socket = f"hdcon-test-{uuid.uuid4().hex[:8]}"
        self.home = home
        self.slow = slow    # timeouts scale with it (10 in the VM, where Python is slower)
        home.mkdir(parents=True, exist_ok=True)
        env = " ".join(f"{k}={shlex.quote(v)}" for k, v in
                       {"HOME": str(home), "TERM": "xterm-256color", **(env or {})}.items())
        cmd = f"cd {shlex.quote(str(REPO))} && env {env} {shlex.quote(str(HDCON))} " \
              + " ".join(shlex.quote(a) for a in args) + "; echo CONSOLE-EXITED $?; sleep 600"
        self._tmux("new-session", "-d", "-s", "c", "-x", str(width), "-y", str(height), cmd)
        self._tmux("set-option", "-t", "c", "history-limit", "20000")

    def _tmux(self, *args: str) -> str:
        return subprocess.run(["tmux", "-L", self.socket, *args], check=True,
                              capture_output=True, text=True).stdout

    def screen(self) -> str:
        """Everything the pane shows, scroll-back included."""
        return self._tmux("capture-pane", "-p", "-J", "-S", "-20000", "-t", "c")

    def send(self, keys: str, enter: bool = True) -> None:
        self._tmux("send-keys", "-t", "c", "-l", keys)
        if enter:
            self._tmux("send-keys", "-t", "c", "Enter")

    def key(self, name: str) -> None:
        self._tmux("send-keys", "-t", "c", name)

    def wait_for(self, pattern: str, timeout: float = 10.0, after: int = 0) -> str:
        """Wait until the screen (from character `after`) matches the regex; return it."""
        deadline = time.monotonic() + timeout * self.slow
        text = ""
        while time.monotonic() < deadline:
            text = self.screen()
            if re.search(pattern, text[after:], re.M):
                return text
            time.sleep(0.1)
        raise AssertionError(f"{pattern!r} did not appear within {timeout * self.slow:g} s; "
                             f"the pane shows:\n{text[-3000:]}")

    def command(self, line: str, expect: str, timeout: float = 10.0) -> str:
        """Type a command at the prompt; wait for `expect` after it and the next prompt."""
        start = len(self.screen().rstrip())
        self.send(line)
        text = self.wait_for(expect, timeout, after=max(0, start - 200))
        self.wait_for(r"^hdcon> $", timeout, after=max(0, start))
        return text[start:]

    def close(self) -> None:
        subprocess.run(["tmux", "-L", self.socket, "kill-server"], capture_output=True)


def loopback_console(tmp_path: Path) -> TmuxConsole:
    """A console on the loopback bench with its store in tmp_path, connected and IDLE."""
    c = TmuxConsole(["--interface", "loopback", "--store", str(tmp_path / "store.bin")],
                    tmp_path / "home")
    c.wait_for(r"connected: .*drive IDLE", 60)
    return c


def console_env_ok() -> str | None:
    """Why the tmux tests cannot run here, or None."""
    if not tmux_available():
        return "tmux is not installed (apt-get install tmux)"
    if not HDCON.exists():
        return f"{HDCON} is missing: `make venv` installs the console"
    return None


os.environ.setdefault("HDC_SLOW", "1")
