"""The bootloader core in-process (build/native/libhdc_boot.so through cffi) and what its tests
share: the 512 KiB RAM flash with power cuts and ECC tears, key sets and configs, and a
driver of a whole download through boot_update's API (the calls boot_uds makes, in its order:
erase, request download, transfer data blocks, request transfer exit)."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import cffi
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

from host.flash import image, keys

REPO = Path(__file__).resolve().parents[2]

FLASH_BYTES = 0x80000
PAGE = 2048
UNIT = 8
FLASH_BASE = 0x08000000
SLOT_BASE = {0: 0x0800C000, 1: 0x08040000}
SLOT_BYTES = 0x34000
BLOCK = 2048                      # TransferData data bytes per block (maxNumberOfBlockLength 0x802)


@dataclass(frozen=True)
class BootLib:
    ffi: cffi.FFI
    lib: Any


def build_dir() -> Path:
    return Path(os.environ.get("HDC_NATIVE_DIR", REPO / "build" / "native"))


@lru_cache(maxsize=None)
def load() -> BootLib:
    d = build_dir()
    so, cdef = d / "libhdc_boot.so", d / "hdc_boot.cdef"
    if not so.exists() or not cdef.exists():
        raise FileNotFoundError(f"{so.name} or {cdef.name} is missing in {d}: run `make native` "
                                f"at the repository root")
    ffi = cffi.FFI()
    ffi.cdef(cdef.read_text())
    return BootLib(ffi, ffi.dlopen(str(so)))


class RamArray:
    """The whole 512 KiB flash map in RAM: 256 pages of 2 KiB, double-word units, ECC mode."""

    def __init__(self, boot: BootLib, ecc: bool = True) -> None:
        self.ffi, self.lib = boot.ffi, boot.lib
        self.cells = self.ffi.new("uint8_t[]", FLASH_BYTES)
        self.ecc_map = self.ffi.new("uint8_t[]", FLASH_BYTES // UNIT // 8)
        self.rf = self.ffi.new("hdc_ram_flash *")
        self.flash = self.ffi.new("hdc_flash *")
        assert self.lib.hdc_ram_flash_init_on(self.rf, self.flash, self.cells, FLASH_BYTES,
                                              self.ecc_map, len(self.ecc_map), PAGE,
                                              FLASH_BYTES // PAGE, UNIT)
        self.lib.hdc_ram_flash_set_ecc(self.rf, ecc)

    @property
    def ops(self) -> int:
        return self.rf.erases + self.rf.programs

    def snapshot(self) -> tuple[bytes, bytes]:
        return bytes(self.ffi.buffer(self.cells)), bytes(self.ffi.buffer(self.ecc_map))

    def restore(self, snap: tuple[bytes, bytes]) -> None:
        self.ffi.memmove(self.cells, snap[0], FLASH_BYTES)
        self.ffi.memmove(self.ecc_map, snap[1], len(snap[1]))
        self.lib.hdc_ram_flash_cut_after(self.rf, -1, False)

    def read(self, address: int, length: int) -> bytes:
        off = address - FLASH_BASE
        return bytes(self.ffi.buffer(self.cells + off, length))

    def write(self, address: int, data: bytes) -> None:
        """Bytes behind the medium's back (a factory image, a flipped bit)."""
        self.ffi.memmove(self.cells + (address - FLASH_BASE), data, len(data))

    def mark_ecc(self, address: int) -> None:
        """The unit at address reads back as an ECC double error."""
        u = (address - FLASH_BASE) // UNIT
        self.ecc_map[u // 8] |= 1 << (u % 8)

    def cut_after(self, n: int, tear: bool = False) -> None:
        self.lib.hdc_ram_flash_cut_after(self.rf, n, tear)

    def power_back(self) -> None:
        self.lib.hdc_ram_flash_cut_after(self.rf, -1, False)

    def watch(self, address: int, length: int) -> None:
        self.lib.hdc_ram_flash_watch(self.rf, address - FLASH_BASE, length)


@dataclass
class KeySet:
    """Throwaway keys and the hdc_boot_keys / hdc_boot_config built from them."""
    image_keys: list[Ed25519PrivateKey]
    service_key: Ed25519PrivateKey
    hardware_id: int
    boot: BootLib
    c_keys: Any = field(init=False)
    config: Any = field(init=False)

    def __post_init__(self) -> None:
        ffi = self.boot.ffi
        self.c_keys = ffi.new("hdc_boot_keys *")
        for i, k in enumerate(self.image_keys):
            ffi.memmove(self.c_keys.image_key[i], keys.public_raw(k), 32)
        self.c_keys.image_key_count = len(self.image_keys)
        ffi.memmove(self.c_keys.service_key, keys.public_raw(self.service_key), 32)
        self.config = ffi.new("hdc_boot_config *")
        self.config.hardware_id = self.hardware_id
        self.config.keys = self.c_keys

    @property
    def image_pubs(self) -> list[bytes]:
        return [keys.public_raw(k) for k in self.image_keys]


def new_keyset(boot: BootLib, hardware_id: int = image.HW_LINUX_X86_64, image_keys: int = 1) -> KeySet:
    return KeySet([Ed25519PrivateKey.generate() for _ in range(image_keys)],
                  Ed25519PrivateKey.generate(), hardware_id, boot)


def sign(ks: KeySet, payload: bytes, slot: int, version: str = "1.0.0", **kw: Any) -> bytes:
    kw.setdefault("hardware_id", ks.hardware_id)
    kw.setdefault("key", ks.image_keys[0])
    return image.sign_image(payload, slot=slot, version=version, **kw)


class Bootloader:
    """One power-on of the bootloader core on a medium: classify, decide (tried written for a
    trial), and the download API on the decision's target."""

    def __init__(self, boot: BootLib, medium: RamArray, ks: KeySet) -> None:
        self.ffi, self.lib = boot.ffi, boot.lib
        self.medium, self.ks = medium, ks
        self.slots = self.ffi.new("hdc_boot_slot_info[2]")
        self.decision = self.ffi.new("hdc_boot_decision *")
        self.power_on_result = self.lib.hdc_boot_power_on(medium.flash, ks.config, self.slots,
                                                          self.decision)
        self.update = self.ffi.new("hdc_boot_update *")
        self.ready = bool(self.lib.hdc_boot_update_init(self.update, medium.flash, ks.config,
                                                        self.decision, self.slots))

    @property
    def boot(self) -> int:
        return self.decision.boot

    @property
    def target(self) -> int:
        return self.decision.target

    def download(self, img: bytes, block: int = BLOCK, address: int | None = None) -> list[tuple[str, int]]:
        """The update sequence of boot_uds, stopping at the first refusal: [(step, nrc), ...]."""
        lib = self.lib
        base = SLOT_BASE[self.target] if address is None else address
        steps = [("erase", lib.hdc_boot_update_erase(self.update, base, len(img)))]
        if steps[-1][1]:
            return steps
        steps.append(("begin", lib.hdc_boot_update_begin(self.update, base, len(img))))
        if steps[-1][1]:
            return steps
        for off in range(0, len(img), block):
            chunk = img[off:off + block]
            nrc = lib.hdc_boot_update_block(self.update, chunk, len(chunk))
            if nrc:
                steps.append((f"block@{off}", nrc))
                return steps
        steps.append(("end", lib.hdc_boot_update_end(self.update)))
        return steps

    def confirm(self) -> int:
        """What the application does after HDC_BOOT_CONFIRM_CYCLES good cycles."""
        return self.lib.hdc_boot_mark_confirmed(self.medium.flash, self.decision.boot)


def ok(steps: list[tuple[str, int]]) -> bool:
    return all(nrc == 0 for _, nrc in steps)


def factory(boot: BootLib, medium: RamArray, ks: KeySet, payload: bytes, slot: int = 0,
            version: str = "1.0.0") -> None:
    """A flash with one confirmed image, made by the core itself: download into the empty
    flash, trial boot (tried), confirm (what `factory.hex` holds, plus the tried mark)."""
    assert slot == 0, "an empty flash's target is slot A"
    first = Bootloader(boot, medium, ks)
    assert first.decision.rule == boot.lib.HDC_BOOT_RULE_NO_IMAGE and first.target == 0
    assert ok(first.download(sign(ks, payload, 0, version)))
    trial = Bootloader(boot, medium, ks)
    assert trial.decision.rule == boot.lib.HDC_BOOT_RULE_TRIAL and trial.boot == 0
    assert trial.confirm() == 0
