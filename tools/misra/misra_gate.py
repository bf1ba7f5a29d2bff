#!/usr/bin/env python3
"""The MISRA C:2012 gate of the firmware: cppcheck's misra addon over the product code, every
finding either covered by a documented deviation (tools/misra/deviations.toml) or counted in
the baseline of pending clean-ups (tools/misra/baseline.txt); anything else fails.

    python3 tools/misra/misra_gate.py                     the gate (`make misra`, CI)
    python3 tools/misra/misra_gate.py --update-baseline   rewrite baseline.txt from today's
                                                          findings (`make misra-baseline`)
    options: --root DIR (check a copy of the tree, e.g. in a test), --jobs N, --json FILE,
             --list (print every finding), --cppcheck EXE, --build-dir DIR

What is checked (SOURCES below): firmware/core, protocol (with generated/), drive (with
generated/), store, boot (the bootloader core) and the ports that ship a drive, ports/linux
(hdc-drive) and ports/stm32g474 (the drive image), in one cppcheck run so that the addon's
whole-program rules (unused macros and types, unique identifiers) see the whole of it; the
includes are the native build's plus the two ports' and libsodium's, the defines the STM32
image's defaults. Not checked: ports/mps2_an386 (a QEMU test image), ports/native (a
benchmark), ports/cffi, firmware/fuzz.

The verdict:
  - a finding covered by a deviation (rule, file in scope, source line matching the optional
    pattern) is deviated;
  - the others are counted per file and rule against the baseline. More than the baseline
    holds is a regression: the gate prints each candidate as file:line:rule and fails. Fewer
    fails too (the baseline is stale: record the improvement with `make misra-baseline`), so
    the baseline always equals what is there and can only shrink by review.
The baseline exists for files whose owners clean them later; every other file has none.
Exit status: 0 pass, 1 findings beyond the deviations and the baseline, 2 the checker could not
run (cppcheck missing, output not understood, a malformed deviations file).

cppcheck is run with --cppcheck-build-dir (default build/misra under the root), so that an
unchanged source is not analysed again. cppcheck 2.10 keys its cached results on a source's
tokens alone: a changed header it includes, or a source edit that only moves lines, leaves the
old result (old findings, old line numbers). The gate therefore keeps its own key: every header
of the checked tree byte for byte, the options and the cppcheck version (any change empties the
directory), and each source's bytes (a changed source has its cached results deleted).
"""
from __future__ import annotations

import argparse
import dataclasses
import fnmatch
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
DEVIATIONS = HERE / "deviations.toml"
BASELINE = HERE / "baseline.txt"

# Directories cppcheck walks (for .c files), relative to the root.
SOURCES: tuple[str, ...] = (
    "firmware/core/src",
    "firmware/protocol",
    "firmware/drive",
    "firmware/store",
    "firmware/boot",
    "firmware/ports/linux",
    "firmware/ports/stm32g474",
)
# The Makefile's INCLUDES, and the two ports' own directories.
INCLUDES: tuple[str, ...] = (
    "firmware/core/include",
    "firmware/protocol",
    "firmware/protocol/generated",
    "firmware/drive",
    "firmware/drive/generated",
    "firmware/store",
    "firmware/boot",
    "third_party/libsodium/include/sodium",
    "firmware/ports/linux",
    "firmware/ports/stm32g474",
)
# One configuration, the shipped one: float32 (HDC_REAL_DOUBLE undefined), the STM32 image's
# defaults (firmware/ports/stm32g474/port.mk). Given -D, cppcheck checks only this one.
DEFINES: tuple[str, ...] = ("HDC_G4_CYCLE_MASTER=0", "HDC_G4_HSE_HZ=24000000UL")
CPPCHECK_OPTIONS: tuple[str, ...] = ("--addon=misra", "--std=c99", "--platform=unix64", "--quiet")
TEMPLATE = "{file}\\t{line}\\t{column}\\t{severity}\\t{id}\\t{message}"
MISRA_ID = re.compile(r"^misra-c2012-(\d+\.\d+)$")

