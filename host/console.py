r"""hdcon: the tuning console of the hybrid drive.

    hdcon --interface loopback                      # the built-in bench: no CAN needed
    hdcon --interface socketcan --channel vcan0     # the firmware process, or a board
    hdcon --interface pcan --channel PCAN_USBBUS1   # any adapter python-can supports
    hdcon ... list sliding                          # one-shot: any shell command, then exit
    hdcon ... set rho1 80 \; save                   # several, on one connection

Without a command it is an interactive shell with history (~/.hdcon_history) and tab
completion of commands, parameter names, trace signals and files. `help` lists the commands,
`help <command>` explains one."""
from __future__ import annotations

import argparse
import cmd
import math
import os
import shlex
import sys
import threading
import time
from pathlib import Path
from typing import Any, NoReturn, TextIO

from .python_can_mf4 import import_can

import_can()   # first: python-can without asammdf until an MF4 log is opened (one-shot speed)
import can  # noqa: E402

from .connection import (LOOPBACK, Connection, ConnectionProblem, interfaces, open_connection,
                         python_can_config)
from .drive_client import DriveClient, DriveError, ParamRefused
from protocol.parameter_table import load_trace_signals
from .parameters import (ParamSpec, ParamValueError, UnknownParameter, all_params, by_name,
                         did_you_mean, format_value, names, parse_number, parse_value,
                         range_text)
from .recorder import LogRecorder, check_log_path
from .trace_capture import output_kind, parse_setup, parse_trigger, write_capture

HISTORY = Path.home() / ".hdcon_history"
DEFAULT_STORE = Path(os.environ.get("XDG_STATE_HOME", Path.home() / ".local" / "state")) \
    / "hdcon" / "loopback-store.bin"
HIDE, SHOW = "\x1b[?25l", "\x1b[?25h"
# A state command waits this many DRIVE_STATUS reports (task cycles of the drive: 0.2 s of
# drive time at Ts = 10 ms) for the new state, and gives up on a drive silent this long.
STATE_REPORTS = 20
STATUS_SILENCE_S = 10.0
LOOPBACK_ANSWER_S = 3.0
BITRATE = 1_000_000      # bit/s, the DBC's
DEFAULTS = "<defaults>"  # in Console.unsaved_names: `defaults` restored them all


class UsageError(ValueError):
    pass


# What the drive's store_state means for the person at the console; for the states that latch
# FAULT STORE at boot also what to do while the drive refuses to arm.
STORE_TEXT = {
    "defaults": "defaults (the store is erased, or `defaults` was restored)",
    "loaded": "loaded from the store",
    "saved": "saved in the store",
    "no_store": "from the drive's configuration (it has no store: `save` is refused)",
    "rejected": "REJECTED: the stored set (store #{seq}) does not fit this firmware's table or "
                "could not be read, so the defaults run",
    "corrupt": "CORRUPT: no stored copy is valid (a flash error, or a save cut short), so the "
               "saved tuning is lost and the defaults run",
    "recovered": "RECOVERED: one stored copy is damaged; the drive runs the other, store #{seq}, "
                 "which may be older than your last save (`list changed` shows it)",
}
STORE_TODO = {
    "rejected": "`clear` to run the defaults, or set what you need and `save`",
    "corrupt": "`clear` to run the defaults, or set the tuning again (`load FILE` of a `dump`) "
               "and `save`",
    "recovered": "`clear` to run it, or set what is missing and `save`",
}


def _args(line: str) -> list[str]:
    try:
        return shlex.split(line)
    except ValueError as e:
        raise UsageError(f"cannot read the arguments: {e}") from None


def _seconds(text: str) -> float:
    v = parse_number(text)
    if v is None:
        raise UsageError(f"{text!r} is not a number of seconds")
    if not 0 < v < math.inf:
        raise UsageError("the duration must be a finite number of seconds > 0")
    return v


