"""A bus node started as its own process for the vcan sessions (the drive, hdc-boot, the plant
node), with its output in a log file, and the wait until the bus shows it is cycling."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import can

from tests.console.tmux_console import REPO


class NodeProcess:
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


def await_frame(channel: str, frame_id: int, procs: dict[str, NodeProcess],
                timeout_s: float = 600.0) -> None:
    """Until a frame with `frame_id` is on the bus (the plant node runs and SYNCs are
    answered). The plant node's start-up (Python imports, numba) takes tens of seconds in the
    VM, longer than a console waits for a DRIVE_STATUS; timeout_s only guards against a hang,
    and a node that exits meanwhile fails at once, naming the logs."""
    deadline = time.monotonic() + timeout_s
    with can.Bus(interface="socketcan", channel=channel) as bus:
        while time.monotonic() < deadline:
            msg = bus.recv(timeout=1.0)
            if msg is not None and msg.arbitration_id == frame_id:
                return
            dead = [name for name, p in procs.items() if p.proc.poll() is not None]
            assert not dead, f"{dead} exited: see {[p.log.name for p in procs.values()]}"
    raise AssertionError(f"no frame 0x{frame_id:03X} on {channel} within {timeout_s:g} s: see "
                         f"{[p.log.name for p in procs.values()]}")


def plant_node(channel: str, log: Path) -> NodeProcess:
    """The bench's plant as the cycle master on `channel` (hil.bench.plant_node), host-paced:
    during a run each task cycle waits (up to 10 s) for the console's set-point of its period,
    so what a run measures does not depend on the console's thread being on time in a loaded
    VM (CI saw the force step settle in 4 samples, not 3, when a set-point came a task period
    late; tests/bench/test_host_paced.py)."""
    return NodeProcess([sys.executable, "-m", "hil.bench.plant_node", "--interface", "socketcan",
                        "--channel", channel, "--reply-timeout", "0.5", "--host-paced",
                        "--setpoint-timeout", "10"], log)
