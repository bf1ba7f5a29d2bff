"""Bus load of the DBC's cyclic frames, and that protocol/README.md shows the same numbers."""
from __future__ import annotations

import subprocess
import sys

from protocol.bus_budget import LOAD_LIMIT, budget, format_budget, worst_case_bits

from .cbuild import REPO


def stuffed_bits_by_hand(n: int) -> int:
    """Worst case counted field by field: SOF 1, ID 11, RTR/IDE/r0 3, DLC 4, data 8n, CRC 15
    are stuffed (one stuff bit per 4 after the first); CRC delimiter, ACK 2, EOF 7, IFS 3."""
    stuffed = 1 + 11 + 3 + 4 + 8 * n + 15
    return stuffed + (stuffed - 1) // 4 + 1 + 2 + 7 + 3


def test_worst_case_bits_formula() -> None:
    assert [worst_case_bits(n) for n in range(9)] == [stuffed_bits_by_hand(n) for n in range(9)]
    assert worst_case_bits(8) == 135 and worst_case_bits(4) == 95


def test_default_cycle_is_under_the_limit() -> None:
    b = budget()
    # 1 kHz: SYNC (4 bytes) + 2 joint frames + torque (8 bytes); 100 Hz: 3 frames of 8 bytes.
    assert b.bits_per_cycle == 95 + 3 * 135 + 3 * 135 * 0.1
    assert b.load < LOAD_LIMIT
    assert round(100 * b.load, 2) == 54.05
    assert b.max_joint_rate_scaled(0.60) == 1110 and b.max_joint_rate_scaled(1.0) == 1850
    assert b.max_joint_rate_fixed_slow(0.60) == 1119


def test_readme_carries_the_printed_table() -> None:
    printed = subprocess.run([sys.executable, "-m", "protocol.bus_budget"], cwd=REPO, check=True,
                             capture_output=True, text=True).stdout
    assert printed == format_budget(budget())
    readme = (REPO / "protocol" / "README.md").read_text()
    assert printed in readme, "protocol/README.md is stale: paste `python -m protocol.bus_budget`"