class Console(cmd.Cmd):
    intro = ""
    prompt = "hdcon> "

    def __init__(self, conn: Connection, scenario: Path, *, stdout: TextIO | None = None,
                 stderr: TextIO | None = None, loaded: Any = None,
                 json_output: bool = False) -> None:
        """scenario: the task file (`run`'s default); loaded: it already read, if the caller has.
        stdout: default sys.stdout as it is now (not as it was at import: a redirect holds);
        stderr: where the banner, notes and errors go (default: stdout, as in one terminal);
        json_output: get, list, status and `run result` print JSON on stdout."""
        stdout = stdout if stdout is not None else sys.stdout
        super().__init__(stdout=stdout)
        self.err = stderr if stderr is not None else stdout
        self.json_output = json_output
        self.conn = conn
        # the loopback drive is a thread of this process: its answers cannot be lost, only
        # late on a busy machine, so they are waited for longer than on a bus
        self.client = DriveClient(conn.bus, timeout=LOOPBACK_ANSWER_S) if conn.bench is not None \
            else DriveClient(conn.bus)
        self.scenario_path = scenario
        self._recorder: tuple[LogRecorder, Any] | None = None
        self._task: tuple[threading.Thread, threading.Event] | None = None
        self._task_runner: Any = None
        self._task_result: Any = None
        self._task_record: Path | None = None
        self._task_reported = True     # the background task's end was announced
        self.failed = False
        self.unsaved = False           # a parameter changed since the last save
        self.unsaved_names: set[str] = set()   # which (for the warning at `quit`)
        self._quit_warned = False
        from hil.scenario import load_scenario
        self.scenario = loaded if loaded is not None else load_scenario(scenario)
        self.geometry = _geometry(self.scenario)   # what turns joint frames into F.n and v.t

    # ------------------------------------------------------------ plumbing
    def say(self, text: str = "") -> None:
        self.stdout.write(text + "\n")
        self.stdout.flush()

    def note(self, text: str = "") -> None:
        """What is not the data a command asked for (banner, notes, errors): on stderr, so a
        script's stdout holds only the answers."""
        self.err.write(text + "\n")
        self.err.flush()

    def emit_json(self, value: object) -> None:
        """One JSON document on one line of stdout (numpy numbers as plain numbers)."""
        import json
        self.say(json.dumps(_finite(value), default=_json_default, allow_nan=False))

    def onecmd(self, line: str) -> bool:
        from hil.scenario import ScenarioError
        from .bus_log import BusLogError
        try:
            return bool(super().onecmd(line))
        except (DriveError, UsageError, ParamValueError, UnknownParameter, OSError,
                ValueError, BusLogError, ScenarioError) as e:
            self.failed = True
            self.note(f"error: {e}")
        except KeyboardInterrupt:
            self.note("^C")
        except Exception as e:  # noqa: BLE001 - a bug must not end a session (a task may run)
            self.failed = True
            self.note(f"error: {type(e).__name__}: {e} (unexpected: please report it with the "
                      "command you typed)")
        return False

    def emptyline(self) -> bool:
        return False

    def postcmd(self, stop: bool, line: str) -> bool:
        """Say when a background task has ended, at the next prompt (not in mid typing)."""
        if self._task is not None and not self._task[0].is_alive() and not self._task_reported:
            self._task_reported = True
            result = self._task_result
            why = str(result) if isinstance(result, Exception) else result.stop_reason
            self.say(f"[run] the background task ended: {why}; `run result` for its figures")
        return stop

    def commands(self) -> list[str]:
        """The console's commands, sorted (Ctrl-D's EOF is no command to type)."""
        return sorted({n[3:] for n in self.get_names() if n.startswith("do_") and n != "do_EOF"})

    def default(self, line: str) -> bool:
        self.failed = True
        word = line.split()[0]
        close = did_you_mean(word, self.commands(), 3)
        hint = f"did you mean {' or '.join(close)}? " if close else ""
        self.note(f"unknown command {word!r}: {hint}`help` lists the commands")
        return False

    def connect(self) -> bool:
        """Greet the drive: its table, state and store. False if it does not answer."""
        try:
            tid = self.client.check_table()
        except DriveError as e:
            self.note(f"connected to {self.conn.description}, but: {e}")
            return False
        try:
            st = self.client.wait_status(3.0)
        except DriveError:
            self.note("the drive answers but sends no DRIVE_STATUS: is a cycle master (the "
                      "plant or the bench) on the bus?")
            st = {"fault_bits": 0}
        origin, seq, advice = self._store_state(int(st["fault_bits"]))
        self.note(f"connected: {self.conn.description}; drive {self.client.state() or '?'}, "
                  f"parameter table 0x{tid:04X}, parameters: {origin}"
                  + (f" (store #{seq})" if seq else ""))
        if advice:
            self.note(f"  parameters {advice}")
        if int(st["fault_bits"]):
            self.note(f"  latched faults: {', '.join(self._faults(int(st['fault_bits'])))}")
            self._explain_faults(int(st["fault_bits"]), self.note)
        return True

    def _store_state(self, fault_bits: int) -> tuple[str, int, str]:
        """store_state, store_sequence, and for a store that lost or may have lost the saved
        set what it means, and while FAULT STORE is latched what to do ('' otherwise)."""
        from protocol.parameter_table import load_faults
        origin = format_value(by_name("store_state"), self.client.read(by_name("store_state")))
        seq = int(self.client.read(by_name("store_sequence")))
        if origin not in STORE_TODO:
            return origin, seq, ""
        text = STORE_TEXT[origin].format(seq=seq)
        store = next((f.mask for f in load_faults() if f.name == "STORE"), 0)
        if fault_bits & store:
            text += f"; the drive will not arm until you answer it: {STORE_TODO[origin]}"
        return origin, seq, text

    def _faults(self, bits: int) -> list[str]:
        from .bus_log import fault_names
        return list(fault_names(bits)) or ["none"]

    def _explain_faults(self, bits: int, say: Any = None) -> None:
        """What each latched fault means and what to check before `clear` (protocol/faults.toml)."""
        from protocol.parameter_table import load_faults
        for fault in load_faults():
            if bits & fault.mask:
                (say or self.say)(f"  {fault.name}: {fault.meaning}; check {fault.check}")

    def _complete_names(self, text: str, choices: list[str]) -> list[str]:
        return [c for c in choices if c.startswith(text)]

    # ------------------------------------------------------------ drive state
    def do_status(self, line: str) -> None:
        """status: the drive's state, latched faults, error counters and loop timing."""
        st = self.client.wait_status(1.5)
        if self.json_output:
            from .bus_log import fault_names
            origin, seq, advice = self._store_state(int(st["fault_bits"]))
            self.emit_json({
                "state": self.client.state(), "faults": list(fault_names(int(st["fault_bits"]))),
                "parameters": origin, "store_sequence": seq,
                "e2e_errors": int(st["e2e_errors"]), "deadline_misses": int(st["deadline_misses"]),
                "joint_tick_time_us": round(float(st["joint_tick_time"]), 1),   # 0.1 us LSB
                "host_e2e_rejects": self.client.host_e2e_rejects})
            return
        self.say(f"state {self.client.state()}  faults {', '.join(self._faults(int(st['fault_bits'])))}")
        self._explain_faults(int(st["fault_bits"]))
        origin, seq, advice = self._store_state(int(st["fault_bits"]))
        self.say(f"parameters {advice or STORE_TEXT.get(origin, origin)}"
                 + (f" (store #{seq})" if seq and not advice else ""))
        self.say(f"drive E2E errors {int(st['e2e_errors'])}  deadline misses "
                 f"{int(st['deadline_misses'])}  longest joint tick {st['joint_tick_time']:.1f} us  "
                 f"host E2E rejects {self.client.host_e2e_rejects}")

    def _command(self, name: str, wanted: tuple[str, ...], hint: str) -> None:
        self.client.command(name)
        try:
            self.say(f"drive {self._await_state(wanted)}")
        except DriveError as e:
            raise DriveError(f"{e}: {hint}") from None

    def _await_state(self, wanted: tuple[str, ...], reports: int = STATE_REPORTS) -> str:
        """The drive's state once it is one of `wanted`, counted in its own DRIVE_STATUS
        reports (one a task cycle): a slow or busy bench takes longer, it is not a refusal.
        Wall-clock time only tells a drive that stopped reporting (DriveNotAnswering)."""
        for _ in range(reports):
            state = self.client.state()
            if state in wanted:
                return state
            self.client.wait_status(STATUS_SILENCE_S)
        state = self.client.state()
        if state in wanted:
            return state
        raise DriveError(f"the drive stayed {state} for {reports} status reports (wanted "
                         f"{' or '.join(wanted)})")

    def do_arm(self, line: str) -> None:
        """arm: IDLE -> ARMED. The drive arms only with fresh joint and force measurements."""
        if self.client.state() in ("FAULT", "ESTOP"):
            hint = "a latched fault or emergency stop: `status` says why, `clear` clears it"
        else:
            hint = ("the drive arms only from IDLE with fresh measurement streams: is the "
                    "plant (bench) sending? `status` shows the faults")
        self._command("ARM", ("ARMED",), hint)

    def do_disarm(self, line: str) -> None:
        """disarm: ARMED or RUNNING -> IDLE (zero torque)."""
        self._command("DISARM", ("IDLE", "FAULT", "ESTOP"), "")

    def do_start(self, line: str) -> None:
        """start: ARMED -> RUNNING at the next task cycle (needs a set-point stream; `run` does it all)."""
        self._command("START", ("RUNNING",), "START needs ARMED and a fresh TASK_SETPOINT")

    def do_estop(self, line: str) -> None:
        """estop: emergency stop, from any state; latched until `clear`."""
        self.client.estop("HOST_SOFTWARE")
        try:
            self.say(f"emergency stop sent; drive {self.client.wait_state('ESTOP', 2.0)}")
        except DriveError as e:
            raise DriveError(f"EMERGENCY_STOP sent, but NO drive confirmed it ({e}): do not "
                             "rely on it, use the hardware stop") from None

    def do_clear(self, line: str) -> None:
        """clear: clear a latched fault or emergency stop (-> IDLE)."""
        self._command("CLEAR_FAULT", ("IDLE",), "only FAULT and ESTOP clear")

    # ------------------------------------------------------------ parameters
    def do_list(self, line: str) -> None:
        """list [GROUP | TEXT | live | locked | changed]: parameters with value, unit, range
        and whether they may change while running (live) or only when idle (locked); a * marks
        a value that is not the table's default. `help NAME` explains one."""
        args = _args(line)
        if len(args) > 1:
            raise UsageError("list [GROUP | TEXT | live | locked | changed]")
        pattern = args[0].lower() if args else ""
        writable = [p for p in all_params() if not p.read_only]
        if pattern == "live":
            rows = [p for p in writable if p.live]
        elif pattern == "locked":
            rows = [p for p in writable if not p.live]
        elif pattern == "changed":
            rows = writable          # filtered by value below
        else:
            rows = [p for p in all_params() if pattern in p.group or pattern in p.name]
        if not rows:
            raise UsageError(f"no parameter matches {pattern!r}; groups: "
                             f"{', '.join(sorted({p.group for p in all_params()}))}; or "
                             "live, locked, changed")
        values = self.client.read_many(rows)     # all read before printing
        if pattern == "changed":
            rows = [p for p in rows if values[p] != p.default]
            if not rows and not self.json_output:
                self.say("every parameter has its default value")
                return
        if self.json_output:
            self.emit_json([{**_json_value(p, values[p]), "name": p.name,
                             "range": range_text(p), "default": _json_value(p, p.default)["value"],
                             "access": "ro" if p.read_only else ("live" if p.live else "locked"),
                             "group": p.group} for p in rows])
            return
        self.say(f"{'name':<28} {'value':>12}  {'range':<26} {'':6} group")
        for p in rows:
            v = format_value(p, values[p])
            mark = "*" if not p.read_only and values[p] != p.default else " "
            flag = "ro" if p.read_only else ("live" if p.live else "locked")
            self.say(f"{p.name:<28} {v:>12}{mark} {range_text(p):<26} {flag:6} {p.group}")

    def complete_list(self, text: str, *_: Any) -> list[str]:
        return self._complete_names(text, sorted({p.group for p in all_params()})
                                    + ["live", "locked", "changed"])

    def do_help(self, arg: str) -> None:
        """help [COMMAND | PARAMETER]: what a command does, or what a parameter means."""
        name = arg.strip()
        if not name:
            width = max(len(c) for c in self.commands())
            self.say("commands (`help COMMAND` for one, `help PARAMETER` for a parameter):")
            for c in self.commands():
                if c != "exit":                        # quit's other name
                    self.say(f"  {c:<{width}}  {_summary(getattr(self, 'do_' + c).__doc__)}")
            return
        if name and not hasattr(self, f"do_{name}"):
            try:
                p = by_name(name)
            except UnknownParameter:
                close = did_you_mean(name, self.commands() + names(), 3)
                hint = f" (did you mean {' or '.join(close)}?)" if close else ""
                self.failed = True
                self.note(f"no command or parameter is called {name!r}{hint}: `help` lists "
                          "the commands, `list` the parameters")
                return
            else:
                flag = "read-only" if p.read_only else (
                    "live: may change while running" if p.live else
                    "locked: changes only while IDLE, FAULT or ESTOP")
                default = "" if p.read_only else f", default {format_value(p, p.default)}"
                self.say(f"{p.name}: {p.description}")
                self.say(f"  {range_text(p)}{default}; {flag}; group {p.group}, id {p.id}")
                return
        super().do_help(arg)

    def complete_help(self, text: str, *_: Any) -> list[str]:
        commands = [n[3:] for n in self.get_names() if n.startswith("do_") and n != "do_EOF"]
        return self._complete_names(text, sorted(set(commands)) + names())

    def print_topics(self, header: str, cmds: Any, cmdlen: int, maxcol: int) -> None:
        cmds = [c for c in cmds if c != "EOF"]     # Ctrl-D leaves; not a command to list
        if cmds:
            super().print_topics(header, cmds, cmdlen, maxcol)

    def do_get(self, line: str) -> None:
        """get NAME...: read parameters from the drive."""
        args = _args(line)
        if not args:
            raise UsageError("get NAME...: which parameter? (`list` shows them)")
        specs = [by_name(name) for name in args]       # every name checked before a read
        if self.json_output:
            values = self.client.read_many(specs)
            self.emit_json({p.name: _json_value(p, values[p]) for p in specs})
            return
        for p in specs:
            unit = f" {p.unit}" if p.unit and p.type == "f32" else ""
            self.say(f"{p.name} = {format_value(p, self.client.read(p))}{unit}")

    def complete_get(self, text: str, *_: Any) -> list[str]:
        return self._complete_names(text, names())

    def do_set(self, line: str) -> None:
        """set NAME VALUE [UNIT]: write a parameter (checked here and on the drive). A value may
        carry a unit (`set ts 10ms`, `set tau_max1 50 N m`): it is converted to the parameter's,
        one of another kind is refused. Locked parameters only change while the drive is IDLE,
        FAULT or ESTOP; `save` makes changes survive a reset."""
        args = _args(line)
        if len(args) < 2:
            raise UsageError("set NAME VALUE [UNIT]   (e.g. set ts 10ms, set rho1 80 N m)")
        p = by_name(args[0])
        value = parse_value(p, " ".join(args[1:]))
        self._check_bus_rates({p: value})
        now = self.client.write(p, value)
        self._changed(p.name)
        unit = f" {p.unit}" if p.unit and p.type == "f32" else ""
        self.say(f"{p.name} = {format_value(p, now)}{unit}")

    def _check_bus_rates(self, new: dict[ParamSpec, float]) -> None:
        """Refuse (RateRefused, before anything is written) new values of ts or joint_ratio
        whose frames the bus cannot carry. A locked rate the drive would refuse for its state
        anyway (ARMED, RUNNING) is left to the drive, which says why."""
        from .bus_rate import check_rates
        rates = {p.name: v for p, v in new.items() if p.name in ("ts", "joint_ratio")}
        if not rates:
            return
        if self.client.state() in ("ARMED", "RUNNING"):
            return
        for name in ("ts", "joint_ratio"):
            if name not in rates:
                rates[name] = self.client.read(by_name(name))
        check_rates(rates["ts"], int(rates["joint_ratio"]))

    def _changed(self, *names: str) -> None:
        """Parameters written since the last save (what `quit` warns about)."""
        self.unsaved = True
        self.unsaved_names.update(names)
        self._quit_warned = False

    def complete_set(self, text: str, line: str, *_: Any) -> list[str]:
        words = line.split()
        if len(words) <= 1 or (len(words) == 2 and not line.endswith(" ")):
            return self._complete_names(text, [p.name for p in all_params() if not p.read_only])
        try:
            p = by_name(words[1])
        except UnknownParameter:
            return []
        choices = [c for c, _ in p.choices] if p.type == "enum" else (
            ["true", "false"] if p.type == "bool" else [])
        return self._complete_names(text, choices)

    def do_save(self, line: str) -> None:
        """save: store the drive's parameters in its flash (two copies; survives a power cut)."""
        self.say(f"saved: store #{self.client.save()}")
        self.unsaved = False
        self.unsaved_names.clear()

    def do_defaults(self, line: str) -> None:
        """defaults: the table's defaults (not saved until `save`)."""
        self.client.restore_defaults()
        self._changed(DEFAULTS)
        self.say("defaults restored (not saved: `save` to keep them)")

    def do_dump(self, line: str) -> None:
        """dump FILE: the drive's writable parameters into a TOML file (value, range, live or
        locked, group), to keep, diff or `load` into another drive."""
        from .parameter_file import write_dump
        args = _args(line)
        if len(args) != 1:
            raise UsageError("dump FILE   (e.g. dump tuned.toml)")
        values = self.client.read_many(p for p in all_params() if not p.read_only)
        write_dump(Path(args[0]), values, self.conn.description)
        changed = sum(1 for p, v in values.items() if v != p.default)
        self.say(f"dumped {len(values)} parameters ({changed} not at their default) -> {args[0]}")

    def do_load(self, line: str) -> None:
        """load FILE: write a `dump` file's parameters to the drive, all or none. The whole
        file is checked first (nothing is written if one entry is bad); locked parameters need
        IDLE. If the drive refuses an entry (after the others, in case it only needed them),
        what was written is put back, last first, and nothing of the file stays applied."""
        from .parameter_file import read_dump
        args = _args(line)
        if len(args) != 1:
            raise UsageError("load FILE   (a file written by `dump`)")
        pairs, warnings = read_dump(Path(args[0]))
        for w in warnings:
            self.say(f"note: {w}")
        have = self.client.read_many(p for p, _ in pairs)
        todo = [(p, v) for p, v in pairs if have[p] != v]
        locked = [p.name for p, _ in todo if not p.live]
        state = self.client.state()
        if locked and state not in ("IDLE", "FAULT", "ESTOP"):
            raise UsageError(f"the drive is {state}: {', '.join(locked)} are locked; "
                             "`disarm` (or `run stop`) first; nothing was written")
        self._check_bus_rates(dict(todo))
        unsaved_before = self.unsaved
        written, refused = self._write_all(todo)
        if refused:      # raises: what the drive refused, and what was put back
            self._roll_back(written, have, refused, unsaved_before)
        for p, v in written:
            self.say(f"  {p.name}: {format_value(p, have[p])} -> {format_value(p, v)}")
        if written:
            self.unsaved_names.update(p.name for p, _ in written)
        self.say(f"loaded {len(todo)} changed of {len(pairs)} parameters"
                 + (" (not saved: `save` to keep them)" if todo else ""))

    def _write_all(self, todo: list[tuple[ParamSpec, float]]
                   ) -> tuple[list[tuple[ParamSpec, float]], dict[ParamSpec, ParamRefused]]:
        """Write each entry; one the drive refuses is tried again after the others (ts may
        need joint_ratio's new value first) until a round writes nothing more. Returns what
        was written, in order, and the refusals left."""
        written: list[tuple[ParamSpec, float]] = []
        pending = list(todo)
        refused: dict[ParamSpec, ParamRefused] = {}
        while pending:
            refused = {}
            for p, v in pending:
                try:
                    self.client.write(p, v)
                except ParamRefused as e:
                    refused[p] = e
                    continue
                except DriveError as e:      # no answer: the write may have been taken
                    self.unsaved = True
                    return written + [(p, v)], {p: ParamRefused("NO_ANSWER", f"{p.name}: {e}")}
                except KeyboardInterrupt:    # Ctrl-C: all or none holds for it too
                    self.unsaved = True
                    return written + [(p, v)], {p: ParamRefused("INTERRUPTED",
                                                                "the load was interrupted")}
                written.append((p, v))
                self.unsaved = True
            if len(refused) == len(pending):
                break
            pending = [(p, v) for p, v in pending if p in refused]
        return written, refused

    def _roll_back(self, written: list[tuple[ParamSpec, float]], have: dict[ParamSpec, float],
                   refused: dict[ParamSpec, ParamRefused], unsaved_before: bool) -> NoReturn:
        """Put back, last written first, what a refused load wrote (each step returns to a set
        the drive had accepted), then raise the refusal; names what could not be put back."""
        why = "; ".join(str(e) for e in refused.values())
        stuck = []
        for p, _ in reversed(written):
            try:
                self.client.write(p, have[p])
            except DriveError as e:
                stuck.append(f"{p.name} ({e})")
        if stuck:
            self.unsaved = True
            raise DriveError(f"load stopped: {why}; rolling back failed, these "
                             f"may hold the file's value: {', '.join(stuck)}; `get` them, and "
                             "do not `save` until they are right")
        if written:
            self.say(f"rolled back {len(written)} written parameter(s): "
                     + ", ".join(p.name for p, _ in reversed(written)))
        self.unsaved = unsaved_before     # the drive holds exactly what it held before
        raise DriveError(f"load stopped: {why}; nothing of the file was applied, the "
                         "drive has its values from before")

    # ------------------------------------------------------------ live views
    def _tracker(self) -> Any:
        from .monitor_view import TelemetryTracker
        tracker = TelemetryTracker(**self.geometry)

        def feed(msg: can.Message, rx: object) -> None:
            from protocol.codec import FrameRejected, Received
            if isinstance(rx, Received):
                tracker.feed(rx)
            elif isinstance(rx, FrameRejected):
                tracker.reject(rx)
        return tracker, feed

    def _live(self, seconds: float | None, render: Any) -> None:
        tracker, feed = self._tracker()
        self.client.decode_all = True       # the tip velocity comes from the joint frames
        self.client.add_listener(feed)
        drawn = 0
        end = None if seconds is None else time.monotonic() + seconds
        # a terminal gets the view redrawn in place 10 times a second; a pipe or a log gets a
        # plain snapshot every second, no escape codes (for scripts: `hdcon monitor 10 > log`)
        tty = bool(getattr(self.stdout, "isatty", lambda: False)())
        if tty:
            self.stdout.write(HIDE)
        try:
            while end is None or time.monotonic() < end:
                lines = render(tracker)
                if tty:
                    if drawn:
                        self.stdout.write(f"\x1b[{drawn}F")
                    self.stdout.write("".join(f"\x1b[2K{ln}\n" for ln in lines))
                else:
                    self.stdout.write("".join(f"{ln}\n" for ln in lines) + "\n")
                self.stdout.flush()
                drawn = len(lines)
                time.sleep(0.1 if tty else 1.0)
        except KeyboardInterrupt:
            pass
        finally:
            if tty:
                self.stdout.write(SHOW)
            self.stdout.flush()
            self.client.remove_listener(feed)
            self.client.decode_all = False

    def do_monitor(self, line: str) -> None:
        """monitor [SECONDS]: live telemetry (state, cycle, F and v against the set-points,
        torques, error counts), redrawn 10 times a second; Ctrl-C ends it."""
        from .monitor_view import render_monitor
        args = _args(line)
        self._live(_seconds(args[0]) if args else None,
                   lambda tr: render_monitor(tr.snapshot()))

    def do_plot(self, line: str) -> None:
        """plot [force|velocity|torque] [SECONDS]: a live strip chart in the terminal over the
        last 200 task samples (time axis in s, 0 = now; the set-point dotted; y axis in the
        signal's unit, never narrower than a few times its settling band); Ctrl-C ends it."""
        from .live_charts import CHARTS, render_chart
        args = _args(line)
        what = args[0] if args and not args[0][0].isdigit() else "force"
        rest = args[1:] if args and not args[0][0].isdigit() else args
        if what not in CHARTS:
            raise UsageError(f"plot {'|'.join(CHARTS)} [SECONDS]")
        seconds = _seconds(rest[0]) if rest else None
        period = self._rates()[1]
        surface = self.geometry["surface"] is not None
        self._live(seconds, lambda tr: render_chart(what, tr.history, surface=surface,
                                                    period_s=period))

    def complete_plot(self, text: str, *_: Any) -> list[str]:
        return self._complete_names(text, ["force", "velocity", "torque"])

    # ------------------------------------------------------------ recording
    def do_record(self, line: str) -> None:
        """record FILE [SECONDS] | record stop: log the bus to FILE, in the background or for
        SECONDS (Ctrl-C ends it early), in a format python-can writes and `plotlog` reads back:
        .blf, .asc, .log, .csv, .trc, .mf4 (MDF4, opens in the asammdf GUI), .db. The folder
        must exist."""
        args = _args(line)
        if not args:
            raise UsageError("record FILE [SECONDS] | record stop")
        if args[0] == "stop":
            self._stop_recording()
            return
        if self._recorder is not None:
            raise UsageError(f"already recording to {self._recorder[0].path}: `record stop` first")
        seconds = _seconds(args[1]) if len(args) > 1 else None
        recorder = LogRecorder(Path(args[0]))

        def write(msg: can.Message, rx: object) -> None:
            recorder.write(msg)
        self._recorder = (recorder, write)
        self.client.add_listener(write)
        if seconds is None:
            self.say(f"recording to {recorder.path} (`record stop` ends it)")
            return
        from .progress_line import ProgressLine
        line = ProgressLine(self.stdout)     # a terminal only: a pipe gets the result alone
        started = time.monotonic()
        try:
            while (elapsed := time.monotonic() - started) < seconds:
                line.show(f"  recording {recorder.path.name}: {elapsed:.1f} of {seconds:g} s, "
                          f"{recorder.frames:,} frames")
                time.sleep(min(0.1, seconds - elapsed))
        except KeyboardInterrupt:
            line.clear()
            self._stop_recording(f"recording interrupted (Ctrl-C) after "
                                 f"{time.monotonic() - started:.1f} of {seconds:g} s: ")
            return
        line.clear()
        self._stop_recording()

    def _stop_recording(self, why: str = "") -> None:
        if self._recorder is None:
            raise UsageError("not recording")
        recorder, write = self._recorder
        self.client.remove_listener(write)
        self._recorder = None
        size = recorder.stop()
        self.say(f"{why}recorded {recorder.path} ({recorder.frames} frames, {size} bytes)")

    def complete_record(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    def _rates(self) -> tuple[float, float]:
        """The drive's joint and task periods [s] (its ts and joint_ratio); the task file's
        when the drive does not answer."""
        try:     # ts is a float32 on the drive: 0.01 reads 0.009999999776
            ts = float(f"{self.client.read(by_name('ts')):.7g}")
            ratio = self.client.read(by_name("joint_ratio"))
        except DriveError:
            c = self.scenario.controller
            return c.joint_period, c.ts
        return ts / ratio, ts

    def _read_run(self, path: str) -> Any:
        """A recorded log on the drive's clock, cut to its run (the drive's RUNNING stretch,
        t = 0 where it started, whole task periods); the whole log when the drive never ran."""
        from .bus_log import read_bus_log
        joint, task = self._rates()
        return read_bus_log(path, joint_period_s=joint).task_run(task)

    def _say_time_base(self, log: Any) -> None:
        what = f"the run: {log.time_origin}" if log.task_time else "the whole log (the drive " \
            "never ran in it)"
        self.say(f"times: {log.time_base}; {what}")

    def do_plotlog(self, line: str) -> None:
        """plotlog LOG [PNG]: summarise a recorded log and plot it (force, velocity, torques,
        state) to PNG (default: LOG with .png). Times count the drive's cycles (SYNC's number x
        its joint period, whatever the machine's speed was), 0 = drive RUNNING; the figures
        are those of the run: the drive's RUNNING stretch, in whole task periods."""
        from .run_plots import plot_run
        from .run_summary import render_summary, summarize
        args = _args(line)
        if not args:
            raise UsageError("plotlog LOG [PNG]")
        log = self._read_run(args[0])
        self._say_time_base(log)
        self.say(render_summary(summarize(log, **self.geometry)))
        png = Path(args[1]) if len(args) > 1 else Path(args[0]).with_suffix(".png")
        self.say(f"plot: {plot_run(log, png, **self.geometry)}")

    def complete_plotlog(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    def do_compare(self, line: str) -> None:
        """compare LOG_A LOG_B [PNG]: two runs side by side, and overlaid in a PNG, each on
        its drive's clock from the cycle it started RUNNING (as `plotlog`)."""
        from .run_plots import plot_compare
        from .run_summary import compare, summarize
        args = _args(line)
        if len(args) < 2:
            raise UsageError("compare LOG_A LOG_B [PNG]")
        a, b = self._read_run(args[0]), self._read_run(args[1])
        self._say_time_base(a)
        labels = (Path(args[0]).stem, Path(args[1]).stem)
        self.say(compare(summarize(a, **self.geometry),
                         summarize(b, **self.geometry), labels=labels))
        png = Path(args[2]) if len(args) > 2 else Path(args[0]).with_name(
            f"compare_{labels[0]}_{labels[1]}.png")
        self.say(f"plot: {plot_compare(a, b, png, labels=labels, **self.geometry)}")

    def complete_compare(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    def do_export(self, line: str) -> None:
        """export LOG OUT: the run in a recorded log, decoded, for other tools: OUT.csv (a
        row per joint cycle, `name [unit]` header), OUT.mf4 (decoded signals for the asammdf
        GUI) or OUT.mcap (JSON topics for Foxglove or PlotJuggler). Names and units are
        protocol/signals.toml's, times the drive's clock, 0 = drive RUNNING (as `plotlog`)."""
        from .run_export import write_export
        args = _args(line)
        if len(args) != 2:
            raise UsageError("export LOG OUT.csv|OUT.mf4|OUT.mcap")
        log = self._read_run(args[0])
        self._say_time_base(log)
        what = write_export(log, Path(args[1]), **self.geometry)
        self.say(f"exported {what} -> {args[1]}")

    def complete_export(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    # ------------------------------------------------------------ tasks
    def do_run(self, line: str) -> None:
        """run [TASKFILE] [--record LOG] [--gains] [--background] | run stop | run result
        Configure the drive for the task (a scenario TOML; default: the console's): its rates,
        geometry, model and B0, and with --gains its gains too (else they stay as tuned); arm,
        start, stream its set-points, disarm; then a summary of the run. With --background
        the prompt comes back at once: tune, `monitor`, `trace` while it runs."""
        from .task_runner import TaskRunner
        args = _args(line)
        if args[:1] == ["stop"]:
            if self._task is None or not self._task[0].is_alive():
                raise UsageError("no task is running")
            self._task[1].set()
            self._task[0].join(5.0)
            self._task_reported = True
            self.say(f"task stopped; drive {self.client.state() or '?'}")
            return
        if args[:1] == ["result"]:
            if self._task is not None and self._task[0].is_alive():
                t, duration = self._task_runner._t, self._task_runner.scenario.task.duration
                if self.json_output:
                    self.emit_json({"running": True, "t_s": t, "duration_s": duration})
                    return
                self.say(f"task running: t = {t:.2f} s of {duration:g} s")
            elif self._task_result is None:
                raise UsageError("no task has run yet: `run [TASKFILE]`")
            else:
                self._task_reported = True
                self._report(self._task_result, self._task_runner)
            return
        unknown = [a for a in args if a.startswith("--")
                   and a not in ("--record", "--gains", "--background")]
        if unknown:
            raise UsageError(f"run does not take {', '.join(unknown)}: "
                             "run [TASKFILE] [--background] [--record LOG] [--gains]")
        if self._task is not None and self._task[0].is_alive():
            raise UsageError("a task is running: `run stop` first")
        record = None
        if "--record" in args:
            i = args.index("--record")
            if i + 1 >= len(args):
                raise UsageError("--record needs a file")
            record = check_log_path(Path(args[i + 1]))
            del args[i:i + 2]
        gains = "--gains" in args
        background = "--background" in args
        args = [a for a in args if a not in ("--gains", "--background")]
        path = Path(args[0]) if args else self.scenario_path
        runner = TaskRunner(self.client, path)
        info = self.note if self.json_output else self.say    # JSON mode: stdout is the result
        for name, old, new in runner.configure(gains=gains):
            info(f"  {name}: {old} -> {new}")
        duration = runner.scenario.task.duration
        stop = threading.Event()
        self._task_runner, self._task_record = runner, record
        if background:
            def work() -> None:
                try:
                    self._task_result = runner.run(stop=stop)
                except DriveError as e:
                    self._task_result = e
                finally:
                    runner.started.set()      # whatever happened, the prompt comes back
            thread = threading.Thread(target=work, name="task", daemon=True)
            self._task = (thread, stop)
            self._task_result, self._task_reported = None, False
            thread.start()
            # the prompt comes back once the drive is RUNNING (or the start failed), so what
            # is typed next meets the task running, however slow the machine
            runner.started.wait()
            if not runner.ran:
                thread.join()
                self._task_reported = True
                self.failed = True
                self.say(f"task failed: {self._task_result}")
                return
            info(f"running {path.name} ({duration:g} s) in the background: "
                 "`run result`, `run stop`")
            return
        info(f"running {path.name} ({duration:g} s) ...")

        tty = bool(getattr(self.stdout, "isatty", lambda: False)())

        def progress(frac: float, _: object) -> None:
            if tty:                      # a pipe or a log gets no carriage-return counter
                self.stdout.write(f"\r  t = {frac * duration:5.2f} s")
                self.stdout.flush()
        result = runner.run(progress, stop=stop)
        self._task_result = result
        if result.interrupted:
            self.say(f"\n  run interrupted (Ctrl-C) at t = {runner._t:.2f} s: drive "
                     f"{self.client.state() or '?'}"
                     + "".join(f"; {spec.name} back to {format_value(spec, value)}"
                               for spec, value in runner.restored))
        self._report(result, runner)

    def _report(self, result: Any, runner: Any) -> None:
        from .bus_log import decode_messages
        from .run_summary import render_summary, summarize
        if isinstance(result, Exception):
            self.failed = True
            if self.json_output:
                self.emit_json({"running": False, "completed": False, "error": str(result)})
            self.note(f"task failed: {result}")
            return
        if self.json_output:
            self._report_json(result, runner)
            return
        self.say(f"\r  {result.stop_reason} in {result.wall_s:.1f} s wall clock")
        if self._task_record is not None:
            recorder = LogRecorder(self._task_record)
            for msg in result.messages:
                recorder.write(msg)
            recorder.stop()
            self.say(f"  frames recorded in {self._task_record}")
        c = runner.scenario.controller
        log = decode_messages(result.messages, source=str(runner.path),
                              joint_period_s=c.joint_period).task_run(c.ts)
        self._say_time_base(log)
        self.say(render_summary(summarize(log, **_geometry(runner.scenario))))
        if not result.completed:
            self.failed = True

    def _report_json(self, result: Any, runner: Any) -> None:
        """`run result` as one JSON document: how the run ended and its summary (the figures
        `run result` prints, in the units their names carry)."""
        import dataclasses
        from .bus_log import decode_messages
        from .run_summary import summarize
        if self._task_record is not None:
            recorder = LogRecorder(self._task_record)
            for msg in result.messages:
                recorder.write(msg)
            recorder.stop()
        c = runner.scenario.controller
        log = decode_messages(result.messages, source=str(runner.path),
                              joint_period_s=c.joint_period).task_run(c.ts)
        summary = dataclasses.asdict(summarize(log, **_geometry(runner.scenario)))
        self.emit_json({"running": False, "completed": bool(result.completed),
                        "stop_reason": result.stop_reason, "wall_s": result.wall_s,
                        "record": str(self._task_record) if self._task_record else None,
                        "summary": summary})
        if not result.completed:
            self.failed = True

    def complete_run(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    def complete_dump(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    complete_load = complete_dump

    # ------------------------------------------------------------ trace
    def do_trace(self, line: str) -> None:
        """trace signals | trace setup SIG [SIG..] [--decimation N]
        | trace arm [immediate | rising SIG LEVEL | falling SIG LEVEL | step SIG SIZE | fault]
          [--pre PERCENT]
        | trace status | trace get [FILE.png|FILE.csv] | trace abort
        The drive records up to 4 signals at the joint rate into its 4096-value buffer."""
        args = _args(line)
        sub = args[0] if args else "status"
        rest = args[1:]
        if sub == "signals":
            for s in load_trace_signals():
                self.say(f"{s.name:<18} {s.unit:<8} {s.description}")
        elif sub == "setup":
            setup = parse_setup(rest)
            self.client.trace_configure(list(setup.signals), setup.decimation)
            per = 4096 // len(setup.signals)
            self.say(f"trace: {', '.join(setup.signals)}, every {setup.decimation} joint "
                     f"tick(s): {per} samples, "
                     f"{per * setup.decimation * self.scenario.controller.joint_period:.3f} s")
        elif sub == "arm":
            trig = parse_trigger(rest)
            self.client.trace_arm(trig.mode, trig.source, trig.level, trig.pretrigger_pct)
            self._trace_trigger = trig          # for the title and marker of `trace get`
            self.say(f"trace armed: {trig.mode.lower()}"
                     + (f" on {trig.source} {trig.level:g}" if trig.source else ""))
        elif sub == "status":
            st = self.client.trace_status()
            self.say(f"trace {st['state']}: {st['recorded']} samples x {st['channels']} "
                     f"channel(s), trigger at sample {st['trigger_sample']}")
        elif sub == "abort":
            self.client.trace_abort()
            self.say("trace aborted")
        elif sub == "get":
            path = Path(rest[0] if rest else "trace.png")
            output_kind(path)                       # a wrong suffix fails before the download
            from .progress_line import ProgressLine
            line = ProgressLine(self.stdout)
            try:
                cap = self.client.trace_download(
                    self.scenario.controller.joint_period,
                    progress=lambda done: line.show(f"  trace get: {done * 100:3.0f} % "
                                                    "downloaded", force=done >= 1.0))
            finally:
                line.clear()
            write_capture(cap, path, trigger=getattr(self, "_trace_trigger", None))
            self.say(f"trace: {cap.values.shape[0]} samples of {', '.join(cap.signals)} -> {path}")
        else:
            raise UsageError("trace signals|setup|arm|status|get|abort")

    def complete_trace(self, text: str, line: str, *_: Any) -> list[str]:
        words = line.split()
        if len(words) <= 1 or (len(words) == 2 and not line.endswith(" ")):
            return self._complete_names(text, ["signals", "setup", "arm", "status", "get", "abort"])
        if words[1] == "arm" and (len(words) == 2 or (len(words) == 3 and not line.endswith(" "))):
            return self._complete_names(text, ["immediate", "rising", "falling", "step", "fault"])
        return self._complete_names(text, [s.name for s in load_trace_signals()])

    # ------------------------------------------------------------ flash (host/console_flash.py)
    def do_flash(self, line: str) -> None:
        """flash IMAGE [--no-confirm-wait] [--confirm-timeout S] [--service-key PEM]: update the
        drive's firmware over CAN with a signed image (`make image`, `make native-images`); the
        drive must not be ARMED or RUNNING. Its bootloader takes the image into the slot that is
        not running, checks signature and hash, installs it and reboots into it; the new image
        confirms itself after 1000 taken SYNCs (waited for unless --no-confirm-wait), else the
        next reset rolls back. A refusal leaves the running image as it was. The unlock key is
        $HDC_SERVICE_KEY, else the development key (tools/keys/dev, NOT FOR PRODUCTION)."""
        from .console_flash import do_flash     # here: its UDS and crypto imports cost one-shots
        do_flash(self, line)

    def complete_flash(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    # ------------------------------------------------------------ leaving
    def do_quit(self, line: str) -> bool:
        """quit: leave the console (the drive keeps its state). With parameter changes not
        saved, the first `quit` says so and stays; a second one leaves without saving."""
        if not self.unsaved or self._quit_warned:
            return True
        self._quit_warned = True
        names = sorted(self.unsaved_names - {DEFAULTS})
        changed = ", ".join((["the defaults restored"] if DEFAULTS in self.unsaved_names else [])
                            + ([", ".join(names) + " changed"] if names else [])) \
            or "parameters changed"
        kept = ("the loopback bench's drive ends with this console, so they are lost"
                if self.conn.bench is not None else
                "the drive keeps them only until it is reset or powered off")
        self.note(f"not saved: {changed} since the last save; {kept}. `save` keeps "
                  "them; `quit` again leaves without saving")
        return False

    do_exit = do_quit

    def do_EOF(self, line: str) -> bool:
        self.note()
        return self.do_quit(line)

    def close(self) -> None:
        if self._task is not None and self._task[0].is_alive():
            self._task[1].set()
            self._task[0].join(5.0)
        if self._recorder is not None:
            self._stop_recording()
        self.client.close()


def _summary(doc: str | None, width: int = 66) -> str:
    """A command's one line for `help`: the first sentence of what its docstring says after
    the usage ("get NAME...: read parameters from the drive." -> "read parameters from the
    drive"), cut to `width` characters."""
    lines = (doc or "").strip().splitlines()
    if not lines:
        return ""
    usage, colon, what = lines[0].partition(": ")
    # a usage of several lines (trace, run) goes on with lines that start with | or [
    rest = [ln for ln in lines[1:] if not ln.strip().startswith(("|", "["))]
    text = " ".join([what] + lines[1:]) if colon else " ".join(rest) or lines[0]
    text = " ".join(text.split())
    end = text.find(". ")
    text = text[:end] if end >= 0 else text.rstrip(".")
    return text if len(text) <= width else text[:width - 3].rstrip(" ,;(") + "..."


def _json_value(p: ParamSpec, v: float) -> dict[str, Any]:
    """A parameter value for JSON: a number in the table's unit, an enum's name, a bool."""
    if p.type == "enum":
        value: Any = p.choice_name(v) or v
    elif p.type == "bool":
        value = bool(v)
    elif p.is_integer:
        value = int(v)
    else:
        value = float(v)
    return {"value": value, "unit": p.unit}


def _finite(x: Any) -> Any:
    """NaN and infinities (a figure a run did not have) as null: JSON has no NaN."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if hasattr(x, "item"):
        return _finite(x.item())
    return x


def _json_default(x: Any) -> Any:
    """numpy scalars and tuples of them, for json.dumps."""
    if hasattr(x, "item"):
        return x.item()
    raise TypeError(f"{type(x).__name__} is not JSON")


def _geometry(scenario: Any) -> dict[str, Any]:
    """The task's surface and link lengths, for the views that derive F.n and v.t (the
    summaries, plots and the monitor), so another arm's task file is read with its own arm."""
    from .run_summary import Arm
    return {"surface": scenario.surface, "arm": Arm(scenario.arm.l1, scenario.arm.l2)}


def _files(text: str) -> list[str]:
    base = Path(text).parent if text else Path(".")
    try:
        entries = sorted(base.iterdir()) if base.is_dir() else []
    except OSError:
        return []
    out = []
    for p in entries:
        s = str(p) if text and str(base) != "." or text.startswith("./") else p.name
        if s.startswith(text):
            out.append(s + ("/" if p.is_dir() else ""))
    return out


def _readline(console: Console) -> None:
    try:
        import readline
    except ImportError:
        return
    try:
        readline.read_history_file(HISTORY)
    except OSError:
        pass
    readline.set_history_length(1000)
    readline.set_completer_delims(" \t\n")
    import atexit
    atexit.register(lambda: _save_history(readline))


def _save_history(readline: Any) -> None:
    try:
        readline.write_history_file(HISTORY)
    except OSError:
        pass


def version_text() -> str:
    """hdcon's version, the parameter table it speaks and the DBC's VERSION (read as text:
    `--version` opens no bus and loads no database)."""
    from importlib import metadata
    from protocol.dbc import DBC_PATH
    from protocol.parameter_table import table_id
    try:
        version = metadata.version("hybrid-drive")
    except metadata.PackageNotFoundError:
        version = "(not installed)"
    dbc = next((ln.split('"')[1] for ln in DBC_PATH.read_text().splitlines()
                if ln.startswith("VERSION ")), "?")
    return f"hdcon {version} (parameter table 0x{table_id():04X}, protocol {dbc})"


def parser() -> argparse.ArgumentParser:
    from hil.scenario import DEFAULT_SCENARIO
    p = argparse.ArgumentParser(prog="hdcon", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="commands: " + ", ".join(
                                    n[3:] for n in dir(Console) if n.startswith("do_")
                                    and n != "do_EOF"))
    p.add_argument("--interface", "-i", default=None,
                   help=f"python-can interface, or {LOOPBACK!r}: {', '.join(interfaces())}; "
                   "default: python-can's configuration (CAN_INTERFACE, ~/.canrc), else "
                   f"{LOOPBACK}")
    p.add_argument("--channel", "-c", default=None, help="channel, e.g. vcan0, can0, PCAN_USBBUS1")
    p.add_argument("--bitrate", type=int, default=None,
                   help=f"for adapters (default: python-can's configuration, else {BITRATE})")
    p.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO,
                   help="task file: the loopback bench's arm and surface, `run`'s default")
    p.add_argument("--store", type=Path, default=DEFAULT_STORE,
                   help=f"loopback: the drive's parameter store file (default {DEFAULT_STORE})")
    p.add_argument("--speed", type=float, default=1.0, help="loopback: at most this x real time")
    p.add_argument("--boot-flash", type=Path, default=None, metavar="FLASH_FILE",
                   help="loopback: run the drive as a board does, under its bootloader: "
                        "hdc-boot on this flash file (created with build/native/drive.hdcimg "
                        "in slot A if missing), so that `flash IMAGE` updates it")
    p.add_argument("--json", action="store_true",
                   help="get, list, status and `run result` print one JSON document each")
    p.add_argument("--version", action="version", version=version_text(),
                   help="the console's version, parameter table and protocol, then exit")
    p.add_argument("command", nargs=argparse.REMAINDER, help="a console command to run and exit")
    return p


def _choose_bus(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """Fill in args.interface, .channel and .bitrate where the command line left them out:
    from python-can's configuration (as can.Bus() takes it), else the loopback bench and 1
    Mbit/s. Returns the configuration's other can.Bus arguments and where it came from ('' when
    it was not used)."""
    extra: dict[str, Any] = {}
    source = ""
    if args.interface is None:
        args.interface = LOOPBACK
        configured = python_can_config()
        if configured is not None:
            config, source = configured
            args.interface = str(config.pop("interface"))
            channel = config.pop("channel", None)
            bitrate = config.pop("bitrate", None)
            args.channel = args.channel if args.channel is not None else channel
            args.bitrate = args.bitrate if args.bitrate is not None else bitrate
            extra = config
    args.bitrate = int(args.bitrate) if args.bitrate is not None else BITRATE
    return extra, source


def main(argv: list[str] | None = None) -> int:
    from hil.bench.firmware_config import BenchConfigError
    from hil.bench.in_process_drive import FirmwareError
    from hil.scenario import ScenarioError, load_scenario
    args = parser().parse_args(argv)
    named = args.interface is not None
    try:
        extra, source = _choose_bus(args)
    except ConnectionProblem as e:
        print(f"hdcon: {e}", file=sys.stderr)
        return 2
    if args.interface == LOOPBACK and args.channel is not None:
        # tuning a simulation while believing it is vcan0 is the worst mistake to allow
        if named:
            print(f"hdcon: the loopback bench has no channel: it is the drive and arm in this "
                  f"process, not a bus; drop --channel {args.channel}, or name the bus's "
                  f"interface (e.g. --interface socketcan --channel {args.channel})",
                  file=sys.stderr)
        else:
            print(f"hdcon: --channel {args.channel} needs --interface (e.g. --interface "
                  f"socketcan --channel {args.channel}), or python-can's configuration "
                  "(CAN_INTERFACE, ~/.canrc); without either hdcon starts the loopback bench",
                  file=sys.stderr)
        return 2
    if not args.speed > 0:
        print("hdcon: --speed must be > 0 (1 = real time)", file=sys.stderr)
        return 2
    if args.boot_flash is not None and args.interface != LOOPBACK:
        print(f"hdcon: --boot-flash is the loopback bench's (hdc-boot on a flash file here); "
              f"on {args.interface} the drive's own flash is flashed: drop --boot-flash",
              file=sys.stderr)
        return 2
    if args.interface == "socketcan" and args.channel is None:
        args.channel = "vcan0"
    try:
        scenario = load_scenario(args.scenario)   # a bad task file fails before a bus is opened
    except ScenarioError as e:       # what is wrong, and the file's name
        print(f"hdcon: --scenario: {e}", file=sys.stderr)
        return 2
    try:
        conn = open_connection(args.interface, args.channel, bitrate=args.bitrate,
                               scenario=args.scenario, store=args.store, speed=args.speed,
                               boot_flash=args.boot_flash, extra=extra)
    except ConnectionProblem as e:
        print(f"hdcon: {e}", file=sys.stderr)
        return 2
    except (BenchConfigError, FirmwareError) as e:    # the loopback drive refuses the task
        print(f"hdcon: --scenario {args.scenario}: the loopback bench's drive refuses it: {e}",
              file=sys.stderr)
        return 2
    if source:
        conn.description += f" (python-can's configuration: {source})"
    console = Console(conn, args.scenario, loaded=scenario, stderr=sys.stderr,
                      json_output=args.json)
    try:
        ok = console.connect()
        if args.command:
            if not ok and args.command[:1] != ["flash"]:   # flash also serves a drive stuck in its bootloader
                return 2
            # `hdcon set rho1 80 ';' save`: several commands on one connection (the loopback
            # bench's drive lives as long as the console, so a set without save is lost)
            words: list[str] = []
            for word in args.command + [";"]:
                if word != ";":
                    words.append(word)
                elif words:
                    console.onecmd(shlex.join(words))
                    words = []
                    if console.failed:
                        break
            if console.unsaved and args.interface == LOOPBACK:
                console.note("note: not saved, so gone with this process: chain `\\; save`")
            return 1 if console.failed else 0
        script = not sys.stdin.isatty()
        if script:
            # commands piped in (`hdcon < tune.txt`): no prompt in the output, every command
            # run, and the exit code says whether any of them failed, as `sh` scripts are
            # checked in CI
            console.prompt = ""
        else:
            _readline(console)
            console.note("type `help` for the commands, Tab completes, `quit` leaves")
        while True:
            try:
                console.cmdloop()
                break
            except KeyboardInterrupt:
                console.note("^C")
        return 1 if script and console.failed else 0
    finally:
        console.close()
        conn.close()


if __name__ == "__main__":
    sys.exit(main())
