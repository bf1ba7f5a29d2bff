"""The console session of tests/console, typed into tmux against the firmware as its own
process (hdc-drive on vcan0, its parameter store in a file) and the bench as another (the
plant node), over real SocketCAN: what an engineer sees with a board on an adapter.

The drive is power-cycled (killed and started again on the same store file) before the
last console: what was saved must be what boots."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from hil.bench.vcan import DRIVE_BINARY
from protocol.dbc import load_database
from tests.console.session import full_session
from tests.console.tmux_console import REPO, TmuxConsole, console_env_ok

SLOW = 10.0   # the VM runs Python about ten times slower than the host


class Process:
    def __init__(self, argv: list[str], log: Path) -> None:
        self.log = log.open("w")
        self.proc = subprocess.Popen(argv, cwd=REPO, stdout=self.log, stderr=subprocess.STDOUT)
        time.sleep(0.5)
        if self.proc.poll() is not None:
            raise RuntimeError(f"{argv[0]} exited at start: {log.read_text()}")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.log.close()


def _drive(channel: str, store: Path, log: Path) -> Process:
    # no SYNC watchdog: the plant node waits for every torque, so a VM slowed by a busy
    # machine is a paused bench, not a dead one (issue 12)
    return Process([str(DRIVE_BINARY), "--interface", channel, "--store", str(store),
                    "--sync-watchdog-ms", "0"], log)


def _wait_for_cycles(channel: str, timeout_s: float = 600.0) -> None:
    """Until the drive's DRIVE_STATUS is on the bus: the plant node runs and SYNCs flow. The
    console's connect waits only 3 s for one, and the plant node's start-up (Python imports,
    numba) takes much longer than that in the VM; timeout_s only guards against a hang."""
    status_id = load_database().get_message_by_name("DRIVE_STATUS").frame_id
    deadline = time.monotonic() + timeout_s
    with can.Bus(interface="socketcan", channel=channel) as bus:
        while time.monotonic() < deadline:
            msg = bus.recv(1.0)
            if msg is not None and msg.arbitration_id == status_id:
                return
    raise AssertionError(f"no DRIVE_STATUS on {channel} within {timeout_s:g} s: see the drive "
                         "and plant logs")


def test_the_console_session_against_hdc_drive_on_vcan(channel: str, tmp_path: Path) -> None:
    why = console_env_ok()
    if why:
        # where vcan exists this is the acceptance test: missing tools fail it, loudly
        pytest.fail(f"the vcan console session cannot run: {why}")
    store = tmp_path / "drive_store.bin"
    procs = {"drive": _drive(channel, store, tmp_path / "drive.log")}
    procs["plant"] = Process([sys.executable, "-m", "hil.bench.plant_node", "--interface", "socketcan",
                              "--channel", channel, "--reply-timeout", "0.5"],
                             tmp_path / "plant.log")
    _wait_for_cycles(channel)
    args = ["--interface", "socketcan", "--channel", channel]
    console = TmuxConsole(args, tmp_path / "home", slow=SLOW)

    def power_cycle_and_reconnect() -> TmuxConsole:
        procs["drive"].stop()
        procs["drive"] = _drive(channel, store, tmp_path / "drive2.log")
        _wait_for_cycles(channel)
        return TmuxConsole(args, tmp_path / "home", slow=SLOW)

    try:
        full_session(console, tmp_path, restart=power_cycle_and_reconnect)
    finally:
        console.close()
        for p in procs.values():
            p.stop()
    assert "parameters loaded from the store" in (tmp_path / "drive2.log").read_text()
