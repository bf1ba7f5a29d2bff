"""The port's own code rules: warning-free on the host compiler too (the drivers also run
there in the tests), no recursion in its call graph, no dynamic allocation."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

from tests.firmware.call_graph import call_edges, cycles

from .g4_fake import INCLUDES, PORT, WARN

SOURCES = sorted(PORT.glob("*.c"))


def test_the_port_has_its_parts() -> None:
    names = {p.name for p in SOURCES}
    assert {"startup.c", "board.c", "fdcan.c", "g4_flash.c", "drive_port.c", "main.c",
            "boot_startup.c", "boot_main.c", "boot_port.c", "g4_rng.c", "g4_mailbox.c",
            "drive_uds.c"} <= names
    for f in ("boot.ld", "slot_a.ld", "slot_b.ld", "sections.ld", "port.mk", "boot.mk"):
        assert (PORT / f).is_file(), f


def test_every_port_file_goes_into_exactly_the_images_port_mk_says() -> None:
    """A new .c that is in no list would silently be in no image (and one in two lists in
    both): port.mk names each file once, common, application or bootloader."""
    mk = (PORT / "port.mk").read_text()
    lists = {}
    for name in ("G4_COMMON_SRCS", "G4_APP_PORT_SRCS", "G4_BOOT_PORT_SRCS"):
        m = re.search(rf"^{name} := \$\(addprefix \$\(G4_DIR\)/,([^)]*)\)", mk, re.M)
        assert m, name
        lists[name] = m.group(1).split()
    named = [f for files in lists.values() for f in files]
    assert sorted(named) == sorted(p.name for p in SOURCES)
    assert "main.c" in lists["G4_APP_PORT_SRCS"] and "boot_main.c" in lists["G4_BOOT_PORT_SRCS"]


def test_host_compiler_warning_free_and_no_recursion(tmp_path: Path) -> None:
    texts = []
    for src in SOURCES:
        # -S: the Cortex-M inline assembly of startup.c/board.c is never assembled here
        proc = subprocess.run(["gcc", *WARN, "-O1", "-fcallgraph-info", *INCLUDES, "-S", str(src),
                               "-o", str(tmp_path / (src.stem + ".s"))], cwd=tmp_path,
                              capture_output=True, text=True)
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
        texts.append((tmp_path / (src.stem + ".ci")).read_text())
    edges = call_edges(texts)
    assert sum(len(v) for v in edges.values()) > 30
    found = cycles(edges)
    assert not found, f"recursion in the port: {found}"


def test_no_dynamic_allocation() -> None:
    pat = re.compile(r"\b(malloc|calloc|realloc|free)\s*\(")
    assert not [p for p in PORT.glob("*.[ch]") if pat.search(p.read_text())]
