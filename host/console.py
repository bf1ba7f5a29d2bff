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

import can

from .connection import LOOPBACK, Connection, ConnectionProblem, interfaces, open_connection
from .drive_client import DriveClient, DriveError, ParamRefused
from protocol.parameter_table import load_trace_signals
from .parameters import (ParamSpec, ParamValueError, UnknownParameter, all_params, by_name,
                         format_value, names, parse_number, parse_value, range_text)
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

    def __init__(self, conn: Connection, scenario: Path, *, stdout: TextIO = sys.stdout,
                 loaded: Any = None) -> None:
        """scenario: the task file (`run`'s default); loaded: it already read, if the caller has."""
        super().__init__(stdout=stdout)
        self.conn = conn
        # the loopback drive is a thread of this process: its answers cannot be lost, only
        # late on a busy machine, so they are waited for longer than on a bus
        self.client = DriveClient(conn.bus, timeout=LOOPBACK_ANSWER_S) if conn.bench is not None \
            else DriveClient(conn.bus)
        self.scenario_path = scenario
        self._recorder: tuple[can.Listener, Path, Any] | None = None
        self._task: tuple[threading.Thread, threading.Event] | None = None
        self._task_runner: Any = None
        self._task_result: Any = None
        self._task_record: Path | None = None
        self._task_reported = True     # the background task's end was announced
        self.failed = False
        self.unsaved = False           # a parameter changed since the last save
        from hil.scenario import load_scenario
        self.scenario = loaded if loaded is not None else load_scenario(scenario)
        self.geometry = _geometry(self.scenario)   # what turns joint frames into F.n and v.t

    # ------------------------------------------------------------ plumbing
    def say(self, text: str = "") -> None:
        self.stdout.write(text + "\n")
        self.stdout.flush()

    def onecmd(self, line: str) -> bool:
        from hil.scenario import ScenarioError
        from .bus_log import BusLogError
        try:
            return bool(super().onecmd(line))
        except (DriveError, UsageError, ParamValueError, UnknownParameter, OSError,
                ValueError, BusLogError, ScenarioError) as e:
            self.failed = True
            self.say(f"error: {e}")
        except KeyboardInterrupt:
            self.say("^C")
        except Exception as e:  # noqa: BLE001 - a bug must not end a session (a task may run)
            self.failed = True
            self.say(f"error: {type(e).__name__}: {e} (unexpected: please report it with the "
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

    def default(self, line: str) -> bool:
        self.failed = True
        self.say(f"unknown command {line.split()[0]!r}: `help` lists the commands")
        return False

    def connect(self) -> bool:
        """Greet the drive: its table, state and store. False if it does not answer."""
        try:
            tid = self.client.check_table()
        except DriveError as e:
            self.say(f"connected to {self.conn.description}, but: {e}")
            return False
        try:
            st = self.client.wait_status(3.0)
        except DriveError:
            self.say("the drive answers but sends no DRIVE_STATUS: is a cycle master (the "
                     "plant or the bench) on the bus?")
            st = {"fault_bits": 0}
        origin, seq, advice = self._store_state(int(st["fault_bits"]))
        self.say(f"connected: {self.conn.description}; drive {self.client.state() or '?'}, "
                 f"parameter table 0x{tid:04X}, parameters: {origin}"
                 + (f" (store #{seq})" if seq else ""))
        if advice:
            self.say(f"  parameters {advice}")
        if int(st["fault_bits"]):
            self.say(f"  latched faults: {', '.join(self._faults(int(st['fault_bits'])))}")
            self._explain_faults(int(st["fault_bits"]))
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

    def _explain_faults(self, bits: int) -> None:
        """What each latched fault means and what to check before `clear` (protocol/faults.toml)."""
        from protocol.parameter_table import load_faults
        for fault in load_faults():
            if bits & fault.mask:
                self.say(f"  {fault.name}: {fault.meaning}; check {fault.check}")

    def _complete_names(self, text: str, choices: list[str]) -> list[str]:
        return [c for c in choices if c.startswith(text)]

    # ------------------------------------------------------------ drive state
    def do_status(self, line: str) -> None:
        """status: the drive's state, latched faults, error counters and loop timing."""
        st = self.client.wait_status(1.5)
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
            if not rows:
                self.say("every parameter has its default value")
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
        if name and not hasattr(self, f"do_{name}"):
            try:
                p = by_name(name)
            except UnknownParameter:
                pass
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
        for name in args:
            p = by_name(name)
            unit = f" {p.unit}" if p.unit and p.type == "f32" else ""
            self.say(f"{p.name} = {format_value(p, self.client.read(p))}{unit}")

    def complete_get(self, text: str, *_: Any) -> list[str]:
        return self._complete_names(text, names())

    def do_set(self, line: str) -> None:
        """set NAME VALUE: write a parameter (checked here and on the drive). Locked parameters
        only change while the drive is IDLE, FAULT or ESTOP; `save` makes changes survive a reset."""
        args = _args(line)
        if len(args) != 2:
            raise UsageError("set NAME VALUE")
        p = by_name(args[0])
        now = self.client.write(p, parse_value(p, args[1]))
        self.unsaved = True
        unit = f" {p.unit}" if p.unit and p.type == "f32" else ""
        self.say(f"{p.name} = {format_value(p, now)}{unit}")

    def complete_set(self, text: str, line: str, *_: Any) -> list[str]:
        words = line.split()
        if len(words) <= 1 or (len(words) == 2 and not line.endswith(" ")):
            return self._complete_names(text, [p.name for p in all_params() if not p.read_only])
        try:
            p = by_name(words[1])
        except UnknownParameter:
            return []
        choices = [c for c, _ in p.choices] if p.type == "enum" else (
            ["on", "off"] if p.type == "bool" else [])
        return self._complete_names(text, choices)

    def do_save(self, line: str) -> None:
        """save: store the drive's parameters in its flash (two copies; survives a power cut)."""
        self.say(f"saved: store #{self.client.save()}")
        self.unsaved = False

    def do_defaults(self, line: str) -> None:
        """defaults: the table's defaults (not saved until `save`)."""
        self.client.restore_defaults()
        self.unsaved = True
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
        unsaved_before = self.unsaved
        written, refused = self._write_all(todo)
        if refused:      # raises: what the drive refused, and what was put back
            self._roll_back(written, have, refused, unsaved_before)
        for p, v in written:
            self.say(f"  {p.name}: {format_value(p, have[p])} -> {format_value(p, v)}")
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
        """plot [force|velocity|torque] [SECONDS]: a live strip chart in the terminal (the last
        200 task samples; the set-point dotted); Ctrl-C ends it."""
        from .terminal_plot import plot
        args = _args(line)
        what = args[0] if args and not args[0][0].isdigit() else "force"
        rest = args[1:] if args and not args[0][0].isdigit() else args
        keys = {"force": ("force", "force_desired", "N"), "velocity": ("velocity",
                "velocity_desired", "m/s"), "torque": ("tau1", "tau2", "N m")}
        if what not in keys:
            raise UsageError("plot force|velocity|torque [SECONDS]")
        a, b, unit = keys[what]

        def render(tr: Any) -> list[str]:
            h = tr.history
            head = f"{what} [{unit}] (last {len(h[a])} task samples; Ctrl-C ends)"
            if what == "torque":      # one chart per joint: two braille traces look alike
                return ([head, "tau1"] + plot([list(h[a])], 70, 6)
                        + ["tau2"] + plot([list(h[b])], 70, 6))
            return [head] + plot([list(h[a])], 70, 12, reference=list(h[b]))
        self._live(_seconds(rest[0]) if rest else None, render)

    def complete_plot(self, text: str, *_: Any) -> list[str]:
        return self._complete_names(text, ["force", "velocity", "torque"])

    # ------------------------------------------------------------ recording
    def do_record(self, line: str) -> None:
        """record FILE [SECONDS] | record stop: log the bus to FILE in any python-can format
        (.blf, .asc, .log, .csv, .trc, ...), in the background or for SECONDS."""
        args = _args(line)
        if not args:
            raise UsageError("record FILE [SECONDS] | record stop")
        if args[0] == "stop":
            self._stop_recording()
            return
        if self._recorder is not None:
            raise UsageError(f"already recording to {self._recorder[1]}: `record stop` first")
        path = Path(args[0])
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            logger = can.Logger(str(path))
        except ValueError as e:
            from .bus_log import supported_suffixes
            raise UsageError(f"{e}; use one of {', '.join(supported_suffixes())}") from None
        lock = threading.Lock()

        def write(msg: can.Message, rx: object) -> None:
            with lock:
                logger.on_message_received(msg)
        self._recorder = (logger, path, write)
        self.client.add_listener(write)
        if len(args) > 1:
            time.sleep(_seconds(args[1]))
            self._stop_recording()
        else:
            self.say(f"recording to {path} (`record stop` ends it)")

    def _stop_recording(self) -> None:
        if self._recorder is None:
            raise UsageError("not recording")
        logger, path, write = self._recorder
        self.client.remove_listener(write)
        time.sleep(0.05)
        logger.stop()
        self._recorder = None
        self.say(f"recorded {path} ({path.stat().st_size} bytes)")

    def complete_record(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    def do_plotlog(self, line: str) -> None:
        """plotlog LOG [PNG]: summarise a recorded log and plot it (force, velocity, torques,
        state) to PNG (default: LOG with .png); times are task time (0 = drive RUNNING)."""
        from .bus_log import read_bus_log
        from .run_plots import plot_run
        from .run_summary import render_summary, summarize
        args = _args(line)
        if not args:
            raise UsageError("plotlog LOG [PNG]")
        log = read_bus_log(args[0]).aligned_to_running()     # times in task time
        self.say(render_summary(summarize(log, **self.geometry)))
        png = Path(args[1]) if len(args) > 1 else Path(args[0]).with_suffix(".png")
        self.say(f"plot: {plot_run(log, png, **self.geometry)}")

    def complete_plotlog(self, text: str, *_: Any) -> list[str]:
        return _files(text)

    def do_compare(self, line: str) -> None:
        """compare LOG_A LOG_B [PNG]: two runs side by side, and overlaid in a PNG."""
        from .bus_log import read_bus_log
        from .run_plots import plot_compare
        from .run_summary import compare, summarize
        args = _args(line)
        if len(args) < 2:
            raise UsageError("compare LOG_A LOG_B [PNG]")
        a = read_bus_log(args[0]).aligned_to_running()      # both in task time
        b = read_bus_log(args[1]).aligned_to_running()
        labels = (Path(args[0]).stem, Path(args[1]).stem)
        self.say(compare(summarize(a, **self.geometry),
                         summarize(b, **self.geometry), labels=labels))
        png = Path(args[2]) if len(args) > 2 else Path(args[0]).with_name(
            f"compare_{labels[0]}_{labels[1]}.png")
        self.say(f"plot: {plot_compare(a, b, png, labels=labels, **self.geometry)}")

    def complete_compare(self, text: str, *_: Any) -> list[str]:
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
                self.say(f"task running: t = {self._task_runner._t:.2f} s of "
                         f"{self._task_runner.scenario.task.duration:g} s")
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
            record = Path(args[i + 1])
            del args[i:i + 2]
        gains = "--gains" in args
        background = "--background" in args
        args = [a for a in args if a not in ("--gains", "--background")]
        path = Path(args[0]) if args else self.scenario_path
        runner = TaskRunner(self.client, path)
        for name, old, new in runner.configure(gains=gains):
            self.say(f"  {name}: {old} -> {new}")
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
            self.say(f"running {path.name} ({duration:g} s) in the background: "
                     "`run result`, `run stop`")
            return
        self.say(f"running {path.name} ({duration:g} s) ...")

        tty = bool(getattr(self.stdout, "isatty", lambda: False)())

        def progress(frac: float, _: object) -> None:
            if tty:                      # a pipe or a log gets no carriage-return counter
                self.stdout.write(f"\r  t = {frac * duration:5.2f} s")
                self.stdout.flush()
        try:
            result = runner.run(progress, stop=stop)
        except KeyboardInterrupt:
            stop.set()
            self.say(f"\n  run interrupted: the drive was disarmed; drive "
                     f"{self.client.state() or '?'}")
            return
        self._task_result = result
        self._report(result, runner)

    def _report(self, result: Any, runner: Any) -> None:
        from .bus_log import decode_messages
        from .run_summary import render_summary, summarize
        if isinstance(result, Exception):
            self.failed = True
            self.say(f"task failed: {result}")
            return
        self.say(f"\r  {result.stop_reason} in {result.wall_s:.1f} s wall clock")
        if self._task_record is not None:
            self._task_record.parent.mkdir(parents=True, exist_ok=True)
            with can.Logger(str(self._task_record)) as logger:
                for msg in result.messages:
                    logger.on_message_received(msg)
            self.say(f"  frames recorded in {self._task_record}")
        log = decode_messages(result.messages, source=str(runner.path))
        self.say(render_summary(summarize(log, **_geometry(runner.scenario))))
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
            cap = self.client.trace_download(self.scenario.controller.joint_period)
            write_capture(cap, path)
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

    # ------------------------------------------------------------ leaving
    def do_quit(self, line: str) -> bool:
        """quit: leave the console (the drive keeps its state)."""
        return True

    do_exit = do_quit

    def do_EOF(self, line: str) -> bool:
        self.say()
        return True

    def close(self) -> None:
        if self._task is not None and self._task[0].is_alive():
            self._task[1].set()
            self._task[0].join(5.0)
        if self._recorder is not None:
            self._stop_recording()
        self.client.close()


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


def parser() -> argparse.ArgumentParser:
    from hil.scenario import DEFAULT_SCENARIO
    p = argparse.ArgumentParser(prog="hdcon", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="commands: " + ", ".join(
                                    n[3:] for n in dir(Console) if n.startswith("do_")
                                    and n != "do_EOF"))
    p.add_argument("--interface", "-i", default=LOOPBACK,
                   help=f"python-can interface, or {LOOPBACK!r} (default): {', '.join(interfaces())}")
    p.add_argument("--channel", "-c", default=None, help="channel, e.g. vcan0, can0, PCAN_USBBUS1")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="for adapters (default 1 Mbit/s)")
    p.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO,
                   help="task file: the loopback bench's arm and surface, `run`'s default")
    p.add_argument("--store", type=Path, default=DEFAULT_STORE,
                   help=f"loopback: the drive's parameter store file (default {DEFAULT_STORE})")
    p.add_argument("--speed", type=float, default=1.0, help="loopback: at most this x real time")
    p.add_argument("command", nargs=argparse.REMAINDER, help="a console command to run and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    from hil.bench.firmware_config import BenchConfigError
    from hil.bench.in_process_drive import FirmwareError
    from hil.scenario import ScenarioError, load_scenario
    args = parser().parse_args(argv)
    if args.interface == LOOPBACK and args.channel is not None:
        # tuning a simulation while believing it is vcan0 is the worst mistake to allow
        print(f"hdcon: --channel {args.channel} needs --interface (e.g. --interface socketcan "
              f"--channel {args.channel}); without it hdcon starts the loopback bench",
              file=sys.stderr)
        return 2
    if not args.speed > 0:
        print("hdcon: --speed must be > 0 (1 = real time)", file=sys.stderr)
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
                               scenario=args.scenario, store=args.store, speed=args.speed)
    except ConnectionProblem as e:
        print(f"hdcon: {e}", file=sys.stderr)
        return 2
    except (BenchConfigError, FirmwareError) as e:    # the loopback drive refuses the task
        print(f"hdcon: --scenario {args.scenario}: the loopback bench's drive refuses it: {e}",
              file=sys.stderr)
        return 2
    console = Console(conn, args.scenario, loaded=scenario)
    try:
        ok = console.connect()
        if args.command:
            if not ok:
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
                console.say("note: not saved, so gone with this process: chain `\\; save`")
            return 1 if console.failed else 0
        _readline(console)
        console.say("type `help` for the commands, Tab completes, `quit` leaves")
        while True:
            try:
                console.cmdloop()
                break
            except KeyboardInterrupt:
                console.say("^C")
        return 0
    finally:
        console.close()
        conn.close()


if __name__ == "__main__":
    sys.exit(main())
