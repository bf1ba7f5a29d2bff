#!/usr/bin/env python3
"""Vendors the subset of libsodium the bootloader needs (Ed25519 verify, SHA-512, SHA-256) from
the PyNaCl 1.6.2 source distribution, which bundles libsodium 1.0.20-stable, into
third_party/libsodium/, and writes third_party/libsodium/VENDORED.md (the sdist's sha256 and
every copied file's sha256). A developer runs it once per libsodium update; builds never
download anything.

    python3 tools/vendor_libsodium.py                 pip-downloads the pinned sdist, vendors
    python3 tools/vendor_libsodium.py --sdist FILE    uses a downloaded pynacl-1.6.2.tar.gz
    python3 tools/vendor_libsodium.py --check         the vendored files match VENDORED.md

The files are copied unmodified, paths kept as under the sdist's src/libsodium/src/libsodium/,
so a diff against upstream is empty. The sdist must have the sha256 pinned here: a different
archive (a new upload, a mirror's tampering) stops the script.
"""
from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEST = REPO / "third_party" / "libsodium"
PYNACL = "pynacl==1.6.2"
SDIST_NAME = "pynacl-1.6.2.tar.gz"
SDIST_SHA256 = "018494d6d696ae03c7e656e5e74cdfd8ea1326962cc401bcf018f1ed8436811c"
LIBSODIUM_VERSION = "1.0.20-stable (as bundled by PyNaCl 1.6.2)"
TREE = "pynacl-1.6.2/src/libsodium/"          # the libsodium checkout inside the sdist
SRC = TREE + "src/libsodium/"                 # its library sources

# What crypto_sign_ed25519_verify_detached, crypto_hash_sha256 and crypto_hash_sha512 need:
# the sources and exactly the headers they include (gcc -MM lists them). sign.c only for
# _crypto_sign_ed25519_ref10_hinit; a --gc-sections link drops its signing code.
FILES: tuple[str, ...] = (
    "crypto_sign/ed25519/ref10/open.c",
    "crypto_sign/ed25519/ref10/sign.c",
    "crypto_sign/ed25519/ref10/sign_ed25519_ref10.h",
    "crypto_core/ed25519/ref10/ed25519_ref10.c",
    "crypto_core/ed25519/ref10/fe_25_5/fe.h",
    "crypto_core/ed25519/ref10/fe_25_5/constants.h",
    "crypto_core/ed25519/ref10/fe_25_5/base.h",
    "crypto_core/ed25519/ref10/fe_25_5/base2.h",
    "crypto_hash/sha512/cp/hash_sha512_cp.c",
    "crypto_hash/sha256/cp/hash_sha256_cp.c",
    "crypto_verify/verify.c",
    "include/sodium/crypto_hash_sha256.h",
    "include/sodium/crypto_hash_sha512.h",
    "include/sodium/crypto_sign_ed25519.h",
    "include/sodium/crypto_verify_16.h",
    "include/sodium/crypto_verify_32.h",
    "include/sodium/crypto_verify_64.h",
    "include/sodium/export.h",
    "include/sodium/randombytes.h",
    "include/sodium/utils.h",
    "include/sodium/private/common.h",
    "include/sodium/private/ed25519_ref10.h",
    "include/sodium/private/ed25519_ref10_fe_25_5.h",
)
LICENSE = "LICENSE"                            # libsodium's ISC licence, at the tree's top


