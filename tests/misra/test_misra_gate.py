"""The MISRA gate (tools/misra/misra_gate.py) catches what it is there for: a violation planted
in a copy of the firmware (an assignment in a condition and a goto in a clean file, a
precedence finding in a header, one more than a baseline records) fails the gate, which
names each one as file:line:rule; the deviations and the baseline it reads are well-formed; its verdict logic
is exact. The tests that run cppcheck skip without it (CI installs Debian's cppcheck 2.10,
which brings the misra addon: apt-get install cppcheck)."""
from __future__ import annotations

import importlib.util
import json
import re
import shutil
import sys
from collections import Counter
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[2]
GATE_PATH = REPO / "tools" / "misra" / "misra_gate.py"

# The files whose clean-up is pending (their owners edit them): the only ones the baseline
# may list. Every other checked file is clean or deviated.
PENDING = ("firmware/drive/drive.c", "firmware/drive/drive.h", "firmware/protocol/e2e_p02.c",
           "firmware/protocol/e2e_p02.h", "firmware/ports/stm32g474/")

# Planted in a clean file: an assignment used as a condition (13.4) and a goto (15.1).
CLEAN_FILE = "firmware/core/src/trig.c"
PLANT_CLEAN = """
int hdc_misra_planted(int x);
int hdc_misra_planted(int x)
{
    int y = 0;
    if ((y = x) != 0) { /* planted: 13.4 */
        goto done;      /* planted: 15.1 */
    }
    y = 1;
done:
    return y;
}
"""
# Planted in a header of a clean file: cppcheck's cache keys its results on the source alone,
# so this one is only seen if the gate notices the changed header (12.1).
CLEAN_HEADER = "firmware/core/include/hdc/trig.h"
PLANT_HEADER = """
static inline int hdc_misra_planted_inline(int a, int b) { return a + a * b; } /* planted: 12.1 */
"""
# Planted in a file of the baseline: one precedence finding more than it records (12.1). The
# planted run's baseline records one more 12.1 there than the real one (drive.c has none left),
# and two are planted.
BASELINE_FILE = "firmware/drive/drive.c"
PLANT_BASELINE = """
int hdc_misra_planted_precedence(int a, int b, int c);
int hdc_misra_planted_precedence(int a, int b, int c)
{
    return a + b * c; /* planted: 12.1 */
}
int hdc_misra_planted_precedence2(int a, int b, int c);
int hdc_misra_planted_precedence2(int a, int b, int c)
{
    return a * b + c; /* planted: 12.1-recorded */
}
"""


