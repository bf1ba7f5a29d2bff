"""Shared by the STM32G474 port tests: the drivers and the fakes built natively once."""
from __future__ import annotations

from pathlib import Path

import pytest

from .g4_fake import HERE, PORT, G4Fake, build_shared, cdef_text


@pytest.fixture(scope="session")
def g4(tmp_path_factory: pytest.TempPathFactory) -> G4Fake:
    out = tmp_path_factory.mktemp("g4fake") / "libg4fake.so"
    build_shared(out, [PORT / "fdcan.c", PORT / "g4_flash.c", PORT / "wwdg.c", HERE / "fake_g4.c"])
    return G4Fake(out)


@pytest.fixture()
def can(g4: G4Fake) -> G4Fake:
    g4.can_reset()
    return g4


@pytest.fixture()
def flash(g4: G4Fake) -> G4Fake:
    g4.flash_reset(dual_bank=True)
    return g4


def repo_path(*parts: str) -> Path:
    return Path(__file__).resolve().parents[2].joinpath(*parts)


@pytest.fixture(scope="session")
def port(tmp_path_factory: pytest.TempPathFactory) -> G4Fake:
    """drive_port.c with the whole portable firmware on the fakes (board calls stubbed)."""
    repo = Path(__file__).resolve().parents[2]
    firmware = sorted(p for d in ("core/src", "protocol", "protocol/generated", "drive",
                                  "drive/generated", "store")
                      for p in (repo / "firmware" / d).glob("*.c"))
    out = tmp_path_factory.mktemp("g4port") / "libg4port.so"
    build_shared(out, [*firmware, PORT / "drive_port.c", PORT / "fdcan.c", PORT / "g4_flash.c",
                       PORT / "wwdg.c",
                       HERE / "fake_g4.c", HERE / "port_harness.c"],
                 extra=["-ffp-contract=off", "-fno-math-errno"])
    return G4Fake(out, extra_cdef=cdef_text(HERE / "port_harness.h"))