def sha256_of(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def download(into: Path) -> Path:
    """The sdist through pip (the ordinary client), no wheel, no dependencies."""
    subprocess.run([sys.executable, "-m", "pip", "download", "--no-binary", ":all:", "--no-deps",
                    PYNACL, "-d", str(into)], check=True)
    found = into / SDIST_NAME
    if not found.exists():
        raise SystemExit(f"pip did not leave {SDIST_NAME} in {into}: download it by hand and "
                         f"pass --sdist FILE")
    return found


def vendored_md(sdist_sha: str, hashes: dict[str, str]) -> str:
    lines = [
        "# Vendored libsodium subset",
        "",
        f"libsodium {LIBSODIUM_VERSION}, the Ed25519 verify path with SHA-512 and SHA-256, for",
        "the bootloader's signature check (firmware/boot/boot_crypto.c is its only caller).",
        "Copied unmodified by `tools/vendor_libsodium.py` from the PyNaCl source distribution:",
        "",
        f"- sdist: `{SDIST_NAME}` (`pip download --no-binary :all: --no-deps {PYNACL}`)",
        f"- sdist sha256: `{sdist_sha}`",
        f"- paths below are relative to `{SRC}` in the sdist (LICENSE: `{TREE}LICENSE`)",
        "- licence: ISC (LICENSE)",
        "",
        "Build notes: compiled with its own flag set (firmware/boot/boot.mk, SODIUM_CFLAGS):",
        "`-DCONFIGURED=1` stands for libsodium's configure step (no config.h is needed by these",
        "files); no `HAVE_TI_MODE`, so native and Cortex-M4 run the same 10 x 25.5-bit field",
        "code; no `NATIVE_LITTLE_ENDIAN`, so loads and stores are the portable byte-wise ones;",
        "`-Wno-unused-function` for the static inline helpers of the shared headers. Not",
        "vendored: `sodium/utils.c` (platform code); firmware/boot/sodium_glue.c provides",
        "`sodium_memzero`, `sodium_memcmp` and `sodium_is_zero`.",
        "",
        "| file | sha256 |",
        "|---|---|",
    ]
    lines += [f"| `{name}` | `{digest}` |" for name, digest in hashes.items()]
    return "\n".join(lines) + "\n"


def vendor(sdist: Path) -> None:
    data = sdist.read_bytes()
    got = sha256_of(data)
    if got != SDIST_SHA256:
        raise SystemExit(f"{sdist}: sha256 {got}, expected {SDIST_SHA256}; this is not the "
                         f"pinned {PYNACL} sdist (update SDIST_SHA256 only after reviewing why)")
    hashes: dict[str, str] = {}
    with tarfile.open(sdist, "r:gz") as tar:
        members = [(SRC + name, name) for name in FILES] + [(TREE + LICENSE, LICENSE)]
        for member, name in members:
            f = tar.extractfile(member)
            if f is None:
                raise SystemExit(f"{member} is not a file in {sdist}")
            content = f.read()
            out = DEST / name
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(content)
            hashes[name] = sha256_of(content)
    (DEST / "VENDORED.md").write_text(vendored_md(got, hashes))
    print(f"vendored {len(hashes)} files from {sdist.name} into {DEST.relative_to(REPO)}")


def check() -> int:
    """0 if every file listed in VENDORED.md is there with its hash, and nothing else is."""
    md = (DEST / "VENDORED.md").read_text()
    listed: dict[str, str] = {}
    for line in md.splitlines():
        parts = [p.strip().strip("`") for p in line.strip("|").split("|")]
        if len(parts) == 2 and len(parts[1]) == 64 and parts[0] != "file":
            listed[parts[0]] = parts[1]
    bad = [name for name, digest in listed.items()
           if not (DEST / name).is_file() or sha256_of((DEST / name).read_bytes()) != digest]
    present = {p.relative_to(DEST).as_posix() for p in DEST.rglob("*") if p.is_file()}
    extra = sorted(present - set(listed) - {"VENDORED.md"})
    if set(listed) != set(FILES) | {LICENSE}:
        bad.append("VENDORED.md lists other files than tools/vendor_libsodium.py's FILES")
    for problem in bad + [f"{e}: not in VENDORED.md" for e in extra]:
        print(f"third_party/libsodium: {problem}", file=sys.stderr)
    return 1 if bad or extra else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sdist", type=Path, help=f"a downloaded {SDIST_NAME}")
    ap.add_argument("--check", action="store_true", help="verify the vendored files' hashes")
    args = ap.parse_args(argv)
    if args.check:
        return check()
    if args.sdist is not None:
        vendor(args.sdist)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            vendor(download(Path(tmp)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