# MISRA C:2012's mandatory rules (with Amendments 1-2): no deviation is permitted.
MANDATORY = frozenset({"9.1", "12.5", "13.6", "17.3", "17.4", "17.6", "19.1", "21.13", "21.17",
                       "21.18", "21.19", "21.20", "22.2", "22.4", "22.5", "22.6"})
CATEGORIES = ("advisory", "required")

# Our own one-line reminders of the rules a change is most likely to break (not MISRA's text).
RULE_HINTS: dict[str, str] = {
    "2.2": "code with no effect (dead code)",
    "2.3": "a type declared and never used",
    "2.4": "a struct, union or enum tag declared and never used",
    "2.5": "a macro defined and never used",
    "2.7": "a function parameter that is never used",
    "5.7": "a struct, union or enum tag used twice",
    "5.9": "two functions or objects with internal linkage share a name: rename one",
    "7.1": "an octal constant",
    "7.3": "lowercase 'l' in a literal suffix: write L",
    "8.4": "an external definition without a declaration in view: declare it in its header",
    "8.7": "an external function or object referenced from one file only: make it static",
    "8.9": "an object used in one function only: define it in that function (static const)",
    "9.3": "an array partly initialised: initialise every element (or {0})",
    "10.1": "an operand of an inappropriate essential type (e.g. an enum in a shift, a bool in "
            "arithmetic): cast it",
    "10.3": "an assignment to a narrower or different essential type: cast or change the type",
    "10.4": "the operands of an operator have different essential types (e.g. int vs enum, "
            "signed vs unsigned): cast one",
    "10.6": "a composite expression assigned to a wider type: compute in the wider type",
    "10.7": "a composite expression as an operand of a wider type: cast it first",
    "10.8": "a composite expression cast to a wider or different type: cast its operands",
    "11.8": "a cast removes const or volatile",
    "11.9": "NULL is the only null pointer constant: write NULL, not 0",
    "12.1": "add parentheses that make the precedence explicit (operands of && and ||, mixed "
            "arithmetic, ?: conditions, sizeof(x))",
    "12.2": "a shift by more than the essential width of its left operand (1u is 8 bits): "
            "shift a uint32_t",
    "12.3": "the comma operator (or a declaration of several names): one per statement",
    "13.3": "++ or -- together with other side effects: a statement of its own",
    "13.4": "the result of an assignment is used (e.g. in a condition)",
    "14.2": "a for loop that is not well-formed (one counter, not changed in the body)",
    "14.4": "a condition that is not essentially boolean: compare explicitly",
    "15.1": "goto",
    "15.4": "more than one break or goto ends a loop",
    "15.6": "a body that is not a compound statement: add braces",
    "15.7": "an if ... else if chain without a final else: add else { /* why nothing */ }",
    "16.4": "a switch without default",
    "17.7": "the return value of a non-void function is ignored: use it or cast to (void)",
    "17.8": "a function parameter is modified: copy it to a local",
    "18.4": "pointer arithmetic with + or -: index the array",
    "20.7": "a macro parameter not in parentheses in the expansion",
    "21.3": "dynamic memory (malloc, free): the firmware has none",
    "21.15": "memcpy/memcmp between pointers to different types",
}


class GateError(Exception):
    """The gate could not judge: the checker did not run, or its input is malformed."""


@dataclasses.dataclass(frozen=True)
class Finding:
    file: str          # relative to the root, with /
    line: int
    column: int
    severity: str
    rule: str          # "15.5" for MISRA, "cppcheck:<id>" for cppcheck's own checks
    message: str

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}:{self.rule}"


@dataclasses.dataclass(frozen=True)
class Deviation:
    rule: str
    category: str
    scope: tuple[str, ...]
    match: re.Pattern[str] | None
    reason: str

    def covers(self, finding: Finding, line_text: Callable[[Finding], str]) -> bool:
        if finding.rule != self.rule:
            return False
        if "all" not in self.scope and not any(fnmatch.fnmatchcase(finding.file, pattern)
                                               for pattern in self.scope):
            return False
        return self.match is None or self.match.search(line_text(finding)) is not None

    @property
    def label(self) -> str:
        where = "all" if "all" in self.scope else ", ".join(self.scope)
        pattern = f" /{self.match.pattern}/" if self.match is not None else ""
        return f"{self.rule} [{where}]{pattern}"


