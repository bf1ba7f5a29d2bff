"""Shared by the Cortex-M4F tests: the tools they need and the image, built once per session
with the port's make fragment (which regenerates the golden header when its inputs change)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from .qemu_tools import ARM_CC, IMAGE, PORT_MK, QEMU, REPO


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    missing = [(tool, hint) for tool, path, hint in (
        ("arm-none-eabi-gcc", ARM_CC, "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"),
        ("qemu-system-arm", QEMU, "apt-get install qemu-system-arm")) if path is None]
    if not missing:
        return
    skip = pytest.mark.skip(reason="; ".join(f"{t} is not installed ({h})" for t, h in missing))
    for item in items:
        if "tests/arm" in str(item.fspath):
            item.add_marker(skip)


@pytest.fixture(scope="session")
def image() -> Path:
    proc = subprocess.run(["make", "-f", "Makefile", "-f", PORT_MK, "arm-qemu-image"], cwd=REPO,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"make arm-qemu-image failed:\n{proc.stdout}\n{proc.stderr}"
    assert "warning" not in proc.stderr.lower(), proc.stderr
    return IMAGE
