"""Fixtures of the random-frame property tests: the float32 firmware (the target's type), the
bench's configuration of the paper task, and its start configuration (where the plant's joint
measurements centre)."""
from __future__ import annotations

from typing import Any

import pytest

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config, start_configuration
from hil.scenario import load_scenario


@pytest.fixture(scope="session")
def fw() -> drivecore.Firmware:
    return drivecore.load("f32")


@pytest.fixture(scope="session")
def paper_cfg(fw: drivecore.Firmware) -> Any:
    return firmware_config(fw, load_scenario(), RunVariant("deadbeat"))


@pytest.fixture(scope="session")
def q0() -> tuple[float, float]:
    q = start_configuration(load_scenario())
    return float(q[0]), float(q[1])
