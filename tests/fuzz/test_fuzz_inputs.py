"""What the fuzz harnesses are fed must follow the firmware: the unpack harness's table lists
every generated unpack function and is what gen_unpack_cases.py makes of the DBC today, and
the committed seeds are what make_seeds.py writes (so a seed never drifts from the input
format it was written for). No compiler needed."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FUZZ = REPO / "firmware" / "fuzz"


def test_the_unpack_table_is_generated_from_todays_dbc() -> None:
    proc = subprocess.run([sys.executable, str(FUZZ / "gen_unpack_cases.py"), "--check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_generated_unpack_function_is_fuzzed() -> None:
    header = (REPO / "firmware/protocol/generated/hdc_can.h").read_text()
    unpacks = set(re.findall(r"int hdc_can_(\w+)_unpack\(", header))
    table = set(re.findall(r"X\((\w+), HDC_CAN_", (FUZZ / "unpack_cases.h").read_text()))
    assert unpacks and unpacks == table


def test_the_width_check_catches_a_missing_sign_extension() -> None:
    """The generated check is the property the unpack_sign planted bug trips: a 24-bit signed
    field must lie in [-2^23, 2^23 - 1]."""
    cases = (FUZZ / "unpack_cases.h").read_text()
    assert "(m->fx >= -8388608L && m->fx <= 8388607L)" in cases
    assert "(m->counter <= 15UL)" in cases


def test_the_committed_seeds_are_what_the_script_writes(tmp_path: Path) -> None:
    subprocess.run([sys.executable, str(FUZZ / "make_seeds.py"), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    for harness_dir in sorted(tmp_path.iterdir()):
        committed = FUZZ / "corpus" / harness_dir.name
        written = {p.name: p.read_bytes() for p in harness_dir.iterdir()}
        seeds = {p.name: p.read_bytes() for p in committed.glob("seed_*")}
        assert written == seeds, f"{committed}: run firmware/fuzz/make_seeds.py"
        assert 10 <= len(list(committed.iterdir())) <= 200, "a seed corpus of a few dozen files"
