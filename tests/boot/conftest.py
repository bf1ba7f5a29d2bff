"""Fixtures of the bootloader tests: the core library (make native) and throwaway keys."""
from __future__ import annotations

import pytest

from . import bootcore


@pytest.fixture(scope="session")
def boot() -> bootcore.BootLib:
    return bootcore.load()


@pytest.fixture(scope="session")
def keyset(boot: bootcore.BootLib) -> bootcore.KeySet:
    return bootcore.new_keyset(boot)
