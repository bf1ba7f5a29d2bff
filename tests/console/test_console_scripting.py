"""The console as scripts and people at a shell use it (issue 15): one store per loopback
console (defect 8, typed into tmux), --version, --json answers, data on stdout and the
banner on stderr, a piped script's exit code, help and "did you mean", values with units."""
from __future__ import annotations

import json
import re
import subprocess
import tomllib
from pathlib import Path

from hil.scenario import DEFAULT_SCENARIO

from .tmux_console import HDCON, REPO, TmuxConsole

STEP = 60        # s: hang guards only (a loopback console starts in about a second)


def _hdcon(tmp_path: Path, *args: str, stdin: str | None = None
           ) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(HDCON), "--interface", "loopback",
                           "--store", str(tmp_path / "store.bin"), *args],
                          cwd=REPO, capture_output=True, text=True, timeout=4 * STEP,
                          input=stdin if stdin is not None else "",
                          env={"HOME": str(tmp_path), "PATH": "/usr/bin:/bin"})


def test_two_consoles_on_one_store_take_turns(tmp_path: Path) -> None:
    """Defect 8: the second loopback console on a store is refused, naming the process that
    holds it, while the first runs; once the first has saved and left, the next one starts
    on what it saved (saves never interleave)."""
    store = tmp_path / "store.bin"
    first = TmuxConsole(["--interface", "loopback", "--store", str(store)], tmp_path / "a")
    second = None
    try:
        first.wait_for(r"connected: .*drive IDLE", STEP)
        first.wait_for(r"^hdcon> $", STEP)
        second = TmuxConsole(["--interface", "loopback", "--store", str(store)], tmp_path / "b")
        text = second.wait_for(r"CONSOLE-EXITED \d+", STEP)
        assert re.search(rf"the parameter store {re.escape(str(store))} is in use by another "
                         r"hdcon \(pid \d+, since [0-9-]+ [0-9:]+\)", text), text
        assert "--store OTHER.bin" in text and "CONSOLE-EXITED 2" in text, text
        second.close()
        first.command("set rho1 77", r"rho1 = 77 N m", STEP)
        first.command("save", r"saved: store #1", STEP)
        first.send("quit")
        first.wait_for(r"CONSOLE-EXITED 0", STEP)
        second = TmuxConsole(["--interface", "loopback", "--store", str(store)], tmp_path / "b")
        second.wait_for(r"connected: .*parameters: loaded \(store #1\)", STEP)
        second.command("get rho1", r"rho1 = 77 N m", STEP)
    finally:
        first.close()
        if second is not None:
            second.close()


def test_version_and_json_answers_parse(tmp_path: Path) -> None:
    r = subprocess.run([str(HDCON), "--version"], capture_output=True, text=True, timeout=STEP)
    assert r.returncode == 0
    assert re.fullmatch(r"hdcon \S+ \(parameter table 0x[0-9A-F]{4}, protocol hdc_can \S+\)\n",
                        r.stdout), r.stdout
    r = _hdcon(tmp_path, "--json", "get", "rho1", "law", "curvature_compensation")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == {"rho1": {"value": 100.0, "unit": "N m"},
                                    "law": {"value": "deadbeat", "unit": ""},
                                    "curvature_compensation": {"value": False, "unit": ""}}
    r = _hdcon(tmp_path, "--json", "status")
    status = json.loads(r.stdout)
    assert status["state"] == "IDLE" and status["faults"] == [] and status["e2e_errors"] == 0
    r = _hdcon(tmp_path, "--json", "list", "sliding")
    rows = json.loads(r.stdout)
    rho1 = next(row for row in rows if row["name"] == "rho1")
    assert rho1 == {"value": 100.0, "unit": "N m", "name": "rho1", "range": "0 .. 500 N m",
                    "default": 100.0, "access": "live", "group": "sliding"}