@dataclasses.dataclass
class Verdict:
    findings: list[Finding]
    deviated: list[list[Finding]]                        # per deviation, in file order
    pending: Counter[tuple[str, str]]                    # (file, rule) not deviated
    baseline: Counter[tuple[str, str]]
    new: list[tuple[str, str, int, list[Finding]]]       # file, rule, allowed, the candidates
    stale: list[tuple[str, str, int, int]]               # file, rule, baseline, found

    @property
    def passed(self) -> bool:
        return not self.new and not self.stale


def load_deviations(path: Path) -> list[Deviation]:
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise GateError(f"{path}: {exc}") from exc
    entries = data.get("deviation")
    if not isinstance(entries, list) or not entries:
        raise GateError(f"{path}: no [[deviation]] entries")
    out: list[Deviation] = []
    for i, entry in enumerate(entries, start=1):
        where = f"{path.name}, deviation {i}"
        if not isinstance(entry, dict):
            raise GateError(f"{where}: not a table")
        unknown = set(entry) - {"rule", "category", "scope", "match", "reason"}
        if unknown:
            raise GateError(f"{where}: unknown keys {sorted(unknown)}")
        rule, category, scope = entry.get("rule"), entry.get("category"), entry.get("scope")
        match, reason = entry.get("match"), entry.get("reason")
        if not isinstance(rule, str) or not (re.fullmatch(r"\d+\.\d+", rule)
                                             or rule.startswith("cppcheck:")):
            raise GateError(f"{where}: rule must be like \"15.5\" or \"cppcheck:<id>\"")
        if rule in MANDATORY or category == "mandatory":
            raise GateError(f"{where}: rule {rule} is mandatory in MISRA C:2012: it cannot be "
                            "deviated, only fixed")
        if rule.startswith("cppcheck:") and category != "tool":
            raise GateError(f"{where}: a cppcheck check (not a MISRA rule) has category \"tool\"")
        if not rule.startswith("cppcheck:") and category not in CATEGORIES:
            raise GateError(f"{where}: category must be one of {CATEGORIES}")
        if (not isinstance(scope, list) or not scope
                or not all(isinstance(s, str) and s for s in scope)):
            raise GateError(f"{where}: scope must be a non-empty list of paths or globs, or "
                            "[\"all\"]")
        if match is not None and not isinstance(match, str):
            raise GateError(f"{where}: match must be a regular expression string")
        if not isinstance(reason, str) or len(reason.split()) < 5:
            raise GateError(f"{where}: a deviation needs its reason")
        try:
            pattern = re.compile(match) if match is not None else None
        except re.error as exc:
            raise GateError(f"{where}: match: {exc}") from exc
        out.append(Deviation(rule, category, tuple(scope), pattern, " ".join(reason.split())))
    return out


def load_baseline(path: Path) -> Counter[tuple[str, str]]:
    counts: Counter[tuple[str, str]] = Counter()
    if not path.exists():
        return counts
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"(\S+):(\d+\.\d+|cppcheck:\S+)\s+(\d+)", line)
        if m is None:
            raise GateError(f"{path}:{number}: expected 'path:rule count', got {raw!r}")
        key = (m.group(1), m.group(2))
        if key in counts:
            raise GateError(f"{path}:{number}: {key[0]}:{key[1]} listed twice")
        counts[key] = int(m.group(3))
    return counts


def format_baseline(pending: Counter[tuple[str, str]]) -> str:
    lines = [
        "# MISRA C:2012 findings not yet fixed, per file and rule, that tools/misra/misra_gate.py",
        "# accepts for now (the count must match exactly: fewer is recorded, more is a",
        "# regression). Only for files whose owners clean them later; everything else is fixed",
        "# or a documented deviation (deviations.toml). Written by `make misra-baseline`.",
    ]
    lines += [f"{file}:{rule} {n}" for (file, rule), n in sorted(pending.items(),
                                                                  key=lambda kv: sort_key(*kv[0]))
              if n > 0]
    return "\n".join(lines) + "\n"


