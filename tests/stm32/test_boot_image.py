"""The STM32G474 bootloader and the signed application bundle as the build makes them
(`make bootloader`, `make image`'s drive.hdcimg): warning-free with arm-none-eabi-gcc and the
project's WARN (libsodium with its own warning-clean set), sizes against the flash map
(design section 1), the bootloader's vector table at 0x08000000, its boot info block, nothing
loaded in the slots, the reserved pages or the store, and the bundle checked with
`cryptography` and hashlib alone (not the project's own image code).

If the bootloader outgrows its 48 KiB, the build links it once more into a larger scratch
region only to measure it (boot_oversize.elf) and fails; these tests then fail with the
measured figure."""
from __future__ import annotations

import hashlib
import re
import struct
from pathlib import Path

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey

from .conftest import ArmBuild
from .g4_elf import ARM_CC, loaded_segments, mutable_globals, section, symbols

pytestmark = pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed "
                                "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)")

REPO = Path(__file__).resolve().parents[2]
BOOT_BYTES = 49_152
SLOTS = {0: 0x0800C000, 1: 0x08040000}
SLOT_BYTES = 0x34000
PAYLOAD_MAX = 212_480
HW = 0x47340001
OVER = re.compile(r"OVER BUDGET, it needs (\d+) bytes of flash")


def over_budget(build: ArmBuild) -> str:
    m = OVER.search(build.log)
    assert m, build.log
    return (f"the bootloader needs {int(m.group(1))} B of flash, the map gives it {BOOT_BYTES}: "
            "shrink it or change the map (boot_map.h, host/flash/image.py, the link scripts)")


@pytest.fixture(scope="module")
def boot_elf(arm_build: ArmBuild) -> Path:
    """The bootloader's ELF (the build refuses one that does not fit)."""
    real = arm_build.out / "boot.elf"
    if not real.is_file():
        pytest.fail(over_budget(arm_build))
    return real


def test_everything_compiles_warning_free(arm_build: ArmBuild) -> None:
    commands = arm_build.log.replace("\\\n", " ").splitlines()
    compiled = [ln for ln in commands if ln.startswith("arm-none-eabi-gcc") and " -c " in ln]
    assert any("third_party/libsodium" in ln for ln in compiled)
    assert any("boot_port.c" in ln for ln in compiled) and any("drive_uds.c" in ln for ln in compiled)
    assert not [ln for ln in arm_build.log.splitlines() if "warning" in ln.lower()]


def test_the_bootloader_fits_its_48_kib(arm_build: ArmBuild, boot_elf: Path) -> None:
    m = re.search(r"bootloader total\s+0x08000000\s+49152\s+(\d+)", arm_build.log)
    assert m and int(m.group(1)) <= BOOT_BYTES, arm_build.log


def test_the_bootloader_s_vector_table_is_at_0x08000000(boot_elf: Path,
                                                        tmp_path: Path) -> None:
    elf = boot_elf
    sym = symbols(elf)
    assert sym["hdc_g4_boot_vectors"][0] == sym["__hdc_vectors_start"][0] == 0x08000000
    words = struct.unpack("<118I", section(elf, ".vectors", tmp_path))
    assert words[0] == 0x10008000
    assert words[1] == sym["hdc_g4_boot_reset_handler"][0] | 1
    assert words[2] == sym["hdc_g4_nmi_handler"][0] | 1
    assert words[16 + 21] == sym["hdc_g4_boot_fdcan1_it0_handler"][0] | 1
    default = sym["hdc_g4_default_handler"][0] | 1
    for i, w in enumerate(words[3:], start=3):
        assert w == (0 if i in {7, 8, 9, 10, 13} else default) or i == 16 + 21, i


