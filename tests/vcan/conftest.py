"""The vcan suite: real SocketCAN, the firmware as its own process, can-utils beside it.

It runs where the kernel has vcan (`make hil-vcan` runs it inside a VM on machines whose
kernel has none); elsewhere it is skipped, saying how to run it."""
from __future__ import annotations

import os

import pytest

from hil.bench.vcan import socketcan_available

CHANNEL = os.environ.get("HDC_VCAN", "vcan0")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if socketcan_available(CHANNEL):
        return
    skip = pytest.mark.skip(reason=f"no SocketCAN interface {CHANNEL}: `make hil-vcan` runs "
                                   "this suite (inside a VM where the kernel has no vcan)")
    for item in items:
        if "tests/vcan" in str(item.fspath):
            item.add_marker(skip)


@pytest.fixture
def channel() -> str:
    return CHANNEL
