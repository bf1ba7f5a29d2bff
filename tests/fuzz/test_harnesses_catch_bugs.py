"""The fuzz campaign cannot pass vacuously (issue 14): each harness check is shown catching a
bug planted in a copy of the firmware (tests/fuzz/planted_bugs.py) within a fixed number of
deterministic libFuzzer runs (-seed=1), from the committed seeds and from an empty corpus (the
search reaches it, not only a seed), and the unmodified firmware runs the same numbers
without a finding. The runner (firmware/fuzz/run_fuzzers.py, what
`make fuzz` and `make fuzz-ci` call) is shown failing on the planted build and counting
executions on the clean one.

Needs clang with libFuzzer (Debian: clang libclang-rt-14-dev); skipped, saying so, without."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from . import fuzz_build
from .planted_bugs import BUGS, SEED_RUNS, PlantedBug

HARNESSES = ["drive_rx", "param_service", "param_store", "unpack", "uds_server"]


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> fuzz_build.Build:
    why = fuzz_build.toolchain_missing()
    if why is None:
        why = fuzz_build.libfuzzer_missing(tmp_path_factory.mktemp("probe"))
    if why is not None:
        pytest.skip(why)
    root = tmp_path_factory.mktemp("fuzz")
    return fuzz_build.build(root / "clean", root / "obj", HARNESSES, fuzz_build.lib_srcs())


def test_every_harness_check_has_a_planted_bug() -> None:
    """Each harness is shown catching something, and each bug names what should catch it."""
    assert {b.harness for b in BUGS} == set(HARNESSES)
    assert all(b.caught_by and b.runs_from_nothing > 0 for b in BUGS)
    assert len({b.name for b in BUGS}) == len(BUGS)


@pytest.mark.parametrize("seeds", [True, False], ids=["from_seeds", "from_nothing"])
@pytest.mark.parametrize("bug", BUGS, ids=lambda b: b.name)
def test_a_planted_bug_is_found(bug: PlantedBug, seeds: bool, clean: fuzz_build.Build,
                                tmp_path: Path) -> None:
    planted = fuzz_build.plant(bug, tmp_path, clean)
    runs = SEED_RUNS if seeds else bug.runs_from_nothing
    run = fuzz_build.fuzz(planted.binary(bug.harness), bug.harness, runs, tmp_path, seeds)
    assert run.returncode != 0, f"{bug.name}: no finding in {runs} runs\n" + run.log[-2000:]
    # found by the property that names this defect, not by something else breaking
    assert run.violations, f"{bug.name}: a crash, but no safety property:\n{run.log[-3000:]}"
    assert run.violations[0] in bug.caught_by, (
        f"{bug.name}: caught as {run.violations[0]!r}, expected one of {bug.caught_by}")


@pytest.mark.parametrize("seeds", [True, False], ids=["from_seeds", "from_nothing"])
@pytest.mark.parametrize("harness", HARNESSES)
def test_the_unmodified_firmware_runs_as_long_without_a_finding(
        harness: str, seeds: bool, clean: fuzz_build.Build, tmp_path: Path) -> None:
    runs = SEED_RUNS if seeds else max(b.runs_from_nothing for b in BUGS if b.harness == harness)
    run = fuzz_build.fuzz(clean.binary(harness), harness, runs, tmp_path, seeds)
    assert run.returncode == 0 and not run.violations, run.log[-3000:]
    assert f"Done {runs} runs" in run.log, run.log[-1000:]


def _runner(build: Path, tmp: Path, harness: str) -> subprocess.CompletedProcess[str]:
    seeds = tmp / "seeds"
    if not (seeds / harness).exists():
        (seeds / harness).parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["cp", "-r", str(fuzz_build.SEEDS / harness), str(seeds / harness)],
                       check=True)
    return subprocess.run([sys.executable, str(fuzz_build.REPO / "firmware/fuzz/run_fuzzers.py"),
                           "--build", str(build), "--seeds", str(seeds), "run",
                           "--seconds-each", "3", harness],
                          capture_output=True, text=True, timeout=600)


def test_the_runner_fails_on_a_finding_and_counts_executions(
        clean: fuzz_build.Build, tmp_path: Path) -> None:
    bug = next(b for b in BUGS if b.name == "unpack_sign")
    planted = fuzz_build.plant(bug, tmp_path / "planted", clean)
    found = _runner(planted.build, tmp_path, bug.harness)
    assert found.returncode == 1, found.stdout + found.stderr
    assert "FINDING in unpack" in found.stdout
    assert list((planted.build / "findings" / "unpack").glob("crash-*")), "no crash input kept"
    ok = _runner(clean.build, tmp_path, "unpack")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    total = [line for line in ok.stdout.splitlines() if line.strip().startswith("total")]
    assert total and int(total[0].split()[1].replace(",", "")) > 1000, ok.stdout
    assert list((clean.build / "corpus" / "unpack").iterdir()), "no corpus entries kept"
