"""The trace command's arguments are checked on the host before anything goes on the bus: a
typo must never arm a trigger at a level nobody typed."""
from __future__ import annotations

from pathlib import Path

import pytest

from host.trace_capture import TraceUsage, output_kind, parse_setup, parse_trigger


def test_a_setup_takes_one_to_four_distinct_known_signals_and_a_decimation():
    s = parse_setup(["force_normal", "force_desired", "--decimation", "5"])
    assert s.signals == ("force_normal", "force_desired") and s.decimation == 5
    assert parse_setup(["sigma1"]).decimation == 1
    for bad, why in ((["force_normal", "--decimation", "abc"], "not a whole number"),
                     (["force_normal", "--decimation", "0"], "outside 1 .. 1000"),
                     (["force_normal", "--decimation"], "needs a number"),
                     (["force_normal", "force_normal"], "given twice"),
                     (["forc"], "no trace signal 'forc'"),
                     ([], "0 signals"),
                     (["sigma1", "sigma2", "tau1", "tau2", "force_normal"], "5 signals")):
        with pytest.raises(TraceUsage, match=why):
            parse_setup(bad)


def test_a_level_trigger_needs_its_signal_and_level():
    t = parse_trigger(["step", "force_desired", "5", "--pre", "20"])
    assert (t.mode, t.source, t.level, t.pretrigger_pct) == ("STEP", "force_desired", 5.0, 20)
    assert parse_trigger([]).mode == "IMMEDIATE"
    assert parse_trigger(["fault", "--pre", "50"]).pretrigger_pct == 50
    assert parse_trigger(["falling", "force_normal", "-3.5"]).level == -3.5
    for bad, why in ((["rising", "force_normal"], "needs SIG and LEVEL"),
                     (["step", "force_normal", "abc"], "SIZE 'abc' is not a number"),
                     (["step", "force_normal", "-1"], "> 0"),
                     (["rising", "force_normal", "nan"], "not a number"),
                     (["sideways"], "trigger 'sideways'"),
                     (["fault", "force_normal"], "takes no signal"),
                     (["immediate", "--pre", "20"], "no history"),
                     (["fault", "--pre", "150"], "outside 0 .. 99")):
        with pytest.raises(TraceUsage, match=why):
            parse_trigger(bad)


def test_the_output_format_is_checked_before_a_download():
    assert output_kind(Path("a.csv")) == "csv"
    assert output_kind(Path("a.PNG")) == "png"
    with pytest.raises(TraceUsage, match=r"\.csv or an image"):
        output_kind(Path("a.txt"))


@pytest.mark.parametrize("text", ["8_0", "\uff18\uff10", "\u0668\u0660", " 80", "80 ", "0x50",
                                  "1,5", "", "+", "e5", "inf", "nan", "infinity"])
def test_numbers_are_plain_ascii_decimals_as_set_reads_them(text: str) -> None:
    """`8_0`, full-width and Arabic-Indic digits, blanks and words are refused, for a trigger
    level and for a whole-number option alike: what is armed is what was typed."""
    with pytest.raises(TraceUsage, match="not a number"):
        parse_trigger(["rising", "force_normal", text])
    with pytest.raises(TraceUsage, match="not a whole number"):
        parse_trigger(["fault", "--pre", text])
    with pytest.raises(TraceUsage, match="not a whole number"):
        parse_setup(["force_normal", "--decimation", text])


def test_plain_decimals_in_every_form_set_takes_are_read():
    for text, value in (("80", 80.0), ("-3.5", -3.5), ("+2", 2.0), (".5", 0.5), ("5.", 5.0),
                        ("1e1", 10.0), ("2.5E-1", 0.25)):
        assert parse_trigger(["rising", "force_normal", text]).level == value
    assert parse_trigger(["fault", "--pre", "+20"]).pretrigger_pct == 20
    assert parse_setup(["force_normal", "--decimation", "007"]).decimation == 7
    with pytest.raises(TraceUsage, match="finite"):
        parse_trigger(["rising", "force_normal", "1e400"])      # a decimal too big for a float
