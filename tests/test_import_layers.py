"""The Python layout's architecture: protocol (the wire) is imported by hil (the bench) and host
(the console and drive client); hil never imports host; protocol imports neither. Read from
the source's import statements (module level and inside functions), so a lazy import inside a
function counts as much as one at the top."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("protocol", "hil", "host")
# what each package may import among the three (itself aside)
ALLOWED = {"protocol": set(), "hil": {"protocol"}, "host": {"protocol", "hil"}}


def imported_packages(path: Path, root: Path = REPO) -> set[str]:
    """The top-level packages among PACKAGES that a module imports, absolutely or relatively."""
    tree = ast.parse(path.read_text(), str(path))
    own = path.relative_to(root).parts[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:            # relative: inside its own package
                found.add(own)
            elif node.module:
                found.add(node.module.split(".")[0])
    return found & set(PACKAGES)


def package_graph(root: Path = REPO) -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {p: set() for p in PACKAGES}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            graph[pkg] |= imported_packages(path, root) - {pkg}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Pairs of packages that reach each other (through any path)."""
    reach = {p: set(graph[p]) for p in graph}
    for _ in graph:                      # transitive closure of a 3-node graph
        for p in reach:
            for q in list(reach[p]):
                reach[p] |= reach.get(q, set())
    return sorted((a, b) for a in reach for b in reach[a] if a < b and a in reach.get(b, set()))


def test_no_cycles_between_protocol_host_and_hil() -> None:
    graph = package_graph()
    assert cycles(graph) == [], f"import cycle between packages: {graph}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_each_package_imports_only_the_layers_below(pkg: str) -> None:
    offenders = {}
    for path in sorted((REPO / pkg).rglob("*.py")):
        bad = imported_packages(path) - {pkg} - ALLOWED[pkg]
        if bad:
            offenders[str(path.relative_to(REPO))] = sorted(bad)
    assert not offenders, (f"{pkg} must import only {sorted(ALLOWED[pkg]) or 'nothing'} of "
                           f"{PACKAGES}: {offenders}")


def test_the_check_finds_a_cycle(tmp_path: Path) -> None:
    """The checker itself: a hil module importing host, with host importing hil, is a cycle."""
    for pkg, text in (("protocol", "import math\n"),
                      ("hil", "def f():\n    from host.console import main\n"),
                      ("host", "from hil.scenario import load_scenario\n")):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "m.py").write_text(text)
    graph = package_graph(tmp_path)
    assert cycles(graph) == [("hil", "host")]
