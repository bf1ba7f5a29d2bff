"""The console's parameter commands against the loopback drive (the real firmware in-process):
`load` takes effect whole or not at all, and bad values are refusals that name what is taken,
never "unexpected" errors; `hdcon --scenario` refuses a bad task file before opening a bus."""
from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import pytest

from host.connection import LOOPBACK, open_connection
from host.console import Console, main
from host.drive_client import DriveNotAnswering
from host.parameters import by_name
from hil.scenario import DEFAULT_SCENARIO

WATCHED = ("ts", "joint_ratio", "task_delay_ticks", "rho1", "rho2")


class Session:
    def __init__(self, console: Console, out: io.StringIO) -> None:
        self.console, self.out = console, out

    def type(self, line: str) -> str:
        """What the console answers to one line."""
        start = len(self.out.getvalue())
        self.console.failed = False
        self.console.onecmd(line)
        return self.out.getvalue()[start:]

    def values(self) -> dict[str, float]:
        return {n: self.console.client.read(by_name(n)) for n in WATCHED}


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Session]:
    store = tmp_path_factory.mktemp("store") / "store.bin"
    conn = open_connection(LOOPBACK, None, scenario=DEFAULT_SCENARIO, store=store)
    out = io.StringIO()
    console = Console(conn, DEFAULT_SCENARIO, stdout=out)
    console.client.timeout = 5.0          # a busy machine answers late, not never
    try:
        console.client.wait_status(30.0)
        yield Session(console, out)
    finally:
        console.close()
        conn.close()


@pytest.fixture
def drive(session: Session) -> Session:
    """The session with the drive at its defaults and nothing unsaved."""
    assert "defaults restored" in session.type("defaults")
    session.console.unsaved = False
    assert session.console.client.wait_state("IDLE", 10.0) == "IDLE"
    return session


def _defaults() -> dict[str, float]:
    return {n: by_name(n).default for n in WATCHED}


def test_a_load_the_drive_refuses_leaves_nothing_applied(drive: Session, tmp_path: Path) -> None:
    """ts and rho1 are fine (ts = 20 ms: a 500 Hz joint cycle, within the bus budget), but
    task_delay_ticks = 20 > joint_ratio only the drive's
    validation of the whole configuration refuses: ts and rho1 are written back, last first."""
    path = tmp_path / "tuned.toml"
    path.write_text("[parameters]\nts = 0.02\ntask_delay_ticks = 20\nrho1 = 80\n")
    said = drive.type(f"load {path}")
    assert drive.console.failed
    assert "rolled back 2 written parameter(s): rho1, ts" in said, said
    assert "task_delay_ticks = 20 makes the configuration invalid" in said, said
    assert "nothing of the file was applied" in said
    assert drive.values() == _defaults()
    assert not drive.console.unsaved          # the drive holds what it held before


def test_a_load_writes_an_entry_after_the_one_it_needs(drive: Session, tmp_path: Path) -> None:
    """joint_ratio = 5 is refused while task_delay_ticks is still 10; written after it, the
    file is valid as a whole and loads whole."""
    path = tmp_path / "fast.toml"
    path.write_text("[parameters]\njoint_ratio = 5\ntask_delay_ticks = 5\nrho2 = 90\n")
    said = drive.type(f"load {path}")
    assert not drive.console.failed, said
    assert "loaded 3 changed of 3 parameters (not saved" in said
    assert drive.values() == {**_defaults(), "joint_ratio": 5.0, "task_delay_ticks": 5.0,
                              "rho2": 90.0}
    assert drive.console.unsaved


def test_a_roll_back_that_fails_says_what_stays_and_marks_unsaved(
        drive: Session, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    client = drive.console.client
    real_write = client.write
    calls: list[str] = []

    def write(spec, value):       # the drive stops answering once the load is refused
        calls.append(spec.name)
        if calls.count("task_delay_ticks") >= 2 and spec.name != "task_delay_ticks":
            raise DriveNotAnswering("no PARAM_RESPONSE")
        return real_write(spec, value)
    monkeypatch.setattr(client, "write", write)
    path = tmp_path / "tuned.toml"
    path.write_text("[parameters]\nts = 0.02\ntask_delay_ticks = 20\nrho1 = 80\n")
    said = drive.type(f"load {path}")
    monkeypatch.undo()
    assert "rolling back failed, these may hold the file's value: rho1" in said, said
    assert "ts (" in said and drive.console.unsaved
    assert drive.values()["rho1"] == 80.0 and drive.values()["ts"] == pytest.approx(0.02)


@pytest.mark.parametrize("typed, says", [
    ("set rho1 1e39", "rho1 = 1e39 is out of range: 0 .. 500 N m"),
    ("set rho1 -1e400", "rho1 = -1e400 is out of range: 0 .. 500 N m"),
    ("set rho1 \uff18\uff10", "rho1 takes a number in 0 .. 500 N m"),      # full-width 80
    ("set rho1 8_0", "rho1 takes a number in 0 .. 500 N m"),
    ("set rho1 nan", "rho1 takes a number in 0 .. 500 N m"),
    ("monitor \uff11", "is not a number of seconds"),
])
def test_bad_values_are_refused_and_change_nothing(drive: Session, typed: str, says: str) -> None:
    said = drive.type(typed)
    assert said.startswith("error: ") and says in said and "unexpected" not in said, said
    assert drive.values() == _defaults()


@pytest.mark.parametrize("content, says", [
    (b"[parameters]\nrho1 = 1e300\n", "rho1 = 1e+300 is out of range: 0 .. 500 N m"),
    (b"[parameters]\nrho1 = 80\nRHO1 = 90\n", "rho1 is given twice ('rho1' and 'RHO1')"),
    (b"[parameters]\nrho1 = \"\xef\xbc\x98\xef\xbc\x90\"\n", "rho1 takes a number"),
    (b"# \xe9t\xe9\n[parameters]\nrho1 = 80\n", "not a text file (the byte at offset 2 is "
                                                "not UTF-8)"),
    (None, "is a directory: give the dump file in it"),
])
def test_a_bad_dump_is_refused_clearly_and_loads_nothing(drive: Session, tmp_path: Path,
                                                          content: bytes | None,
                                                          says: str) -> None:
    path = tmp_path / "dump.toml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    said = drive.type(f"load {path}")
    assert said.startswith("error: ") and says in said and "unexpected" not in said, said
    assert drive.values() == _defaults()


def test_hdcon_refuses_a_task_file_that_is_not_text(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "task.toml"
    bad.write_bytes(b'title = "\xff"\n')
    assert main(["--scenario", str(bad), "status"]) == 2
    err = capsys.readouterr().err
    assert "task.toml: not a text file" in err and "Traceback" not in err, err
