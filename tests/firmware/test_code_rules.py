"""The firmware's code rules, checked on the code itself: no recursion (from the compiler's
call graph), no dynamic allocation, no mutable globals (from the object files' symbols)."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from .call_graph import call_edges, cycles

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
INCLUDES = ["-I" + str(FIRMWARE / d) for d in ("core/include", "protocol", "protocol/generated", "drive",
                                                 "drive/generated", "store", "boot")] + [
    "-I" + str(REPO / "third_party" / "libsodium" / "include" / "sodium")]   # sodium_glue.c
PORTABLE = sorted(
    p for p in FIRMWARE.rglob("*.c")
    if "ports" not in p.relative_to(FIRMWARE).parts
)


@pytest.fixture(scope="module")
def objects(tmp_path_factory: pytest.TempPathFactory) -> list[tuple[Path, Path, Path]]:
    out = tmp_path_factory.mktemp("fwobj")
    built = []
    for src in PORTABLE:
        obj = out / (src.stem + ".o")
        subprocess.run(["gcc", "-std=c99", "-O1", "-fcallgraph-info", *INCLUDES, "-c", str(src),
                        "-o", str(obj)], check=True, cwd=out)
        built.append((src, obj, obj.with_suffix(".ci")))
    return built


def test_there_is_portable_firmware_to_check() -> None:
    names = {p.name for p in PORTABLE}
    assert {"controller.c", "sliding_mode.c", "deadbeat_force.c"} <= names


def test_the_cycle_check_finds_recursion() -> None:
    """The checker both rule tests use can fail: direct, mutual and a clean graph."""
    ci = ('edge: { sourcename: "a" targetname: "b" }\nedge: { sourcename: "b" targetname: "a" }\n'
          'edge: { sourcename: "c" targetname: "c" }\nedge: { sourcename: "d" targetname: "a" }')
    found = cycles(call_edges([ci]))
    assert ["a", "b", "a"] in found and ["c", "c"] in found and len(found) == 2
    assert cycles(call_edges(['edge: { sourcename: "x" targetname: "y" }'])) == []


def test_no_recursion_in_the_call_graph(objects) -> None:
    edges = call_edges(ci.read_text() for _, _, ci in objects)
    found = cycles(edges)
    assert not found, f"recursion in firmware: {found}"
    assert sum(len(v) for v in edges.values()) > 50   # the graph was really read


def test_no_dynamic_allocation() -> None:
    pat = re.compile(r"\b(malloc|calloc|realloc|free)\s*\(")
    hits = [f"{p}:{i}" for p in FIRMWARE.rglob("*.[ch]")
            for i, line in enumerate(p.read_text().splitlines(), 1) if pat.search(line)]
    assert not hits


def test_no_mutable_globals_in_portable_code(objects) -> None:
    """State lives in structs passed in: no .data/.bss/common symbols (const tables are fine)."""
    offenders = []
    for src, obj, _ in objects:
        nm = subprocess.run(["nm", str(obj)], check=True, capture_output=True, text=True).stdout
        for line in nm.splitlines():
            parts = line.split()
            if len(parts) == 3 and parts[1] in "DdBbCGgSs":
                offenders.append(f"{src.relative_to(REPO)}: {parts[2]}")
    assert not offenders, offenders