def test_json_run_result_parses(tmp_path: Path) -> None:
    """`run` then `run result` in JSON: one document each, on stdout alone (the configured
    limits and the progress go to stderr); the summary's duration is the task's."""
    doc = tomllib.loads(DEFAULT_SCENARIO.read_text())
    doc["task"].update(duration=0.5, force_desired_steps=[[0.0, 10.0], [0.2, 20.0]],
                       velocity_desired_steps=[[0.0, 0.2]])
    task = tmp_path / "short.toml"
    task.write_text(_toml(doc))
    r = _hdcon(tmp_path, "--json", "run", str(task), ";", "run", "result")
    assert r.returncode == 0, r.stdout + r.stderr
    docs = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(docs) == 2 and docs[0] == docs[1], r.stdout
    result = docs[1]
    assert result["completed"] is True and result["running"] is False
    assert abs(result["summary"]["duration_s"] - 0.5) < 0.02, result["summary"]["duration_s"]
    assert [s["f_d_to"] for s in result["summary"]["segments"]][:2] == [10.0, 20.0]


def _toml(doc: dict) -> str:
    """A scenario document as TOML (tables of plain values, as the scenario files have)."""
    def value(v: object) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)
    out = [f"{k} = {value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for section, table in doc.items():
        if isinstance(table, dict):
            out += ["", f"[{section}]"] + [f"{k} = {value(v)}" for k, v in table.items()
                                           if not isinstance(v, dict)]
    return "\n".join(out) + "\n"


def test_stdout_is_data_and_the_banner_goes_to_stderr(tmp_path: Path) -> None:
    r = _hdcon(tmp_path, "get", "rho1")
    assert r.returncode == 0 and r.stdout == "rho1 = 100 N m\n", repr(r.stdout)
    assert "connected: loopback bench" in r.stderr
    r = _hdcon(tmp_path, "get", "rho9")
    assert r.returncode == 1 and r.stdout == "" and "no parameter 'rho9'" in r.stderr


def test_a_piped_script_runs_every_command_and_fails_if_one_did(tmp_path: Path) -> None:
    r = _hdcon(tmp_path, stdin="get rho1\nset rho1 9999\nget ts\n")
    assert r.returncode == 1, r.stdout + r.stderr
    assert r.stdout == "rho1 = 100 N m\nts = 0.01 s\n", repr(r.stdout)    # no prompts
    assert "error: rho1 = 9999 is out of range" in r.stderr
    r = _hdcon(tmp_path, stdin="get rho1\nget ts\n")
    assert r.returncode == 0 and r.stdout == "rho1 = 100 N m\nts = 0.01 s\n", r.stderr


def test_help_is_one_line_a_command_and_mistakes_get_a_suggestion(tmp_path: Path) -> None:
    script = "help\nhelp foo\nstaus\nget rhoo\nset law deadbaet\nset surface_side insde\n"
    r = _hdcon(tmp_path, stdin=script)
    lines = r.stdout.splitlines()
    assert lines[0].startswith("commands")
    listed = [ln.split()[0] for ln in lines[1:]]
    for command in ("arm", "get", "set", "status", "run", "trace", "record", "quit"):
        assert listed.count(command) == 1, (command, r.stdout)
    assert all(len(ln.split(None, 1)) == 2 for ln in lines[1:]), "each with what it does"
    err = r.stderr
    assert "no command or parameter is called 'foo': `help` lists the commands" in err, err
    assert "unknown command 'staus': did you mean status" in err, err
    assert "no parameter 'rhoo'; did you mean rho" in err, err
    assert "not 'deadbaet' (did you mean deadbeat?)" in err, err
    assert "not 'insde' (did you mean inside?)" in err, err
    assert r.returncode == 1


def test_values_take_units(tmp_path: Path) -> None:
    r = _hdcon(tmp_path, stdin="set ts 20ms\nset tau_max1 50 N m\nset tau_max2 60Nm\n"
                               "set joint1_position_min -90deg\nset ts 5 N\nset rho1 3 s\n")
    assert r.stdout.splitlines() == ["ts = 0.02 s", "tau_max1 = 50 N m", "tau_max2 = 60 N m",
                                     "joint1_position_min = -1.5708 rad"], r.stdout + r.stderr
    assert "error: ts: 'N' is a force; this takes s (a time)" in r.stderr, r.stderr
    assert "error: rho1: 's' is a time; this takes N m (a torque)" in r.stderr, r.stderr
