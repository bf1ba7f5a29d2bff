"""Shared by the STM32G474 port tests: the drivers and the fakes built natively once."""
from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from .g4_fake import BOOT_CORE, HERE, PORT, SODIUM, G4Fake, build_shared, build_sodium, cdef_text


@pytest.fixture(scope="session")
def g4(tmp_path_factory: pytest.TempPathFactory) -> G4Fake:
    out = tmp_path_factory.mktemp("g4fake") / "libg4fake.so"
    build_shared(out, [PORT / "fdcan.c", PORT / "g4_flash.c", PORT / "wwdg.c", HERE / "fake_g4.c"])
    return G4Fake(out)


@pytest.fixture(scope="session")
def boot(tmp_path_factory: pytest.TempPathFactory) -> G4Fake:
    """The bootloader's port (boot_port.c) with the boot core and libsodium on the fakes."""
    tmp = tmp_path_factory.mktemp("g4boot")
    repo = Path(__file__).resolve().parents[2]
    out = tmp / "libg4boot.so"
    build_shared(out, [*BOOT_CORE, repo / "firmware" / "store" / "crc32.c",
                       *(PORT / f for f in ("fdcan.c", "g4_flash.c", "g4_mailbox.c", "g4_rng.c",
                                            "boot_port.c", "wwdg.c")),
                       HERE / "fake_g4.c", HERE / "boot_harness.c"],
                 extra=[f"-I{SODIUM / 'include' / 'sodium'}"], objects=build_sodium(tmp))
    return G4Fake(out, extra_cdef=cdef_text(HERE / "boot_harness.h"))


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
    tmp = tmp_path_factory.mktemp("g4portsodium")
    build_shared(out, [*firmware, *BOOT_CORE, PORT / "drive_port.c", PORT / "drive_uds.c",
                       PORT / "fdcan.c", PORT / "g4_flash.c", PORT / "g4_mailbox.c",
                       PORT / "wwdg.c", HERE / "fake_g4.c", HERE / "port_harness.c"],
                 extra=["-ffp-contract=off", "-fno-math-errno", f"-I{SODIUM / 'include' / 'sodium'}"],
                 objects=build_sodium(tmp))
    return G4Fake(out, extra_cdef=cdef_text(HERE / "port_harness.h"))


@dataclass
class ArmBuild:
    """One `make -k stm32-image <bundle> bootloader` into a temporary build directory."""
    out: Path           # BUILD/stm32g474
    log: str            # stdout + stderr
    returncode: int


@pytest.fixture(scope="session")
def arm_build(tmp_path_factory: pytest.TempPathFactory) -> ArmBuild:
    if shutil.which("arm-none-eabi-gcc") is None:
        pytest.skip("arm-none-eabi-gcc is not installed "
                    "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)")
    build = tmp_path_factory.mktemp("g4build")
    repo = Path(__file__).resolve().parents[2]
    proc = subprocess.run(["make", "-k", f"BUILD={build}", "VERSION=1.4.2", "stm32-image",
                           f"{build}/stm32g474/drive.hdcimg", "bootloader"], cwd=repo,
                          capture_output=True, text=True, timeout=1800)
    return ArmBuild(build / "stm32g474", proc.stdout + proc.stderr, proc.returncode)
