"""Fixtures of the parameter-store tests: the product library (make native)."""
from __future__ import annotations

import pytest

import drivecore


@pytest.fixture(scope="session")
def fw() -> drivecore.Firmware:
    return drivecore.load("f32")
