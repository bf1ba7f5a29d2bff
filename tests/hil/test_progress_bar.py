"""Progress of the long runs (issue 15: progress on `make robustness`): a bar redrawn in
place on a terminal, nothing of it in a pipe or a file, where stdout is the data."""
from __future__ import annotations

import io

import hil.experiments.robustness as robustness
from hil.experiments.progress import progress_bar


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_gets_one_line_redrawn_and_a_pipe_none_of_it():
    tty, pipe = Terminal(), io.StringIO()
    for stream in (tty, pipe):
        show = progress_bar("deadbeat", stream)
        for f in (0.0, 0.5, 1.0):
            show(f)
    out = tty.getvalue()
    assert out.count("\r\x1b[2K") == 3 and out.endswith("100.0 %\n")
    assert "[###############               ]  50.0 %" in out
    assert pipe.getvalue() == "  deadbeat done\n"          # a log still says what ran
    erased = Terminal()
    progress_bar("x", erased, keep=False)(1.0)
    assert erased.getvalue().endswith("\r\x1b[2K")         # nothing left on the line


def test_robustness_shows_progress_per_plant_on_stderr_and_keeps_stdout_for_the_table(
        monkeypatch):
    seen: list[str] = []

    def run(scenario, variant, progress=None):
        seen.append("run")
        for f in (0.25, 1.0):
            progress(f)
        return object()
    metrics = {"force": {"rms_error_N": 1.0, "step_overshoot_pct": 2.0, "settle_samples": 3},
               "velocity": {"rms_error_mps": 0.1, "step_overshoot_pct": 1.0,
                            "settle_samples": 2},
               "contact_lost_s": 0.0, "torque": {"peak_Nm": [250.0, 56.0]}}
    monkeypatch.setattr(robustness, "run_loopback", run)
    monkeypatch.setattr(robustness, "run_metrics", lambda rec: metrics)
    out, err = io.StringIO(), Terminal()
    assert robustness.main(out, err) == 0
    assert len(seen) == 4
    table = out.getvalue().splitlines()
    assert len(table) == 5 and table[0].startswith("plant") and "\r" not in out.getvalue()
    for label in ("nominal (1/4)", "masses +30 % (2/4)", "payload 2 kg (4/4)"):
        assert label in err.getvalue()
    # a non-terminal stderr (make robustness 2> log) gets nothing either
    quiet = io.StringIO()
    robustness.main(io.StringIO(), quiet)
    assert quiet.getvalue() == ""
