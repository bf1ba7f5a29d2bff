"""What fuzz_uds_server starts from (issue 16): the fixture header and the seeds are what
firmware/fuzz/make_uds_seeds.py writes with the development keys; the fixture's images and
unlock key verify with those keys (else every run would be a finding at power-on); and the
seeds that say they complete a download really reach the commit (a coverage replay: the
lines after the installed mark run), while the refused ones do not."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey

from host.flash import image, keys, security

from . import fuzz_build

REPO = Path(__file__).resolve().parents[2]
FUZZ = REPO / "firmware" / "fuzz"
SEEDS = FUZZ / "corpus" / "uds_server"
DEV = REPO / "tools" / "keys" / "dev"


def fixture_array(name: str) -> bytes:
    text = (FUZZ / "uds_fixture.h").read_text()
    m = re.search(rf"static const uint8_t {name}\[(\d+)\] = \{{([^}}]*)\}};", text)
    assert m, f"{name} is not in uds_fixture.h"
    data = bytes(int(x, 16) for x in re.findall(r"0x([0-9a-f]{2})", m.group(2)))
    assert len(data) == int(m.group(1))
    return data


def test_the_fixture_and_the_seeds_are_what_the_script_writes(tmp_path: Path) -> None:
    subprocess.run([sys.executable, str(FUZZ / "make_uds_seeds.py"), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    assert (tmp_path / "uds_fixture.h").read_text() == (FUZZ / "uds_fixture.h").read_text(), \
        "run .venv/bin/python firmware/fuzz/make_uds_seeds.py"
    written = {p.name: p.read_bytes() for p in (tmp_path / "uds_server").iterdir()}
    committed = {p.name: p.read_bytes() for p in SEEDS.glob("seed_*")}
    assert written == committed, "run .venv/bin/python firmware/fuzz/make_uds_seeds.py"
    assert 10 <= len(list(SEEDS.iterdir())) <= 200


def test_the_fixture_images_and_key_verify_with_the_development_keys() -> None:
    pub = keys.read_public(DEV / "image.pub")
    assert fixture_array("UDS_FIXTURE_IMAGE_KEY") == pub
    for name, slot in (("UDS_FIXTURE_IMAGE_A", 0), ("UDS_FIXTURE_IMAGE_B", 1)):
        h = image.verify_image(fixture_array(name), public_keys=[pub], hardware_id=image.HW_LINUX_X86_64,
                               slot=slot)
        assert h.slot == slot
    seed = (fixture_array("UDS_FIXTURE_RANDOM") + fixture_array("UDS_FIXTURE_UID")
            + image.HW_LINUX_X86_64.to_bytes(4, "big"))
    service = Ed25519PublicKey.from_public_bytes(keys.read_public(DEV / "service.pub"))
    service.verify(fixture_array("UDS_FIXTURE_KEY"), security.unlock_message(1, seed))


def _line_counts(show: str, source_line: str) -> list[int]:
    """Execution counts llvm-cov show gives the lines holding source_line."""
    counts = []
    for line in show.splitlines():
        parts = line.split("|", 2)
        if len(parts) == 3 and source_line in parts[2]:
            c = parts[1].strip().replace(",", "")
            counts.append(int(float(c[:-1]) * 1000) if c.endswith("k") else int(c or 0))
    return counts


@pytest.fixture(scope="module")
def cov_harness(tmp_path_factory: pytest.TempPathFactory) -> Path:
    why = fuzz_build.toolchain_missing()
    if why is None and not (shutil.which("llvm-cov") and shutil.which("llvm-profdata")):
        why = "llvm-cov / llvm-profdata are missing (Debian: apt-get install llvm)"
    if why is not None:
        pytest.skip(why)
    root = tmp_path_factory.mktemp("fuzzcov")
    binary = root / "build" / "cov" / "fuzz_uds_server"
    proc = subprocess.run(["make", "-s", "-f", fuzz_build.FUZZ_MK, f"FUZZ_BUILD={root / 'build'}",
                           f"FUZZ_OBJ={root / 'obj'}", str(binary)], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return binary


def _commits(binary: Path, seed: str, tmp: Path) -> int:
    """How often the commit's last line (the target becomes INSTALLED) ran for one seed."""
    raw, merged = tmp / f"{seed}.profraw", tmp / f"{seed}.profdata"
    env = dict(os.environ, LLVM_PROFILE_FILE=str(raw))
    proc = subprocess.run([str(binary), "-runs=0", str(SEEDS / seed)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    subprocess.run(["llvm-profdata", "merge", "-sparse", str(raw), "-o", str(merged)], check=True)
    show = subprocess.run(["llvm-cov", "show", str(binary), f"-instr-profile={merged}",
                           str(REPO / "firmware/boot/boot_update.c")], check=True,
                          capture_output=True, text=True).stdout
    counts = _line_counts(show, "u->state = HDC_BOOT_UPDATE_INSTALLED;")
    assert len(counts) == 1, "boot_update.c's commit changed: update this test"
    return counts[0]


@pytest.mark.parametrize("seed,installs", [
    ("seed_full_download_raw", True), ("seed_full_download_small_blocks", True),
    ("seed_full_download_fixture", True), ("seed_slow_whole_slot_erase", True),
    ("seed_truncated_then_completed", True), ("seed_out_of_order_and_repeated_blocks", True),
    ("seed_tampered_payload", False), ("seed_tampered_signed_header", False),
    ("seed_tampered_signature", False), ("seed_foreign_image_for_slot_a", False),
    ("seed_more_data_than_announced", False),
])
def test_the_download_seeds_reach_the_commit_and_the_refused_ones_do_not(
        cov_harness: Path, tmp_path: Path, seed: str, installs: bool) -> None:
    assert (_commits(cov_harness, seed, tmp_path) > 0) == installs
