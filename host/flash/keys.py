"""Ed25519 key files of the flashing scheme: the image key (signs images, section 2 of
docs/design/flash_over_can.md) and the service key (signs security-access seeds, section 5).

    python -m host.flash.keys new --kind image|service --out DIR [--unencrypted]
    python -m host.flash.keys c-source DIR [--out firmware/boot/generated/boot_keys.c]
    python -m host.flash.keys fingerprint FILE.pub ...

A key pair is two files: DIR/<kind>.pem, the private key as PKCS#8 PEM, encrypted with a
passphrase (from $HDC_KEY_PASSPHRASE, else asked for on the terminal) unless --unencrypted;
and DIR/<kind>.pub, the raw 32-byte public key. The bootloader trusts the public keys compiled
into it (firmware/boot/generated/boot_keys.c, made by `c-source` from a directory's .pub files);
an image names its key by key id, the first 4 bytes of SHA-256(public key) read little-endian.

tools/keys/dev/ holds an unencrypted development pair of each kind, committed so that a fresh
clone builds and signs: NOT FOR PRODUCTION (anyone with the repository can sign with them).
"""
from __future__ import annotations

import argparse
import getpass
import hashlib
import os
import sys
from pathlib import Path

from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

KINDS = ("image", "service")
PASSPHRASE_ENV = "HDC_KEY_PASSPHRASE"
REPO = Path(__file__).resolve().parents[2]
DEV_KEYS = REPO / "tools" / "keys" / "dev"
BOOT_KEYS_C = REPO / "firmware" / "boot" / "generated" / "boot_keys.c"
DEV_NOTICE = ("NOT FOR PRODUCTION: a development key committed in the repository; anyone who "
              "has the repository can sign with it.\n")


class KeyFileError(Exception):
    """A key file that cannot be used; the message says what to do."""


def key_id(public_raw: bytes) -> int:
    """The id an image header carries for the key that signed it."""
    if len(public_raw) != 32:
        raise KeyFileError(f"an Ed25519 public key is 32 bytes, not {len(public_raw)}")
    return int.from_bytes(hashlib.sha256(public_raw).digest()[:4], "little")


def fingerprint(public_raw: bytes) -> str:
    """The first 8 bytes of SHA-256(public key), hex: what `make bootloader` and DID FD01 show."""
    return hashlib.sha256(public_raw).digest()[:8].hex()


def public_raw(key: Ed25519PrivateKey | Ed25519PublicKey) -> bytes:
    pub = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    return pub.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)


def read_public(path: Path) -> bytes:
    raw = Path(path).read_bytes()
    if len(raw) != 32:
        raise KeyFileError(f"{path}: {len(raw)} bytes; a .pub file is the raw 32-byte Ed25519 "
                        f"public key (make one with `python -m host.flash.keys new`)")
    return raw


def _passphrase(path: Path, confirm: bool) -> bytes:
    env = os.environ.get(PASSPHRASE_ENV)
    if env:
        return env.encode()
    if not sys.stdin.isatty():
        raise KeyFileError(f"{path} is encrypted: set {PASSPHRASE_ENV} to its passphrase "
                        f"(no terminal to ask on)")
    first = getpass.getpass(f"passphrase for {path}: ")
    if confirm and getpass.getpass("again: ") != first:
        raise KeyFileError("the two passphrases differ; nothing was written")
    if not first:
        raise KeyFileError("an empty passphrase; use --unencrypted for a key that needs none")
    return first.encode()


