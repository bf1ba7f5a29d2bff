"""Security access of the drive's bootloader, level 01 (docs/design/flash_over_can.md section 5).

The seed (32 bytes: 16 random || device UID || hardware id) is answered with the Ed25519
signature, by the *service* key, of b"HDC-UDS-UNLOCK-1" || level || seed. The bootloader checks
it with the service public key compiled into it (firmware/boot/boot_security.c). A recorded key
is worthless for any later seed; the image signature, not this unlock, is what protects the
drive (the README's security paragraph says what the unlock does not do).

udsoncan calls `security_algo(level, seed, params)` with the client config's
`security_algo_params`, which here is the service private key (an Ed25519PrivateKey):

    config["security_algo"] = security.security_algo
    config["security_algo_params"] = keys.load_private(Path("tools/keys/dev/service.pem"))
"""
from __future__ import annotations

from typing import Any

from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

UNLOCK_PREFIX = b"HDC-UDS-UNLOCK-1"
LEVEL = 1                # requestSeed 0x01 / sendKey 0x02
SEED_BYTES = 32
KEY_BYTES = 64


class SecurityAccessError(Exception):
    """The drive's seed or the configured key cannot be used; the message says what to do."""


def seed_level(level: int) -> int:
    """The requestSeed level of a level given either way (udsoncan passes the odd or even one)."""
    return level if level % 2 == 1 else level - 1


def unlock_message(level: int, seed: bytes) -> bytes:
    """What the service key signs."""
    return UNLOCK_PREFIX + bytes([seed_level(level)]) + bytes(seed)


def unlock_key(service_key: Ed25519PrivateKey, level: int, seed: bytes) -> bytes:
    """The sendKey answer to a seed."""
    if seed_level(level) != LEVEL:
        raise SecurityAccessError(f"security level {level:#04x}: the drive has only level 0x01")
    if len(seed) != SEED_BYTES:
        raise SecurityAccessError(
            f"the drive sent a {len(seed)}-byte seed, expected {SEED_BYTES}: is this an HDC "
            "bootloader? (an application answers SecurityAccess with NRC 0x11)")
    return service_key.sign(unlock_message(level, seed))


def security_algo(level: int, seed: bytes, params: Any) -> bytes:
    """udsoncan's security algorithm hook; params is the service private key."""
    if not isinstance(params, Ed25519PrivateKey):
        raise SecurityAccessError(
            "udsoncan's security_algo_params must be the service private key (an "
            "Ed25519PrivateKey, e.g. host.flash.keys.load_private(Path('tools/keys/dev/service.pem')))")
    return unlock_key(params, level, bytes(seed))
