"""The STM32G474 bootloader's port on the fakes (boot_harness.c), and the images it is fed:
signed with the committed development key (tools/keys/dev, NOT FOR PRODUCTION), which is the
key the built-in key set of firmware/boot/generated/boot_keys.c trusts."""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from functools import lru_cache

from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

from host.flash import image, keys

from .g4_fake import G4Fake

FLASH_BASE = 0x08000000
SLOT_BASE = {0: 0x0800C000, 1: 0x08040000}
SLOT_BYTES = 0x34000
STORE = (0x7E000, 0x80000)
PAGE = 2048
HW = image.HW_STM32G474_REV1

# hdc_g4_boot_action, hdc_boot_rule, hdc_g4_mailbox_command
NONE, JUMP, RESET = 0, 1, 2
CONFIRMED, TRIAL, ROLLBACK, DEGRADED, NO_IMAGE = range(5)
MB_NONE, MB_PROGRAMMING, MB_BOOT_A, MB_BOOT_B = range(4)
SESSION_DEFAULT, SESSION_PROGRAMMING = 1, 2
# UDS NRCs (boot_update.h)
NRC_OUT_OF_RANGE, NRC_PROGRAMMING_FAILURE = 0x31, 0x72


@lru_cache(maxsize=1)
def dev_key() -> Ed25519PrivateKey:
    return keys.load_private(keys.DEV_KEYS / "image.pem")


def app_payload(slot: int, size: int = 3000, seed: int = 1) -> bytes:
    """A payload that looks like a linked application to the reset-then-jump check: stack top
    of CCM SRAM, a Thumb reset handler past the 118-entry table inside the slot; the rest
    pseudo-random (never 0xFF-only, so erased and programmed flash differ)."""
    table = SLOT_BASE[slot] + 0x200
    head = struct.pack("<II", 0x10008000, (table + 4 * 118 + 0x40) | 1)
    body = bytes((seed * 131 + i * 29 + (i >> 7)) & 0xFF for i in range(size - len(head)))
    return head + body


def signed(slot: int, version: str = "1.0.0", size: int = 3000, seed: int = 1,
           hardware_id: int = HW, key: Ed25519PrivateKey | None = None) -> bytes:
    return image.sign_image(app_payload(slot, size, seed), key=key or dev_key(),
                            hardware_id=hardware_id, slot=slot, version=version,
                            version_string=f"{version}+test", linked=True)


@dataclass
class SlotInfo:
    cls: int
    reason: int
    candidate: bool
    tried: bool
    confirmed: bool
    sequence: int
    version_code: int


class Boot:
    """The fakes at power-on, the bootloader's start, its passes and its flash."""

    def __init__(self, fake: G4Fake) -> None:
        self.fake, self.ffi, self.lib = fake, fake.ffi, fake.lib

    # ---- the part ----
    def blank(self, dual_bank: bool = True) -> None:
        """A part fresh from the factory programmer: every page erased, backup domain empty."""
        self.lib.fake_flash_reset(int(dual_bank))
        self.fake.array_write(0, b"\xff" * 0x80000)
        self.lib.fake_backup_reset()
        self.lib.fake_backup_power_loss()
        self.lib.fake_rng_reset(1234, 0)
        self.lib.fake_wwdg_reset(0)
        self.guard(0xC000, 0x74000)      # what a bootloader may write: the two slots

    def install(self, slot: int, img: bytes, sequence: int = 1, tried: bool = False,
                confirmed: bool = True) -> None:
        """An image as the factory (or a finished update) leaves it: header area, payload,
        the installed mark and optionally tried/confirmed."""
        base = SLOT_BASE[slot] - FLASH_BASE
        self.fake.array_write(base, img)
        self.fake.array_write(base + image.MARK_INSTALLED, image.installed_mark(sequence))
        if tried:
            self.fake.array_write(base + image.MARK_TRIED, image.TRIED_VALUE)
        if confirmed:
            self.fake.array_write(base + image.MARK_CONFIRMED, image.CONFIRMED_VALUE)

    def guard(self, lo: int, hi: int) -> None:
        self.lib.fake_flash_set_guard(lo, hi)

    def guard_slot(self, slot: int) -> None:
        base = SLOT_BASE[slot] - FLASH_BASE
        self.guard(base, base + SLOT_BYTES)

    # ---- the bootloader ----
    def start(self, programming: bool = False) -> None:
        self.fake.can_reset()
        assert self.lib.h_boot_start(int(programming)) == 0

    def power_on(self, programming: bool = False) -> None:
        """After a cut or a reset: the flash as it was, registers at reset, then start."""
        self.lib.fake_flash_power_on()
        self.start(programming)

    def stat(self, name: str) -> int:
        v = int(self.lib.h_boot_stat(name.encode()))
        assert v != 0xDEADBEEF, name
        return v - (1 << 32) if v >= 1 << 31 else v

    def slot(self, i: int) -> SlotInfo:
        out = self.ffi.new("uint32_t[7]")
        assert self.lib.h_boot_slot_info(i, out)
        return SlotInfo(int(out[0]), int(out[1]), bool(out[2]), bool(out[3]), bool(out[4]),
                        int(out[5]), int(out[6]))

    def pass_(self) -> int:
        return int(self.lib.h_boot_pass())

    # ---- the download, straight into boot_update ----
    def erase(self, address: int, size: int) -> int:
        return int(self.lib.h_boot_update_erase(address, size))

    def download(self, slot: int, img: bytes, block: int = 2048) -> list[int]:
        """erase, begin, blocks, end as the UDS server calls them: the NRC of each step."""
        base = SLOT_BASE[slot]
        nrcs = [self.erase(base, len(img)), int(self.lib.h_boot_update_begin(base, len(img)))]
        for off in range(0, len(img), block):
            chunk = img[off:off + block]
            buf = self.ffi.new("uint8_t[]", chunk)
            nrcs.append(int(self.lib.h_boot_update_block(buf, len(chunk))))
            if nrcs[-1]:
                return nrcs
        nrcs.append(int(self.lib.h_boot_update_end()))
        return nrcs

    def log(self) -> list[tuple[int, int, int]]:
        return self.fake.flash_log()


def random_bytes(n: int) -> bytes:
    return os.urandom(n)
