"""The drive's data identifiers (docs/design/flash_over_can.md 4.3) as udsoncan codecs.

    client_config["data_identifiers"] = dids.DATA_IDENTIFIERS
    client.read_data_by_identifier([dids.SOFTWARE_VERSION, dids.BOOT_STATE])

Both the bootloader and the application answer every one of them (firmware/boot/boot_uds.c,
app_uds.c); FD00's layout is firmware/boot/boot_state_did.h's.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from udsoncan import DidCodec

from .image import Reason, version_text

BOOT_VERSION = 0xF180        # bootloader version string
ACTIVE_SESSION = 0xF186      # 1 = default, 2 = programming, 3 = extended
SOFTWARE_VERSION = 0xF189    # the running image's version string
SERIAL_NUMBER = 0xF18C       # the 96-bit device UID
HARDWARE_ID = 0xF191         # u32, big-endian
BOOT_STATE = 0xFD00          # BootState, 32 bytes
KEY_FINGERPRINTS = 0xFD01    # image key and service key, 8 bytes of SHA-256 each

VERSION_BYTES = 32
BOOT_STATE_BYTES = 32


class VersionStringCodec(DidCodec):
    """32 bytes of ASCII, NUL-padded, as a str without the padding."""

    def __init__(self, length: int = VERSION_BYTES) -> None:
        super().__init__()
        self.length = length

    def encode(self, *did_value: Any) -> bytes:
        raw = str(did_value[0]).encode("ascii")
        if len(raw) > self.length:
            raise ValueError(f"a version string is at most {self.length} ASCII bytes")
        return raw.ljust(self.length, b"\0")

    def decode(self, did_payload: bytes) -> str:
        return bytes(did_payload).split(b"\0", 1)[0].decode("ascii", errors="replace")

    def __len__(self) -> int:
        return self.length


class UnsignedCodec(DidCodec):
    """A big-endian unsigned integer of a fixed size, as an int (not udsoncan's 1-tuple)."""

    def __init__(self, packstr: str) -> None:
        super().__init__(packstr)

    def encode(self, *did_value: Any) -> bytes:
        return struct.pack(str(self.packstr), int(did_value[0]))

    def decode(self, did_payload: bytes) -> int:
        return int(struct.unpack(str(self.packstr), bytes(did_payload))[0])


class RawCodec(DidCodec):
    """Fixed-length bytes."""

    def __init__(self, length: int) -> None:
        super().__init__()
        self.length = length

    def encode(self, *did_value: Any) -> bytes:
        raw = bytes(did_value[0])
        if len(raw) != self.length:
            raise ValueError(f"this DID is {self.length} bytes, not {len(raw)}")
        return raw

    def decode(self, did_payload: bytes) -> bytes:
        return bytes(did_payload)

    def __len__(self) -> int:
        return self.length


class RunState(IntEnum):
    """What runs (hdc_boot_run_state)."""
    CONFIRMED = 0      # a confirmed image
    TRIAL = 1          # a new image that has not confirmed itself yet
    DEGRADED = 2       # a candidate, but no confirmed image exists
    ROLLED_BACK = 3    # the confirmed image, after the other one's trial failed
    NO_IMAGE = 4       # the bootloader: nothing to boot
    PROGRAMMING = 5    # the bootloader, entered on request


class SlotClass(IntEnum):
    """A slot's classification (hdc_boot_class)."""
    EMPTY = 0
    DAMAGED = 1
    FOREIGN = 2
    VALID = 3


MARK_INSTALLED, MARK_TRIED, MARK_CONFIRMED = 1, 2, 4


def _slot_name(code: int) -> str | None:
    return {0: "A", 1: "B"}.get(code)


@dataclass(frozen=True)
class SlotState:
    cls: SlotClass
    reason: Reason
    installed: bool
    tried: bool
    confirmed: bool
    version_code: int
    sequence: int

    @property
    def version(self) -> str:
        return version_text(self.version_code)


@dataclass(frozen=True)
class BootState:
    running: str | None         # "A", "B", or None when the bootloader answers
    state: RunState
    target: str | None          # the slot a download goes to
    target_base: int
    last_refusal: Reason
    slots: tuple[SlotState, SlotState]

    @classmethod
    def decode(cls, raw: bytes) -> BootState:
        if len(raw) != BOOT_STATE_BYTES:
            raise ValueError(f"DID FD00 is {BOOT_STATE_BYTES} bytes, the drive sent {len(raw)}")
        running, state, target, refusal, base = struct.unpack_from(">BBBBI", raw, 0)
        slots = []
        for at in (8, 20):
            c, reason, marks, _zero, version, seq = struct.unpack_from(">BBBBII", raw, at)
            slots.append(SlotState(SlotClass(c), Reason(reason), bool(marks & MARK_INSTALLED),
                                   bool(marks & MARK_TRIED), bool(marks & MARK_CONFIRMED),
                                   version, seq))
        return cls(_slot_name(running), RunState(state), _slot_name(target), base,
                   Reason(refusal), (slots[0], slots[1]))

    def slot(self, name: str) -> SlotState:
        return self.slots["AB".index(name.upper())]


class BootStateCodec(DidCodec):
    def encode(self, *did_value: Any) -> bytes:
        raise NotImplementedError("DID FD00 is read-only")

    def decode(self, did_payload: bytes) -> BootState:
        return BootState.decode(bytes(did_payload))

    def __len__(self) -> int:
        return BOOT_STATE_BYTES


@dataclass(frozen=True)
class KeyFingerprints:
    image: str      # hex, as `python -m host.flash.keys fingerprint` prints it
    service: str


class KeyFingerprintsCodec(DidCodec):
    def encode(self, *did_value: Any) -> bytes:
        raise NotImplementedError("DID FD01 is read-only")

    def decode(self, did_payload: bytes) -> KeyFingerprints:
        raw = bytes(did_payload)
        return KeyFingerprints(raw[:8].hex(), raw[8:16].hex())

    def __len__(self) -> int:
        return 16


DATA_IDENTIFIERS: dict[int, DidCodec] = {
    BOOT_VERSION: VersionStringCodec(),
    ACTIVE_SESSION: UnsignedCodec(">B"),
    SOFTWARE_VERSION: VersionStringCodec(),
    SERIAL_NUMBER: RawCodec(12),
    HARDWARE_ID: UnsignedCodec(">L"),
    BOOT_STATE: BootStateCodec(),
    KEY_FINGERPRINTS: KeyFingerprintsCodec(),
}