def rule_key(rule: str) -> tuple[int, int, str]:
    m = re.fullmatch(r"(\d+)\.(\d+)", rule)
    return (int(m.group(1)), int(m.group(2)), "") if m else (999, 0, rule)


def sort_key(file: str, rule: str) -> tuple[str, tuple[int, int, str]]:
    return (file, rule_key(rule))


def parse_output(text: str, root: Path) -> tuple[list[Finding], list[str]]:
    """Findings in cppcheck's TEMPLATE format, and the lines that are not findings."""
    findings: list[Finding] = []
    seen: set[tuple[str, int, int, str]] = set()
    other: list[str] = []
    for raw in text.splitlines():
        if not raw.strip():
            continue
        parts = raw.split("\t", 5)
        if len(parts) != 6 or not parts[1].isdigit() or not parts[2].isdigit():
            other.append(raw)
            continue
        file, line, column, severity, ident, message = parts
        m = MISRA_ID.match(ident)
        rule = m.group(1) if m else f"cppcheck:{ident}"
        path = Path(file)
        if path.is_absolute():
            try:
                path = path.relative_to(root)
            except ValueError:
                pass
        rel = Path(os.path.normpath(path)).as_posix()
        key = (rel, int(line), int(column), rule)
        if key not in seen:
            seen.add(key)
            findings.append(Finding(rel, int(line), int(column), severity, rule, message))
    findings.sort(key=lambda f: (f.file, f.line, f.column, rule_key(f.rule)))
    return findings, other


def source_lines(root: Path) -> Callable[[Finding], str]:
    cache: dict[str, list[str]] = {}

    def text(finding: Finding) -> str:
        if finding.file not in cache:
            try:
                cache[finding.file] = (root / finding.file).read_text(errors="replace").splitlines()
            except OSError:
                cache[finding.file] = []
        lines = cache[finding.file]
        return lines[finding.line - 1] if 0 < finding.line <= len(lines) else ""

    return text


def evaluate(findings: Sequence[Finding], deviations: Sequence[Deviation],
             baseline: Counter[tuple[str, str]], line_text: Callable[[Finding], str]) -> Verdict:
    deviated: list[list[Finding]] = [[] for _ in deviations]
    groups: dict[tuple[str, str], list[Finding]] = {}
    for f in findings:
        for i, d in enumerate(deviations):
            if d.covers(f, line_text):
                deviated[i].append(f)
                break
        else:
            groups.setdefault((f.file, f.rule), []).append(f)
    pending: Counter[tuple[str, str]] = Counter({k: len(v) for k, v in groups.items()})
    new = [(file, rule, baseline.get((file, rule), 0), groups[(file, rule)])
           for (file, rule) in sorted(groups, key=lambda k: sort_key(*k))
           if pending[(file, rule)] > baseline.get((file, rule), 0)]
    stale = [(file, rule, n, pending.get((file, rule), 0))
             for (file, rule), n in sorted(baseline.items(), key=lambda kv: sort_key(*kv[0]))
             if pending.get((file, rule), 0) < n]
    return Verdict(list(findings), deviated, pending, baseline, new, stale)


def cppcheck_version(cppcheck: str) -> str:
    out = subprocess.run([cppcheck, "--version"], capture_output=True, text=True, check=False)
    return out.stdout.strip() or out.stderr.strip()


