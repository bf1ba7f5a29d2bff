"""The bootloader's cryptography (boot_crypto.c over the vendored libsodium): RFC 8032
Ed25519 vectors, 500 random messages signed by `cryptography`, every single-bit flip of a
header, its signature and its key refused; NIST SHA-256 vectors and the streaming hash;
SHA-512; the security-access key check; and the vendored files still match VENDORED.md."""
from __future__ import annotations

import hashlib
import random
import subprocess
import sys

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

from host.flash import keys

from . import bootcore
from .bootcore import sign

# RFC 8032 section 7.1 (secret key, public key, message, signature). Each is also re-derived
# with `cryptography` below, so a mistyped vector fails loudly instead of passing vacuously.
RFC8032 = [
    ("9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60",
     "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a", "",
     "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e06522490155"
     "5fb8821590a33bacc61e39701cf9b46bd25bf5f0595bbe24655141438e7a100b"),
    ("4ccd089b28ff96da9db6c346ec114e0f5b8a319f35aba624da8cf6ed4fb8a6fb",
     "3d4017c3e843895a92b70aa74d1b7ebc9c982ccf2ec4968cc0cd55f12af4660c", "72",
     "92a009a9f0d4cab8720e820b5f642540a2b27b5416503f8fb3762223ebdb69da"
     "085ac1e43e15996e458f3613d0f11d8c387b2eaeb4302aeeb00d291612bb0c00"),
    ("c5aa8df43f9f837bedb7442f31dcb7b166d38535076f094b85ce3a2e0b4458f7",
     "fc51cd8e6218a1a38da47ed00230f0580816ed13ba3303ac5deb911548908025", "af82",
     "6291d657deec24024827e69c3abe01a30ce548a284743a445e3680d7db5ac3ac"
     "18ff9b538d16f290ae67f760984dc6594a7c15e9716ed28dc027beceea1ec40a"),
    ("833fe62409237b9d62ec77587520911e9a759cec1d19755b7da901b96dca3d42",
     "ec172b93ad5e563bf4932c70e1245034c35467ef2efd4d64ebf819683467e2bf",
     hashlib.sha512(b"abc").hexdigest(),
     "dc2a4459e7369633a52b1bf277839a00201009a3efbf3ecb69bea2186c26b589"
     "09351fc9ac90b3ecfdfbc7c66431e0303dca179c138ac17ad9bef1177331a704"),
]