def test_the_bootloader_carries_the_verifier_and_no_drive(boot_elf: Path) -> None:
    sym = symbols(boot_elf)
    for name in ("hdc_boot_power_on", "crypto_sign_ed25519_verify_detached", "hdc_uds_server_poll",
                 "hdc_g4_boot_at_reset", "hdc_g4_ecc_load"):
        assert name in sym, name
    for name in ("hdc_drive_receive", "hdc_app_uds_poll", "crypto_sign_ed25519_detached",
                 "ge25519_scalarmult_base", "hdc_param_store_load"):
        assert name not in sym, name                                 # dropped or never linked
    # the ISR-shared state, and libsodium's volatile "optimisation blockers" of its
    # constant-time code (never written: vendored, outside the firmware's code rules)
    others = [g for g in mutable_globals(boot_elf) if not g.startswith("optblocker_")]
    assert others == ["g4_boot_isr"]


def test_the_boot_info_block(arm_build: ArmBuild, boot_elf: Path, tmp_path: Path) -> None:
    elf = boot_elf
    block = section(elf, ".boot_info", tmp_path)
    assert len(block) == 256
    magic, layout, hw, zero = struct.unpack_from("<4I", block)
    assert (magic, layout, hw, zero) == (0x49424448, 1, HW, 0)
    assert re.fullmatch(rb"boot-1\.0\.0\+[0-9a-z]+", block[16:48].rstrip(b"\0"))
    assert block[48:] == b"\xff" * (256 - 48)
    assert symbols(elf)["__hdc_boot_info_start"][0] == 0x0800BF00


def test_the_bootloader_loads_nothing_past_its_32_kib(arm_build: ArmBuild,
                                                       boot_elf: Path) -> None:
    elf = boot_elf
    segs = loaded_segments(elf)
    assert segs and all(start >= 0x08000000 for start, _ in segs)
    assert all(start + size <= 0x0807E000 for start, size in segs)    # never the store
    assert all(start + size <= 0x08000000 + BOOT_BYTES for start, size in segs)


# ---- the signed bundle --------------------------------------------------------------------

def bundle_entries(data: bytes) -> dict[int, bytes]:
    assert data[:4] == b"HDCB"
    fmt, count = struct.unpack_from("<HH", data, 4)
    assert fmt == 1 and count == 2
    out = {}
    for i in range(count):
        slot, off, length = struct.unpack_from("<III", data, 8 + 12 * i)
        out[slot] = data[off:off + length]
    return out


def test_the_bundle_verifies_with_cryptography(arm_build: ArmBuild) -> None:
    data = (arm_build.out / "drive.hdcimg").read_bytes()
    pub_raw = (REPO / "tools" / "keys" / "dev" / "image.pub").read_bytes()
    pub = Ed25519PublicKey.from_public_bytes(pub_raw)
    entries = bundle_entries(data)
    assert sorted(entries) == [0, 1]
    for slot, img in entries.items():
        payload = (arm_build.out / f"drive_{'ab'[slot]}.bin").read_bytes()
        (magic, fmt, area, hw, flags, load, length, vcode, key_id) = struct.unpack_from("<IHHIIIIII", img)
        assert (magic, fmt, area) == (0x49434448, 1, 512)
        assert hw == HW and flags & 1 and load == SLOTS[slot] + 0x200
        assert length == len(payload) <= PAYLOAD_MAX and img[512:] == payload
        assert vcode == 0x01040200                                    # VERSION=1.4.2
        assert key_id == int.from_bytes(hashlib.sha256(pub_raw).digest()[:4], "little")
        assert img[0x20:0x40] == hashlib.sha256(payload).digest()
        assert img[0x40:0x60].rstrip(b"\0").startswith(b"1.4.2+")
        pub.verify(img[0x80:0xC0], img[:0x80])                        # raises if it does not
        assert img[0xC0:0x200] == b"\xff" * 0x140                     # the marks: erased
        assert slot == 0 or img[512:] != entries[0][512:]             # linked twice, not copied


def test_a_changed_byte_does_not_verify(arm_build: ArmBuild) -> None:
    img = bytearray(bundle_entries((arm_build.out / "drive.hdcimg").read_bytes())[1])
    pub = Ed25519PublicKey.from_public_bytes((REPO / "tools/keys/dev/image.pub").read_bytes())
    img[0x14] ^= 1                                                    # the payload length
    with pytest.raises(Exception):
        pub.verify(bytes(img[0x80:0xC0]), bytes(img[:0x80]))
