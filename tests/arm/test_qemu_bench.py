"""`make bench-arm`'s measurement, checked: the harness's own checks pass under
-icount shift=0 and refuse to count without it, and the paper configuration meets the
issue's goal (joint tick <= 500 instructions, task tick <= 3,000). Counts are deterministic
under -icount (they depend on the compiler's code only), so this cannot flake."""
from __future__ import annotations

import re
import shutil
import socket
import subprocess
from pathlib import Path

import pytest

from hil.experiments.arm_golden import CONFIG_NAMES

from .qemu_tools import QEMU_RUN, run_image

LINE = re.compile(r"^BENCH (\S+)\s+(joint_tick|task_tick)\s+n=(\d+)\s+min=(-?\d+)\s+"
                  r"mean=([\d.]+)\s+max=(-?\d+)", re.M)
JOINT_TICK_GOAL, TASK_TICK_GOAL = 500, 3000


def bench(image: Path, *icount: str) -> subprocess.CompletedProcess[str]:
    return run_image(image, *icount, "-append", "bench", timeout=300)


@pytest.fixture(scope="module")
def report(image: Path) -> dict[tuple[str, str], tuple[int, float, int]]:
    proc = bench(image, "-icount", "shift=0")
    assert proc.returncode == 0, f"bench self-checks failed:\n{proc.stdout[-3000:]}"
    assert "split replay vs hdc_controller_step: 0 of" in proc.stdout
    return {(m[0], m[1]): (int(m[3]), float(m[4]), int(m[5])) for m in LINE.findall(proc.stdout)}


def test_every_configuration_is_counted(report: dict) -> None:
    assert {c for c, _ in report} == set(CONFIG_NAMES)
    assert all(lo > 0 and lo <= mean <= hi for lo, mean, hi in report.values())


def test_the_paper_configuration_meets_the_instruction_goal(report: dict) -> None:
    assert report[("paper", "joint_tick")][2] <= JOINT_TICK_GOAL
    assert report[("paper", "task_tick")][2] <= TASK_TICK_GOAL


def test_the_bench_refuses_to_count_without_icount(image: Path) -> None:
    proc = bench(image)
    assert proc.returncode != 0 and "calibration FAILED" in proc.stdout


GDB_SCRIPT = """
import gdb
gdb.execute("set pagination off")
gdb.execute("target remote :{port}")
for fn in ("hdc_controller_task_tick", "hdc_controller_joint_tick"):
    bp = gdb.Breakpoint("*" + fn, internal=True)   # the first instruction, no prologue skip
    gdb.execute("continue", to_string=True)
    ret = int(gdb.parse_and_eval("$lr")) & ~1
    n = 0
    while True:
        gdb.execute("stepi", to_string=True)
        n += 1
        if int(gdb.parse_and_eval("$pc")) & ~1 == ret:
            break
    print("STEPPED", fn, n)
    bp.delete()
gdb.execute("kill")
"""


@pytest.mark.skipif(shutil.which("gdb-multiarch") is None,
                    reason="gdb-multiarch is not installed (apt-get install gdb-multiarch)")
def test_the_counts_agree_with_gdb_single_stepping(image: Path, report: dict,
                                                   tmp_path: Path) -> None:
    """An independent count: single-step the first task tick and joint tick of the paper
    configuration through QEMU's gdbstub, instruction by instruction up to the return."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    script = tmp_path / "count.py"
    script.write_text(GDB_SCRIPT.format(port=port))
    qemu = subprocess.Popen([*QEMU_RUN, "-icount", "shift=0", "-kernel", str(image), "-append",
                             "bench", "-gdb", f"tcp:127.0.0.1:{port}", "-S"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        gdb = subprocess.run(["gdb-multiarch", "-q", "-batch", "-nx", str(image), "-x", str(script)],
                             capture_output=True, text=True, timeout=120)
    finally:
        qemu.kill()
        qemu.wait(timeout=10)
    stepped = {m[0]: int(m[1]) for m in re.findall(r"STEPPED hdc_controller_(\w+) (\d+)",
                                                    gdb.stdout)}
    assert set(stepped) == {"task_tick", "joint_tick"}, gdb.stdout + gdb.stderr
    for what, exact in stepped.items():
        lo, _, hi = report[("paper", what)]
        assert lo - 4 <= exact <= hi + 4, f"{what}: gdb {exact}, bench {lo}..{hi} (+-4)"