# FIPS 180-2 appendix B / NIST CAVS short messages (message, SHA-256)
NIST_SHA256 = [
    (b"", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"),
    (b"abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"),
    (b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq",
     "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"),
    (b"abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqr"
     b"lmnopqrsmnopqrstnopqrstu",
     "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1"),
    (b"a" * 1_000_000, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"),
]


def verify(boot, sig: bytes, msg: bytes, pk: bytes) -> bool:
    return bool(boot.lib.hdc_boot_ed25519_verify(sig, msg, len(msg), pk))


def flip(data: bytes, bit: int) -> bytes:
    b = bytearray(data)
    b[bit // 8] ^= 1 << (bit % 8)
    return bytes(b)


@pytest.mark.parametrize("sk,pk,msg,sig", RFC8032)
def test_rfc8032_vectors_verify_in_c(boot, sk: str, pk: str, msg: str, sig: str) -> None:
    key = Ed25519PrivateKey.from_private_bytes(bytes.fromhex(sk))
    m = bytes.fromhex(msg)
    assert keys.public_raw(key).hex() == pk and key.sign(m).hex() == sig   # the vector is right
    assert verify(boot, bytes.fromhex(sig), m, bytes.fromhex(pk))
    assert not verify(boot, bytes.fromhex(sig), m + b"\0", bytes.fromhex(pk))


def test_500_random_messages_signed_by_cryptography_verify_and_any_flip_fails(boot) -> None:
    rng = random.Random(8032)
    for i in range(500):
        key = Ed25519PrivateKey.generate()
        pk = keys.public_raw(key)
        msg = rng.randbytes(rng.choice([0, 1, 31, 32, 63, 64, 127, 128, 129, 1000, rng.randint(0, 4096)]))
        sig = key.sign(msg)
        assert verify(boot, sig, msg, pk), i
        if msg:
            assert not verify(boot, sig, flip(msg, rng.randrange(len(msg) * 8)), pk)
        assert not verify(boot, flip(sig, rng.randrange(512)), msg, pk)
        assert not verify(boot, sig, msg, flip(pk, rng.randrange(256)))


def test_every_single_bit_flip_of_a_header_signature_or_key_is_refused(boot, keyset) -> None:
    img = sign(keyset, b"payload" * 100, 0, "1.2.3")
    header, sig, pk = img[:128], img[128:192], keyset.image_pubs[0]
    assert verify(boot, sig, header, pk)
    refused = 0
    for bit in range(128 * 8):
        refused += not verify(boot, sig, flip(header, bit), pk)
    for bit in range(64 * 8):
        refused += not verify(boot, flip(sig, bit), header, pk)
    for bit in range(32 * 8):
        refused += not verify(boot, sig, header, flip(pk, bit))
    assert refused == (128 + 64 + 32) * 8


def test_non_canonical_and_degenerate_signatures_are_refused(boot) -> None:
    key = Ed25519PrivateKey.generate()
    pk, msg = keys.public_raw(key), b"m"
    sig = key.sign(msg)
    L = 2**252 + 27742317777372353535851937790883648493
    s = int.from_bytes(sig[32:], "little")
    malleable = sig[:32] + (s + L).to_bytes(32, "little")     # same point, S >= L
    assert not verify(boot, malleable, msg, pk)
    assert not verify(boot, b"\0" * 64, msg, pk)
    assert not verify(boot, sig, msg, b"\0" * 32)
    identity = (1).to_bytes(32, "little")                     # small-order public key
    assert not verify(boot, sig, msg, identity)


@pytest.mark.parametrize("msg,digest", NIST_SHA256, ids=["empty", "abc", "448bit", "896bit", "million-a"])
def test_nist_sha256_vectors(boot, msg: bytes, digest: str) -> None:
    out = boot.ffi.new("uint8_t[32]")
    boot.lib.hdc_boot_sha256(msg, len(msg), out)
    assert bytes(out).hex() == digest == hashlib.sha256(msg).hexdigest()


def test_streaming_sha256_equals_one_shot_at_any_split(boot) -> None:
    ffi, lib = boot.ffi, boot.lib
    rng = random.Random(256)
    ctx = ffi.new("hdc_boot_sha256_ctx *")
    out = ffi.new("uint8_t[32]")
    for _ in range(300):
        data = rng.randbytes(rng.randint(0, 700))
        lib.hdc_boot_sha256_init(ctx)
        at = 0
        while at < len(data):
            n = rng.choice([0, 1, 55, 56, 63, 64, 65, rng.randint(0, 200)])
            lib.hdc_boot_sha256_update(ctx, data[at:at + n], len(data[at:at + n]))
            at += n
        lib.hdc_boot_sha256_final(ctx, out)
        assert bytes(out) == hashlib.sha256(data).digest()


def test_sha512(boot) -> None:
    out = boot.ffi.new("uint8_t[64]")
    rng = random.Random(512)
    for n in (0, 3, 111, 112, 127, 128, 129, 1000):
        data = b"abc" if n == 3 else rng.randbytes(n)
        boot.lib.hdc_boot_sha512(data, len(data), out)
        assert bytes(out) == hashlib.sha512(data).digest()


def test_digest_equal(boot) -> None:
    a = bytes(range(32))
    assert boot.lib.hdc_boot_digest_equal(a, a, 32)
    for i in range(32):
        assert not boot.lib.hdc_boot_digest_equal(a, flip(a, i * 8 + 7), 32)


def unlock_message(level: int, seed: bytes) -> bytes:
    return b"HDC-UDS-UNLOCK-1" + bytes([level]) + seed


def test_security_seed_layout_and_key_check(boot) -> None:
    ffi, lib = boot.ffi, boot.lib
    service = Ed25519PrivateKey.generate()
    pub = keys.public_raw(service)
    rnd, uid = bytes(range(16)), bytes(range(100, 112))
    seed = ffi.new("uint8_t[32]")
    lib.hdc_boot_security_seed(rnd, uid, 0x4C780001, seed)
    assert bytes(seed) == rnd + uid + bytes.fromhex("4C780001")
    s = bytes(seed)
    key = service.sign(unlock_message(1, s))
    assert lib.hdc_boot_security_key_valid(pub, 1, s, key, 64)
    assert not lib.hdc_boot_security_key_valid(pub, 3, s, key, 64)           # other level
    assert not lib.hdc_boot_security_key_valid(pub, 1, flip(s, 5), key, 64)  # other seed: replay
    assert not lib.hdc_boot_security_key_valid(pub, 1, s, key[:63], 63)
    assert not lib.hdc_boot_security_key_valid(pub, 1, s, key + b"\0", 65)
    other = Ed25519PrivateKey.generate().sign(unlock_message(1, s))          # not the service key
    assert not lib.hdc_boot_security_key_valid(pub, 1, s, other, 64)
    for bit in range(512):
        assert not lib.hdc_boot_security_key_valid(pub, 1, s, flip(key, bit), 64)


def test_the_vendored_libsodium_matches_vendored_md() -> None:
    r = subprocess.run([sys.executable, str(bootcore.REPO / "tools" / "vendor_libsodium.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_the_committed_key_file_is_made_from_the_dev_keys() -> None:
    generated = bootcore.REPO / "firmware" / "boot" / "generated" / "boot_keys.c"
    assert generated.read_text() == keys.c_source_from_dir(keys.DEV_KEYS)


def test_the_built_in_keys_are_the_dev_keys(boot) -> None:
    k = boot.lib.hdc_boot_built_in_keys()
    assert k.image_key_count == 1
    assert bytes(k.image_key[0]) == (keys.DEV_KEYS / "image.pub").read_bytes()
    assert bytes(k.service_key) == (keys.DEV_KEYS / "service.pub").read_bytes()
    # and the committed private keys belong to them, loadable without a passphrase
    for kind in ("image", "service"):
        priv = keys.load_private(keys.DEV_KEYS / f"{kind}.pem")
        assert keys.public_raw(priv) == (keys.DEV_KEYS / f"{kind}.pub").read_bytes()
        assert (keys.DEV_KEYS / f"{kind}.pem").read_text().startswith("NOT FOR PRODUCTION")