def load_gate() -> ModuleType:
    spec = importlib.util.spec_from_file_location("misra_gate", GATE_PATH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module      # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


gate = load_gate()


def finding(file: str, line: int, rule: str) -> object:
    return gate.Finding(file, line, 1, "style", rule, "misra violation")


def no_text(_finding: object) -> str:
    return ""


# --- the committed inputs -------------------------------------------------------------------

def test_the_deviations_file_is_well_formed_and_every_entry_has_its_reason() -> None:
    deviations = gate.load_deviations(gate.DEVIATIONS)
    assert deviations, "tools/misra/deviations.toml deviates nothing"
    for d in deviations:
        assert d.rule not in gate.MANDATORY
        assert d.category in (("tool",) if d.rule.startswith("cppcheck:")
                              else ("advisory", "required"))
        assert len(d.reason.split()) >= 15, f"{d.label}: say why, and what keeps it safe"
    # one entry per rule and scope: a second entry of a rule must differ in scope or match
    keys = [(d.rule, d.scope, d.match.pattern if d.match else None) for d in deviations]
    assert len(keys) == len(set(keys))


def test_the_baseline_lists_only_files_whose_clean_up_is_pending() -> None:
    baseline = gate.load_baseline(gate.BASELINE)
    for (file, rule), n in baseline.items():
        assert n > 0
        assert file.startswith(PENDING), (
            f"{file}:{rule} in tools/misra/baseline.txt: only the files of PENDING may carry "
            "findings; fix it or write a deviation")
        assert (REPO / file).exists(), f"{file} is gone: `make misra-baseline`"


def test_a_mandatory_rule_cannot_be_deviated(tmp_path: Path) -> None:
    path = tmp_path / "deviations.toml"
    path.write_text('[[deviation]]\nrule = "17.3"\ncategory = "required"\nscope = ["all"]\n'
                    'reason = "implicit function declarations are fine here, trust us"\n')
    with pytest.raises(gate.GateError, match="mandatory"):
        gate.load_deviations(path)


def test_a_deviation_needs_a_reason_and_a_scope(tmp_path: Path) -> None:
    path = tmp_path / "deviations.toml"
    path.write_text('[[deviation]]\nrule = "15.5"\ncategory = "advisory"\nscope = []\n'
                    'reason = "early returns read better than nested ifs"\n')
    with pytest.raises(gate.GateError, match="scope"):
        gate.load_deviations(path)
    path.write_text('[[deviation]]\nrule = "15.5"\ncategory = "advisory"\nscope = ["all"]\n'
                    'reason = "clearer"\n')
    with pytest.raises(gate.GateError, match="reason"):
        gate.load_deviations(path)


# --- the verdict, without cppcheck -----------------------------------------------------------

def test_cppcheck_output_is_parsed_and_anything_else_is_reported(tmp_path: Path) -> None:
    text = ("firmware/a.c\t12\t5\tstyle\tmisra-c2012-12.1\tmisra violation\n"
            "firmware/a.c\t12\t5\tstyle\tmisra-c2012-12.1\tmisra violation\n"       # duplicate
            "firmware/b.c\t3\t1\terror\tcomparePointers\tComparing pointers\n"
            "Traceback (most recent call last):\n")
    findings, other = gate.parse_output(text, tmp_path)
    assert [f.where for f in findings] == ["firmware/a.c:12:12.1", "firmware/b.c:3:cppcheck:comparePointers"]
    assert other == ["Traceback (most recent call last):"]


def test_deviated_baselined_new_and_stale_findings_are_told_apart() -> None:
    dev = gate.Deviation("15.5", "advisory", ("firmware/core/*",), None, "early returns")
    enum_only = gate.Deviation("5.7", "required", ("all",),
                               re.compile(r"^\s*enum\s*\{"), "anonymous enums")
    findings = [
        finding("firmware/core/src/a.c", 10, "15.5"),        # deviated by scope
        finding("firmware/drive/drive.c", 11, "15.5"),       # not in the 15.5 scope
        finding("firmware/core/src/a.c", 20, "5.7"),         # enum line: deviated
        finding("firmware/core/src/a.c", 30, "5.7"),         # other line: not
        finding("firmware/drive/drive.c", 40, "12.1"),
        finding("firmware/drive/drive.c", 41, "12.1"),
    ]
    lines = {20: "enum { A = 1 };", 30: "struct s { int a; };"}
    baseline: Counter[tuple[str, str]] = Counter({("firmware/drive/drive.c", "12.1"): 2,
                                                  ("firmware/drive/drive.c", "15.5"): 1,
                                                  ("firmware/store/crc32.c", "10.3"): 1})
    verdict = gate.evaluate(findings, [dev, enum_only], baseline,
                            lambda f: lines.get(f.line, ""))
    assert [f.where for f in verdict.deviated[0]] == ["firmware/core/src/a.c:10:15.5"]
    assert [f.where for f in verdict.deviated[1]] == ["firmware/core/src/a.c:20:5.7"]
    assert [(file, rule, allowed, [f.line for f in group])
            for file, rule, allowed, group in verdict.new] == [
        ("firmware/core/src/a.c", "5.7", 0, [30])]
    assert verdict.stale == [("firmware/store/crc32.c", "10.3", 1, 0)]
    assert not verdict.passed
    # one more finding in a baselined group is new, and all its candidates are named
    more = findings + [finding("firmware/drive/drive.c", 42, "12.1")]
    verdict = gate.evaluate(more, [dev, enum_only], baseline, lambda f: lines.get(f.line, ""))
    drive = [entry for entry in verdict.new if entry[:2] == ("firmware/drive/drive.c", "12.1")]
    assert drive and [f.line for f in drive[0][3]] == [40, 41, 42] and drive[0][2] == 2
    text = gate.report(verdict, [dev, enum_only], no_text)
    assert "firmware/drive/drive.c:42:12.1" in text and "MISRA gate: FAILED" in text


def test_a_written_baseline_reads_back_the_same(tmp_path: Path) -> None:
    pending: Counter[tuple[str, str]] = Counter({("firmware/drive/drive.c", "12.1"): 51,
                                                 ("firmware/drive/drive.c", "10.4"): 3,
                                                 ("firmware/ports/stm32g474/startup.c",
                                                  "cppcheck:comparePointers"): 1})
    text = gate.format_baseline(pending)
    lines = [line for line in text.splitlines() if not line.startswith("#")]
    assert lines == ["firmware/drive/drive.c:10.4 3", "firmware/drive/drive.c:12.1 51",
                     "firmware/ports/stm32g474/startup.c:cppcheck:comparePointers 1"]
    path = tmp_path / "baseline.txt"
    path.write_text(text)
    assert gate.load_baseline(path) == pending


def test_cached_results_go_when_a_header_or_their_source_changes(tmp_path: Path) -> None:
    """cppcheck 2.10 reuses a source's results after a header it includes changed, or after
    an edit that only moved its lines; the gate's own key catches both."""
    root = tmp_path / "tree"
    for d in gate.SOURCES + gate.INCLUDES:
        (root / d).mkdir(parents=True, exist_ok=True)
    header = root / "firmware" / "store" / "a.h"
    header.write_text("#define A 1\n")
    (root / "firmware" / "store" / "a.c").write_text("int a(void);\n")
    (root / "firmware" / "store" / "b.c").write_text("int b(void);\n")
    build = tmp_path / "build"

    def prepare() -> None:
        gate.prepare_build_dir(build, gate.cache_key(root, ["--addon=misra"], "Cppcheck 2.10"),
                               gate.source_hashes(root))

    prepare()
    for name in ("a.a1", "a.a1.dump", "b.a1", "b.a1.ctu-info"):
        (build / name).write_text("cached")
    prepare()
    assert all((build / n).exists() for n in ("a.a1", "b.a1")), "nothing changed: all stay"
    (root / "firmware" / "store" / "a.c").write_text("int a(void);\n\n")   # lines moved only
    prepare()
    assert not (build / "a.a1").exists() and not (build / "a.a1.dump").exists()
    assert (build / "b.a1").exists() and (build / "b.a1.ctu-info").exists()
    header.write_text("#define A 2\n")
    prepare()
    assert not (build / "b.a1").exists(), "a header changed: everything goes"
    assert (gate.cache_key(root, ["--addon=misra", "-DX"], "Cppcheck 2.10")
            != gate.cache_key(root, ["--addon=misra"], "Cppcheck 2.10"))


# --- the gate on a copy of the firmware, with cppcheck ---------------------------------------

needs_cppcheck = pytest.mark.skipif(
    shutil.which("cppcheck") is None,
    reason="cppcheck is not installed (apt-get install cppcheck: Debian 12's 2.10 brings the "
           "misra addon; CI installs it)")


def run_gate(root: Path, build_dir: Path, out: Path, capsys: pytest.CaptureFixture[str],
             baseline: Path | None = None) -> tuple[int, dict[str, object], str]:
    rc = gate.main(["--root", str(root), "--build-dir", str(build_dir), "--json", str(out),
                    *(["--baseline", str(baseline)] if baseline is not None else [])])
    text = capsys.readouterr().out
    assert rc in (0, 1), f"the gate could not check (exit {rc}):\n{text}"
    return rc, json.loads(out.read_text()), text


def new_where(verdict: dict[str, object]) -> set[str]:
    entries = verdict["new"]
    assert isinstance(entries, list)
    return {f"{e['file']}:{e['line']}:{e['rule']}" for e in entries}


def plant(path: Path, code: str) -> dict[str, int]:
    """Appends code to path; the line number of each '/* planted: RULE */' comment."""
    before = path.read_text()
    path.write_text(before + code)
    first = before.count("\n") + 1
    lines: dict[str, int] = {}
    for offset, line in enumerate(code.split("\n")):
        if "/* planted: " in line:
            lines[line.split("/* planted: ")[1].split(" ")[0]] = first + offset
    return lines


@needs_cppcheck
def test_the_gate_fails_on_a_planted_violation_and_names_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = tmp_path / "tree"
    shutil.copytree(REPO / "firmware", root / "firmware",
                    ignore=shutil.ignore_patterns("fuzz", "__pycache__", "*.o"))
    shutil.copytree(REPO / "third_party", root / "third_party")   # libsodium's headers (boot)
    build_dir = tmp_path / "cppcheck-build"
    cache = REPO / "build" / "misra"
    if cache.is_dir():       # `make misra` ran here: start from its per-file results
        shutil.copytree(cache, build_dir)

    rc_clean, clean, _ = run_gate(root, build_dir, tmp_path / "clean.json", capsys)

    at = plant(root / CLEAN_FILE, PLANT_CLEAN)
    header = root / CLEAN_HEADER
    guarded = header.read_text()
    end = guarded.rindex("#endif")
    header.write_text(guarded[:end])                  # the inline function inside the guard
    at_header = plant(header, PLANT_HEADER)
    header.write_text(header.read_text() + "\n" + guarded[end:])
    at_baseline = plant(root / BASELINE_FILE, PLANT_BASELINE)
    recorded = gate.load_baseline(gate.BASELINE)
    recorded[(BASELINE_FILE, "12.1")] += 1
    baseline = tmp_path / "baseline.txt"
    baseline.write_text(gate.format_baseline(recorded))
    rc, planted, text = run_gate(root, build_dir, tmp_path / "planted.json", capsys, baseline)

    assert rc == 1 and planted["passed"] is False, text
    found = new_where(planted) - new_where(clean)
    expected = {f"{CLEAN_FILE}:{at['13.4']}:13.4", f"{CLEAN_FILE}:{at['15.1']}:15.1",
                f"{CLEAN_HEADER}:{at_header['12.1']}:12.1",
                f"{BASELINE_FILE}:{at_baseline['12.1']}:12.1",
                f"{BASELINE_FILE}:{at_baseline['12.1-recorded']}:12.1"}
    assert expected <= new_where(planted), f"not named: {expected - new_where(planted)}\n{text}"
    for where in expected:
        assert where in text, f"{where} missing from the report:\n{text}"
    assert f"NEW {BASELINE_FILE}:12.1" in text and "the baseline allows" in text
    assert "MISRA gate: FAILED" in text
    # nothing else moved: the plant's findings are all in the two planted files
    assert {w.split(":")[0] for w in found} <= {CLEAN_FILE, CLEAN_HEADER, BASELINE_FILE}, found
    if rc_clean == 0:
        assert clean["passed"] is True