def cache_key(root: Path, cmd: Sequence[str], version: str) -> str:
    """What every cached result depends on besides its own source: every header of the checked
    tree (name and content), the command line and the cppcheck version."""
    h = hashlib.sha256()
    h.update("\0".join([version, *cmd]).encode())
    headers = sorted({p for d in SOURCES + INCLUDES for p in (root / d).rglob("*.h")})
    for path in headers:
        h.update(b"\0" + path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def source_hashes(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for d in SOURCES for p in sorted((root / d).rglob("*.c"))}


def prepare_build_dir(build_dir: Path, key: str, sources: dict[str, str] | None = None) -> None:
    """Empties cppcheck's build directory unless it was filled under the same key, and drops
    the cached results of every source whose bytes changed; records the new state."""
    stamp = build_dir / "misra-gate.json"
    state: dict[str, object] = {}
    if stamp.is_file():
        try:
            state = json.loads(stamp.read_text())
        except ValueError:
            state = {}
    if build_dir.is_dir() and state.get("key") != key:
        shutil.rmtree(build_dir)
        state = {}
    build_dir.mkdir(parents=True, exist_ok=True)
    before = state.get("sources")
    old: dict[str, str] = before if isinstance(before, dict) else {}
    changed = {Path(src).stem for src, digest in (sources or {}).items() if old.get(src) != digest}
    if changed:
        # cppcheck names a source's results after its file name: <stem>.a1, .a1.dump, ...
        for path in build_dir.iterdir():
            if path.name.split(".", 1)[0] in changed and path.name != stamp.name:
                path.unlink()
    stamp.write_text(json.dumps({"key": key, "sources": sources or {}}, indent=1) + "\n")


def run_cppcheck(root: Path, cppcheck: str, build_dir: Path, jobs: int,
                 version: str = "") -> str:
    missing = [s for s in SOURCES + INCLUDES if not (root / s).is_dir()]
    if missing:
        raise GateError(f"not in {root}: {', '.join(missing)}")
    options = [*CPPCHECK_OPTIONS, f"--addon-python={sys.executable}", f"--template={TEMPLATE}",
               *(f"-I{d}" for d in INCLUDES), *(f"-D{d}" for d in DEFINES)]
    prepare_build_dir(build_dir, cache_key(root, options, version), source_hashes(root))
    cmd = [cppcheck, *options, f"--cppcheck-build-dir={build_dir}", f"-j{jobs}", *SOURCES]
    proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise GateError(f"cppcheck exited with {proc.returncode}:\n{proc.stdout}{proc.stderr}")
    return proc.stdout + proc.stderr


def report(verdict: Verdict, deviations: Sequence[Deviation], line_text: Callable[[Finding], str],
           list_all: bool = False) -> str:
    out: list[str] = []
    by_rule: dict[str, Counter[str]] = {}
    for f in verdict.findings:
        by_rule.setdefault(f.rule, Counter())["found"] += 1
    for group in verdict.deviated:
        for f in group:
            by_rule[f.rule]["deviated"] += 1
    for (file, rule), n in verdict.pending.items():
        allowed = verdict.baseline.get((file, rule), 0)
        by_rule[rule]["baseline"] += min(n, allowed)
        by_rule[rule]["new"] += max(0, n - allowed)
    out.append(f"{'rule':<26} {'found':>6} {'deviated':>9} {'baseline':>9} {'new':>5}")
    totals: Counter[str] = Counter()
    for rule in sorted(by_rule, key=rule_key):
        c = by_rule[rule]
        totals.update(c)
        out.append(f"{rule:<26} {c['found']:>6} {c['deviated']:>9} {c['baseline']:>9} "
                   f"{c['new']:>5}")
    out.append(f"{'total':<26} {totals['found']:>6} {totals['deviated']:>9} "
               f"{totals['baseline']:>9} {totals['new']:>5}")
    unused = [d.label for d, group in zip(deviations, verdict.deviated) if not group]
    if unused:
        out.append("\nnote: deviations that cover no finding today (remove them once the code "
                   "no longer needs them):")
        out += [f"  {label}" for label in unused]
    if list_all:
        out.append("\nevery finding:")
        out += [f"  {f.where}  {line_text(f).strip()}" for f in verdict.findings]
    for file, rule, allowed, group in verdict.new:
        hint = RULE_HINTS.get(rule, "see MISRA C:2012" if ":" not in rule else group[0].message)
        if allowed == 0:
            out.append(f"\nNEW {file}:{rule} ({len(group)}): {hint}")
        else:
            out.append(f"\nNEW {file}:{rule}: {len(group)} findings, the baseline allows "
                       f"{allowed}; one of these is new: {hint}")
        out += [f"  {f.where}:{f.column}  {line_text(f).strip()}" for f in group]
    for file, rule, allowed, found in verdict.stale:
        out.append(f"\nSTALE baseline {file}:{rule}: {allowed} recorded, {found} found")
    if verdict.new:
        out.append("\nThe MISRA gate fails on new findings. Fix them (the hint above, the rule in "
                   "MISRA C:2012). A rule that cannot hold there needs a documented [[deviation]] "
                   "in tools/misra/deviations.toml (its reason, the narrowest scope and match); "
                   "tools/misra/baseline.txt is only for pending clean-ups of existing code.")
    if verdict.stale:
        out.append("\nFewer findings than the baseline records: good. Record it with "
                   "`make misra-baseline` (tools/misra/baseline.txt) in the same change.")
    out.append("\nMISRA gate: " + ("passed" if verdict.passed else "FAILED"))
    return "\n".join(out)


def verdict_json(verdict: Verdict, version: str) -> dict[str, object]:
    return {
        "cppcheck": version,
        "passed": verdict.passed,
        "found": len(verdict.findings),
        "deviated": sum(len(g) for g in verdict.deviated),
        "by_rule": dict(Counter(f.rule for f in verdict.findings)),
        "new": [{"file": f.file, "line": f.line, "rule": f.rule, "allowed": allowed,
                 "message": f.message}
                for _file, _rule, allowed, group in verdict.new for f in group],
        "stale": [{"file": file, "rule": rule, "baseline": n, "found": found}
                  for file, rule, n, found in verdict.stale],
    }


def main(argv: Iterable[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--root", type=Path, default=REPO, help="the tree to check (default: this one)")
    ap.add_argument("--deviations", type=Path, default=DEVIATIONS)
    ap.add_argument("--baseline", type=Path, default=BASELINE)
    ap.add_argument("--build-dir", type=Path, default=None,
                    help="cppcheck's cache (default ROOT/build/misra)")
    ap.add_argument("--cppcheck", default="cppcheck")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--update-baseline", action="store_true",
                    help="write today's findings beyond the deviations as the baseline")
    ap.add_argument("--json", type=Path, default=None, help="also write the verdict as JSON")
    ap.add_argument("--list", action="store_true", help="print every finding")
    args = ap.parse_args(list(argv) if argv is not None else None)
    root = args.root.resolve()
    try:
        if shutil.which(args.cppcheck) is None:
            raise GateError(f"{args.cppcheck} not found: install cppcheck with its misra addon "
                            "(Debian 12: apt-get install cppcheck, version 2.10)")
        deviations = load_deviations(args.deviations)
        baseline = load_baseline(args.baseline)
        version = cppcheck_version(args.cppcheck)
        output = run_cppcheck(root, args.cppcheck, args.build_dir or root / "build" / "misra",
                              max(1, args.jobs), version)
        findings, other = parse_output(output, root)
        if other:
            raise GateError("cppcheck printed what is not a finding (the addon failed?):\n"
                            + "\n".join(other[:20]))
    except GateError as exc:
        print(f"MISRA gate: cannot check: {exc}", file=sys.stderr)
        return 2
    line_text = source_lines(root)
    verdict = evaluate(findings, deviations, baseline, line_text)
    print(f"MISRA C:2012 gate: {version}, misra addon, {len(SOURCES)} source directories under "
          f"{root}")
    if args.update_baseline:
        args.baseline.write_text(format_baseline(verdict.pending))
        print(f"wrote {args.baseline}: {sum(verdict.pending.values())} findings in "
              f"{len(verdict.pending)} file:rule entries")
        verdict = evaluate(findings, deviations, load_baseline(args.baseline), line_text)
    print(report(verdict, deviations, line_text, args.list))
    if args.json is not None:
        args.json.write_text(json.dumps(verdict_json(verdict, version), indent=2) + "\n")
    return 0 if verdict.passed else 1


if __name__ == "__main__":
    sys.exit(main())
