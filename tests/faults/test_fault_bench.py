"""The fault bench (hil.faults): a small `make faults`-like run acts on nothing and detects
every fault it injects, and the acted-on count is not vacuous -- a drive handed the faulty frames
resealed as fresh (the planted defect) is caught acting on them."""
from __future__ import annotations

import json

import pytest

from hil.faults import FaultCase, format_table, quick_cases, run_case, summarise
from hil.faults.__main__ import main


@pytest.fixture(scope="module")
def quick():
    return summarise([run_case(case) for case in quick_cases()])


def test_a_quick_run_acts_on_nothing_and_detects_every_fault(quick) -> None:
    t = quick.total
    print(format_table(quick))
    assert t.injected >= 1500
    assert t.acted_on == 0 and t.accepted == 0
    # every fault is accounted for: detected, a reorder's valid frame, or a loss at the very end
    assert t.by_e2e + t.by_value + t.by_supervision + t.valid + t.undecided == t.injected
    rows = {k.label: k for k in quick.rows}
    for label in ("drop", "late", "duplicate", "replay age 15", "replay age 16", "corrupt"):
        assert rows[label].injected > 50, label
    # the frames the 4-bit counter cannot tell from new ones are refused by the CRC's fold
    assert rows["replay age 16"].by_e2e + rows["replay age 16"].by_value \
        + rows["replay age 16"].by_supervision == rows["replay age 16"].injected
    assert rows["drop"].by_supervision == rows["drop"].injected - rows["drop"].undecided
    assert rows["reorder"].valid == rows["reorder"].injected
    assert rows["meas. delay 1"].delayed > 1000 and rows["meas. delay 1"].injected == 0


@pytest.mark.parametrize("kind, age, frame", [("replay", 16, "JOINT1_MEAS"),
                                              ("corrupt", 1, "FORCE_MEAS"),
                                              ("late", 1, "JOINT2_MEAS")])
def test_a_drive_that_takes_faulty_frames_is_caught(kind: str, age: int, frame: str) -> None:
    """The planted defect: the faulty frames reach the drive with their E2E header made good
    for the cycle they arrive in. The twin comparison must flag what the drive then does with
    them, and name the injection."""
    case = FaultCase(kind, 0.05, 0, age, frames=(frame,))
    planted = run_case(case, reseal=True)
    assert planted.acted_on > 0
    assert planted.acted[0]["latest_injection"]["kind"] == kind
    assert planted.acted[0]["latest_injection"]["frame"] == frame
    assert planted.accepted > 0
    honest = run_case(case)
    assert honest.acted_on == 0 and honest.accepted == 0 and honest.injected > 5


def test_the_table_and_json(quick, tmp_path) -> None:
    table = format_table(quick)
    assert table.count("\n|") == len(quick.rows) + 2   # the header's rule, the rows, the total
    assert "| **total** |" in table and "acted on" in table
    data = quick.as_dict()
    assert data["ok"] and data["total"]["acted_on"] == 0
    assert len(data["cases"]) == len(quick_cases())
    json.dumps(data)        # everything in it is plain data


def test_the_command_writes_its_outputs_and_fails_on_an_acted_on_frame(tmp_path, monkeypatch,
                                                                        capsys) -> None:
    import hil.faults.__main__ as cli
    monkeypatch.setattr(cli, "quick_cases",
                        lambda: [FaultCase("duplicate", 0.05, 0, frames=("JOINT1_MEAS",))])
    assert main(["--out", str(tmp_path), "--quick", "--jobs", "1"]) == 0
    assert json.loads((tmp_path / "faults.json").read_text())["total"]["injected"] > 0
    assert "| duplicate |" in capsys.readouterr().out
    real = cli.run_case
    monkeypatch.setattr(cli, "run_case", lambda case: real(case, reseal=True))
    monkeypatch.setattr(cli, "quick_cases",
                        lambda: [FaultCase("replay", 0.05, 0, 16, frames=("JOINT1_MEAS",))])
    assert main(["--out", str(tmp_path), "--quick", "--jobs", "1"]) == 1
