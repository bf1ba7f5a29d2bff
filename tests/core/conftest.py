"""Fixtures for the control-core tests: the native firmware library, in both precisions."""
from __future__ import annotations

import pytest

import drivecore


@pytest.fixture(params=["f32", "f64"])
def fw(request: pytest.FixtureRequest) -> drivecore.Firmware:
    """The core built in float32 (target) and in double (reference)."""
    return drivecore.load(request.param)


@pytest.fixture
def fw32() -> drivecore.Firmware:
    return drivecore.load("f32")


@pytest.fixture
def fw64() -> drivecore.Firmware:
    return drivecore.load("f64")


def paper_config(fw: drivecore.Firmware):
    cfg = fw.ffi.new("hdc_config *")
    fw.lib.hdc_config_paper_defaults(cfg)
    return cfg


def eps(fw: drivecore.Firmware) -> float:
    """Machine epsilon of the build's real_t."""
    return 1.1920929e-07 if fw.precision == "f32" else 2.220446049250313e-16
