"""The console session of tests/console, typed into tmux against the firmware as its own
process (hdc-drive on vcan0, its parameter store in a file) and the bench as another (the
plant node), over real SocketCAN: what an engineer sees with a board on an adapter.

The drive is power-cycled (killed and started again on the same store file) before the
last console: what was saved must be what boots."""
from __future__ import annotations

from pathlib import Path

import pytest

from hil.bench.vcan import DRIVE_BINARY
from protocol.dbc import load_database
from tests.console.session import full_session
from tests.console.tmux_console import TmuxConsole, console_env_ok
from tests.vcan.node_process import NodeProcess, await_frame, plant_node

SLOW = 10.0   # the VM runs Python about ten times slower than the host
STATUS_ID = load_database().get_message_by_name("DRIVE_STATUS").frame_id


def _drive(channel: str, store: Path, log: Path) -> NodeProcess:
    # no SYNC watchdog: the plant node waits for every torque, so a VM slowed by a busy
    # machine is a paused bench, not a dead one (issue 12)
    return NodeProcess([str(DRIVE_BINARY), "--interface", channel, "--store", str(store),
                        "--sync-watchdog-ms", "0"], log)


def test_the_console_session_against_hdc_drive_on_vcan(channel: str, tmp_path: Path) -> None:
    why = console_env_ok()
    if why:
        # where vcan exists this is the acceptance test: missing tools fail it, loudly
        pytest.fail(f"the vcan console session cannot run: {why}")
    store = tmp_path / "drive_store.bin"
    procs = {"drive": _drive(channel, store, tmp_path / "drive.log")}
    procs["plant"] = plant_node(channel, tmp_path / "plant.log")
    # the console's connect waits only 3 s for a DRIVE_STATUS: start it once they flow
    await_frame(channel, STATUS_ID, procs)
    args = ["--interface", "socketcan", "--channel", channel]
    console = TmuxConsole(args, tmp_path / "home", slow=SLOW)

    def power_cycle_and_reconnect() -> TmuxConsole:
        procs["drive"].stop()
        procs["drive"] = _drive(channel, store, tmp_path / "drive2.log")
        await_frame(channel, STATUS_ID, procs)
        return TmuxConsole(args, tmp_path / "home", slow=SLOW)

    try:
        full_session(console, tmp_path, restart=power_cycle_and_reconnect)
    finally:
        console.close()
        for p in procs.values():
            p.stop()
    assert "parameters loaded from the store" in (tmp_path / "drive2.log").read_text()
