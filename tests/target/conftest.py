"""One suite, three drives (see tests/conftest.py): the drive under test and the emulated arm
on one bus, and a DriveClient for the host's side."""
from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import pytest

from hil.bench.plant_node import PlantNode
from hil.scenario import load_scenario
from host.drive_client import DriveClient

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "hil" / "scenarios" / "paper_section5.toml"


@dataclass
class Target:
    name: str
    client: DriveClient
    plant: PlantNode
    slow: float          # wall-clock allowance factor


def _vcan(config: pytest.Config, store: Path) -> tuple[can.BusABC, can.BusABC, Any]:
    from hil.bench.vcan import DRIVE_BINARY, socketcan_available
    channel = config.getoption("--channel")
    if not socketcan_available(channel):
        pytest.skip(f"--target vcan: no SocketCAN {channel} here (`make hil-vcan` runs this "
                    "suite inside a VM with vcan)")
    # no wall-clock SYNC watchdog: the plant node is the cycle master, and under TCG on a busy
    # machine it may stall longer than any watchdog a real master would need (a paused world)
    proc = subprocess.Popen([str(DRIVE_BINARY), "--interface", channel, "--store", str(store),
                             "--sync-watchdog-ms", "0"], stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    return (can.Bus(interface="socketcan", channel=channel),
            can.Bus(interface="socketcan", channel=channel), proc)


def _real(config: pytest.Config) -> tuple[can.BusABC, can.BusABC, Any]:
    interface = config.getoption("--can-interface")
    if not interface:
        pytest.skip("--target can needs --can-interface and --can-channel (a drive on a real "
                    "adapter); nothing to run here")
    kwargs = {"interface": interface, "channel": config.getoption("--can-channel"),
              "bitrate": config.getoption("--can-bitrate")}
    return can.Bus(**kwargs), can.Bus(**kwargs), None


@pytest.fixture(scope="module")
def target(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[Target]:
    config = request.config
    name = config.getoption("--target")
    scenario = load_scenario(SCENARIO)
    bench = proc = None
    if name == "loopback":
        from hil.bench.loopback import LoopbackBench
        bench = LoopbackBench(store_path=tmp_path_factory.mktemp("store") / "store.bin",
                              with_plant=False).start()
        plant_bus, host_bus = bench.connect(), bench.connect()
        slow = 1.0
    elif name == "vcan":
        plant_bus, host_bus, proc = _vcan(config, tmp_path_factory.mktemp("store") / "store.bin")
        slow = 10.0
    else:
        plant_bus, host_bus, proc = _real(config)
        slow = 1.0
    # host-paced: the plant runs as fast as the drive answers, and each task cycle waits for
    # the host's set-point, so the figures do not depend on the host's thread being on time
    plant = PlantNode(scenario, plant_bus, speed=1e6, reply_timeout_s=0.5,
                      host_paced=True).start()
    client = DriveClient(host_bus, timeout=0.5 * slow)
    try:
        client.wait_status(5.0 * slow)
        yield Target(name, client, plant, slow)
    finally:
        client.close()
        plant.stop()
        if bench is not None:
            bench.stop()
        for bus in (plant_bus, host_bus):
            bus.shutdown()
        if proc is not None:
            proc.terminate()
            proc.wait(timeout=10)
