"""protocol/README.md says how long a stream may be silent with the parameter table's numbers:
every `name` = value it gives is the table's default (which tests/protocol/test_parameters.py
checks against the drive's own defaults), and every limit after which a stream is lost is
given (the writable supervision limits whose description names a *_LOST fault)."""
from __future__ import annotations

import re
from pathlib import Path

from protocol.parameter_table import load_parameters

README = Path(__file__).resolve().parents[2] / "protocol" / "README.md"
MENTION = re.compile(r"`([a-z][a-z0-9_]*)`\s+=\s+([0-9][0-9.]*)")
WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 8: "eight", 10: "ten"}


def _text() -> str:
    return " ".join(README.read_text().split())      # the README's lines wrap anywhere


def _defaults() -> dict[str, float]:
    return {p.name: p.default for p in load_parameters() if not p.read_only}


def test_every_parameter_value_in_the_readme_is_the_tables_default() -> None:
    defaults = _defaults()
    given = [(name, float(v)) for name, v in MENTION.findall(_text()) if name in defaults]
    assert given, "protocol/README.md gives no parameter value (`name` = value)"
    wrong = [f"{name} = {v:g} (the table's default is {defaults[name]:g})"
             for name, v in given if v != defaults[name]]
    assert not wrong, "protocol/README.md is stale: " + "; ".join(wrong)


def test_the_readme_gives_every_stream_time_out_with_its_fault() -> None:
    text = _text()
    given = dict(MENTION.findall(text))
    lost = [p for p in load_parameters() if p.group == "supervision" and not p.read_only
            and re.search(r"\b[A-Z]+_LOST\b", p.description)]
    assert {p.name for p in lost} >= {"meas_hold_max", "force_max_age", "setpoint_max_age"}
    for p in lost:
        assert p.name in given, f"protocol/README.md does not say `{p.name}` = {p.default:g}"
        fault = re.search(r"\b[A-Z]+_LOST\b", p.description).group(0)
        assert fault in text, f"protocol/README.md does not name {fault} ({p.name})"
    # the task periods it translates the joint cycles into, at the default joint_ratio
    defaults = _defaults()
    ratio = defaults["joint_ratio"]
    assert f"`joint_ratio` = {ratio:g}" in text
    for name in ("force_max_age", "setpoint_max_age"):
        periods = defaults[name] / ratio
        assert periods in WORDS, f"{name}: {periods:g} task periods has no word here"
        said = re.search(rf"`{name}` = [0-9]+ joint cycles \((\w+) task periods", text)
        assert said is not None and said.group(1) == WORDS[int(periods)], \
            f"protocol/README.md: {name} is {WORDS[int(periods)]} task periods"