def load_private(path: Path) -> Ed25519PrivateKey:
    """The private key of a .pem file; an encrypted one takes $HDC_KEY_PASSPHRASE or asks."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise KeyFileError(f"cannot read the key {path}: {e.strerror}") from e
    password = _passphrase(path, confirm=False) if b"ENCRYPTED" in data else None
    try:
        key = serialization.load_pem_private_key(data, password=password)
    except (ValueError, TypeError) as e:
        raise KeyFileError(f"{path}: not a usable PKCS#8 key, or a wrong passphrase ({e})") from e
    if not isinstance(key, Ed25519PrivateKey):
        raise KeyFileError(f"{path} holds a {type(key).__name__}, not an Ed25519 key")
    return key


def write_pair(key: Ed25519PrivateKey, out: Path, kind: str, password: bytes | None,
               notice: str = "") -> tuple[Path, Path]:
    """DIR/<kind>.pem and DIR/<kind>.pub; an existing pair is never overwritten."""
    out.mkdir(parents=True, exist_ok=True)
    pem, pub = out / f"{kind}.pem", out / f"{kind}.pub"
    for p in (pem, pub):
        if p.exists():
            raise KeyFileError(f"{p} exists; move it away first (a key is never overwritten)")
    enc: serialization.KeySerializationEncryption = (
        serialization.BestAvailableEncryption(password) if password else serialization.NoEncryption())
    body = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, enc)
    # text before the BEGIN line is allowed by PEM and ignored by the loaders
    pem.write_bytes(notice.encode() + body)
    os.chmod(pem, 0o600)
    pub.write_bytes(public_raw(key))
    return pem, pub


def _c_bytes(raw: bytes, indent: str) -> str:
    rows = [", ".join(f"0x{b:02x}U" for b in raw[i:i + 8]) for i in range(0, len(raw), 8)]
    return (",\n" + indent).join(rows)


def c_source(image_keys: list[bytes], service_key: bytes, origin: str) -> str:
    """firmware/boot/generated/boot_keys.c for these public keys (1 or 2 image keys)."""
    if not 1 <= len(image_keys) <= 2:
        raise KeyFileError(f"the bootloader holds 1 or 2 image keys, not {len(image_keys)}")
    slots = list(image_keys) + [b"\x00" * 32] * (2 - len(image_keys))
    ind = "              "
    img = ",\n            ".join("{ " + _c_bytes(k, ind) + " }" for k in slots)
    ids = ", ".join(f"image key {i}: id 0x{key_id(k):08x}, fingerprint {fingerprint(k)}"
                    for i, k in enumerate(image_keys))
    return f"""/* Generated by `python -m host.flash.keys c-source {origin}`: do not edit.
 * The public keys this bootloader trusts. {ids};
 * service key: fingerprint {fingerprint(service_key)}. */
#include "boot_keys.h"

const hdc_boot_keys *hdc_boot_built_in_keys(void)
{{
    static const hdc_boot_keys BUILT_IN = {{
        {{
            {img}
        }},
        {len(image_keys)}U,
        {{ {_c_bytes(service_key, "          ")} }}
    }};
    return &BUILT_IN;
}}
"""


def c_source_from_dir(directory: Path) -> str:
    """image.pub (and image2.pub, the second slot, if there) and service.pub of a directory."""
    images = [read_public(directory / "image.pub")]
    if (directory / "image2.pub").exists():
        images.append(read_public(directory / "image2.pub"))
    try:
        origin = directory.resolve().relative_to(REPO).as_posix()
    except ValueError:
        origin = str(directory)
    return c_source(images, read_public(directory / "service.pub"), origin)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.flash.keys", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    new = sub.add_parser("new", help="generate a key pair")
    new.add_argument("--kind", choices=KINDS, required=True)
    new.add_argument("--out", type=Path, required=True, help="directory for <kind>.pem and <kind>.pub")
    new.add_argument("--unencrypted", action="store_true",
                     help="no passphrase (development keys only)")
    new.add_argument("--dev-notice", action="store_true",
                     help="prefix the .pem with the NOT FOR PRODUCTION notice")
    cs = sub.add_parser("c-source", help="the bootloader's public-key C file from a key directory")
    cs.add_argument("dir", type=Path, nargs="?", default=DEV_KEYS)
    cs.add_argument("--out", type=Path, default=BOOT_KEYS_C)
    fp = sub.add_parser("fingerprint", help="key id and fingerprint of .pub files")
    fp.add_argument("pub", type=Path, nargs="+")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "new":
            password = None if args.unencrypted else _passphrase(args.out / f"{args.kind}.pem", True)
            pem, pub = write_pair(Ed25519PrivateKey.generate(), args.out, args.kind, password,
                                  DEV_NOTICE if args.dev_notice else "")
            print(f"wrote {pem} and {pub} (fingerprint {fingerprint(pub.read_bytes())})")
        elif args.cmd == "c-source":
            text = c_source_from_dir(args.dir)
            if not args.out.exists() or args.out.read_text() != text:
                args.out.parent.mkdir(parents=True, exist_ok=True)
                args.out.write_text(text)
            print(f"{args.out}: keys of {args.dir}")
        else:
            for p in args.pub:
                raw = read_public(p)
                print(f"{p}: key id 0x{key_id(raw):08x}, fingerprint {fingerprint(raw)}")
    except KeyFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
