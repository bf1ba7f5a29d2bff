"""Builds and runs the libFuzzer harnesses for the tooling tests, through firmware/fuzz/fuzz.mk
(the same rules and flags as `make fuzz`), into a temporary directory: the repository's
build/fuzz and the committed corpus are never touched."""
from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .planted_bugs import PlantedBug

REPO = Path(__file__).resolve().parents[2]
FUZZ_MK = "firmware/fuzz/fuzz.mk"
SEEDS = REPO / "firmware" / "fuzz" / "corpus"
# -max_len as run_fuzzers.py gives each harness
MAX_LEN = {"drive_rx": 1024, "param_service": 512, "param_store": 2048, "unpack": 16,
           "uds_server": 4096}


def toolchain_missing() -> str | None:
    """Why the harnesses cannot be built here, or None."""
    clang = shutil.which(os.environ.get("FUZZ_CC", "clang"))
    if clang is None:
        return "clang is not installed (Debian: apt-get install clang libclang-rt-14-dev llvm)"
    return None


def libfuzzer_missing(tmp: Path) -> str | None:
    src = tmp / "probe.c"
    src.write_text("#include <stddef.h>\n#include <stdint.h>\n"
                   "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n);\n"
                   "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)"
                   " { (void)d; (void)n; return 0; }\n")
    proc = subprocess.run([os.environ.get("FUZZ_CC", "clang"),
                           "-fsanitize=fuzzer,address,undefined", str(src), "-o",
                           str(tmp / "probe")], capture_output=True, text=True)
    if proc.returncode != 0:
        return ("clang cannot link libFuzzer with ASan and UBSan (Debian: apt-get install "
                f"libclang-rt-14-dev): {proc.stderr.strip()[:300]}")
    return None


@dataclass(frozen=True)
class Build:
    """A FUZZ_BUILD directory; objects in a shared FUZZ_OBJ so a planted build compiles only
    its patched files. lib_srcs: the drive's library (FUZZ_LIB_SRCS), boot_srcs: the
    bootloader core that fuzz_uds_server links (FUZZ_BOOT_SRCS)."""

    build: Path
    obj: Path
    lib_srcs: tuple[str, ...]
    boot_srcs: tuple[str, ...] = ()

    def binary(self, harness: str) -> Path:
        return self.build / f"fuzz_{harness}"


def _make(args: list[str], **vars: str) -> None:
    cmd = ["make", "-s", "-f", FUZZ_MK, *(f"{k}={v}" for k, v in vars.items()), *args]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")


def _srcs(target: str) -> tuple[str, ...]:
    out = subprocess.run(["make", "-s", "-f", FUZZ_MK, target], cwd=REPO, check=True,
                         capture_output=True, text=True).stdout
    return tuple(out.split())


def lib_srcs() -> tuple[str, ...]:
    return _srcs("fuzz-lib-srcs")


def boot_srcs() -> tuple[str, ...]:
    return _srcs("fuzz-boot-srcs")


def build(where: Path, obj: Path, harnesses: list[str], srcs: tuple[str, ...],
          boot: tuple[str, ...] | None = None) -> Build:
    b = Build(where, obj, srcs, boot_srcs() if boot is None else boot)
    _make([str(b.binary(h)) for h in harnesses], FUZZ_BUILD=str(where), FUZZ_OBJ=str(obj),
          FUZZ_LIB_SRCS=" ".join(b.lib_srcs), FUZZ_BOOT_SRCS=" ".join(b.boot_srcs))
    return b


def plant(bug: PlantedBug, tmp: Path, base: Build) -> Build:
    """The harness of `bug` built on copies of the firmware sources with the bug planted."""
    patched: dict[str, str] = {}
    for p in bug.patches:
        text = patched.get(p.path, (REPO / p.path).read_text())
        n = text.count(p.old)
        assert n == 1, (f"planted bug {bug.name}: {p.old!r} occurs {n} times in {p.path} "
                        "(the firmware changed: update tests/fuzz/planted_bugs.py)")
        patched[p.path] = text.replace(p.old, p.new)
    src_dir = tmp / "src"
    src_dir.mkdir(parents=True, exist_ok=True)
    srcs = list(base.lib_srcs)
    boot = list(base.boot_srcs)
    for path, text in patched.items():
        # a name of its own: objects are named by file name in the shared FUZZ_OBJ
        copy = src_dir / f"planted_{bug.name}__{Path(path).name}"
        copy.write_text(text)
        listed = srcs if path in srcs else boot
        listed[listed.index(path)] = str(copy)
    return build(tmp / "build", base.obj, [bug.harness], tuple(srcs), tuple(boot))


@dataclass(frozen=True)
class Run:
    returncode: int
    log: str

    @property
    def violations(self) -> list[str]:
        return [line.split("SAFETY VIOLATION: ", 1)[1] for line in self.log.splitlines()
                if "SAFETY VIOLATION: " in line]


def _no_aslr() -> list[str]:
    """libFuzzer's comparison tracing also records pointer values; with address space layout
    randomisation they differ from run to run and so do the mutations. setarch -R turns it
    off for the one process (util-linux); without it the runs are seeded but not repeatable."""
    setarch = shutil.which("setarch")
    if setarch and subprocess.run([setarch, "-R", "true"], capture_output=True).returncode == 0:
        return [setarch, "-R"]
    return []


def fuzz(binary: Path, harness: str, runs: int, tmp: Path, seeds: bool) -> Run:
    """libFuzzer from a copy of the committed seeds or from an empty corpus, repeatable: one
    process, -seed=1, no time-driven corpus reload, no address randomisation, and the same
    arguments and environment every time (their size moves the stack, whose addresses the
    comparison tracing sees)."""
    work = tmp / "run"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    shutil.copy2(binary, work / "harness")
    if seeds:
        shutil.copytree(SEEDS / harness, work / "corpus")
    else:
        (work / "corpus").mkdir()
    (work / "artifacts").mkdir()
    env = {"PATH": "/usr/bin:/bin", "LC_ALL": "C"}
    proc = subprocess.run([*_no_aslr(), "./harness", "-seed=1", f"-runs={runs}", "-reload=0",
                           f"-max_len={MAX_LEN[harness]}", "-artifact_prefix=artifacts/",
                           "-timeout=20", "corpus"],
                          cwd=work, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, errors="replace", timeout=1800)
    return Run(proc.returncode, proc.stdout)
