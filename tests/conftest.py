"""Options for the whole suite.

--target picks what tests/target talks to (the same tests, three drives):
  loopback  the firmware in-process on a python-can virtual bus (default; runs anywhere)
  vcan      hdc-drive as its own process on SocketCAN --channel (default vcan0; `make hil-vcan`)
  can       a real drive on a real adapter: --can-interface/--can-channel (python-can names)
In every case the emulated arm (hil.bench.plant_node) is the plant on the same bus."""
from __future__ import annotations

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("hdc target")
    group.addoption("--target", choices=("loopback", "vcan", "can"), default="loopback",
                    help="the drive tests/target runs against (default loopback)")
    group.addoption("--channel", default="vcan0", help="SocketCAN channel for --target vcan")
    group.addoption("--can-interface", default=None,
                    help="python-can interface of the adapter for --target can (e.g. pcan)")
    group.addoption("--can-channel", default=None, help="its channel (e.g. PCAN_USBBUS1)")
    group.addoption("--can-bitrate", type=int, default=1_000_000)
