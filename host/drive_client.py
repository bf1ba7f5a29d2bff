"""The drive seen from the host over python-can: its parameter service, its commands, its
trace buffer, and a stream of decoded frames for monitors and recorders.

    client = DriveClient(bus)
    client.check_table()                   # the drive speaks our parameter table
    client.write(by_name("rho1"), 80.0)    # checked here, then on the drive
    client.command("ARM")

Every request waits for its answer; a drive that does not answer raises DriveNotAnswering
with what to check, a refusal raises ParamRefused with the drive's reason in words.

Requests are numbered (protocol/README.md, "Request numbers"): DRIVE_COMMAND, PARAM_REQUEST
and TRACE_READ carry a request number (sequence * 16 + E2E counter) that the drive takes only
if it is newer than the last it accepted, so a replayed frame never acts. The client resumes
after the drive's last number (a STALE answer, or the info parameters drive_command_number and
trace_read_number), takes a PARAM_RESPONSE only if it names the request (number and op), and
resends a request whose answer was lost with a new number. A command has no answer: after each
the client reads drive_command_number and, if the drive did not take it, resumes after that and
sends it once more. The client keeps the full numbers; their epoch (the bits above the wire's)
is in the frame's CRC."""
from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import can
import numpy as np

from protocol.parameter_table import ParamSpec, load_trace_signals, table_id
from .parameters import by_name, format_value, range_text
from protocol.codec import E2EStatus, FrameRejected, Protocol, ProtocolError, Received, choices
from protocol.e2e import REQUEST_NUMBER_BITS

FrameListener = Callable[[can.Message, "Received | FrameRejected | None"], None]

STATES = choices("DRIVE_STATUS", "drive_state")
PARAM_STATUS = choices("PARAM_RESPONSE", "status")
TRACE_STATES = choices("TRACE_STATUS", "state")
TRACE_RESULTS = choices("TRACE_STATUS", "result")
TRACE_MODES = choices("TRACE_TRIGGER", "mode")
PARAM_OPS = {name: number for number, name in choices("PARAM_REQUEST", "op").items()}
NO_STORE = -1.0  # PARAM_RESPONSE.value of SAVE on a drive without a store
# The request streams and, for those the drive does not answer STALE with its number, the info
# parameter that holds it.
NUMBERED = ("DRIVE_COMMAND", "PARAM_REQUEST", "TRACE_READ")
LAST_NUMBER_PARAM = {"DRIVE_COMMAND": "drive_command_number", "TRACE_READ": "trace_read_number"}
STALE_RESYNCS = 2  # resumptions after a STALE answer per request (another host, a restart)
# A trace grant lasts one joint cycle (1 ms): a host that is descheduled between the PREPARE
# and its TRACE_CONFIG / TRACE_TRIGGER (a loaded machine, a VM) gets STALE and sends both
# again. Seen three times in a row on a loaded CI VM; each try costs two frames.
GRANT_ATTEMPTS = 20

CHECKS = ("check that the drive is powered and running on this bus (hdc-drive on the same "
          "channel, or the board's CAN wired with 120 ohm termination at 1 Mbit/s)")


class DriveError(RuntimeError):
    """Something the drive did or did not do; the message says what to do about it."""


class DriveNotAnswering(DriveError):
    pass


class ParamRefused(DriveError):
    def __init__(self, status: str, text: str) -> None:
        super().__init__(text)
        self.status = status


@dataclass(frozen=True)
class TraceCapture:
    signals: tuple[str, ...]
    units: tuple[str, ...]
    decimation: int
    joint_period: float
    trigger_sample: int
    values: np.ndarray          # samples x channels

    @property
    def t(self) -> np.ndarray:
        """Time of each sample relative to the trigger, s."""
        n = self.values.shape[0]
        return (np.arange(n) - self.trigger_sample) * self.decimation * self.joint_period


def _status_name_of_core(code: int) -> str:
    try:
        import drivecore
        fw = drivecore.load("f32")
        return fw.ffi.string(fw.lib.hdc_status_name(int(code))).decode()
    except (FileNotFoundError, OSError, ImportError):
        return f"core status {int(code)}"


class DriveClient:
    def __init__(self, bus: can.BusABC, *, timeout: float = 0.5, retries: int = 1) -> None:
        self.bus = bus
        self.timeout = timeout
        self.retries = retries
        self.proto = Protocol()
        self._lock = threading.RLock()       # one request at a time (a resync reads inside one)
        self._enc_lock = threading.Lock()
        self._params: queue.Queue[Received] = queue.Queue()
        self._trace: queue.Queue[Received] = queue.Queue()
        self._listeners: list[FrameListener] = []
        self.last_status: dict[str, float] | None = None
        self.last_status_time: float | None = None
        self.last_torque: dict[str, float] | None = None
        self.host_e2e_rejects = 0
        self.listener_errors: list[str] = []
        self._status_event = threading.Event()
        # next request number per numbered stream; None: read where the drive is first
        # (PARAM_REQUEST learns it from a STALE answer instead)
        self._next_number: dict[str, int | None] = {n: None for n in NUMBERED}
        self._next_number["PARAM_REQUEST"] = 0
        # PARAM_RESPONSE.request: the low bits of the number of the request it answers
        self._response_mask = (1 << self.proto.message("PARAM_RESPONSE")
                               .get_signal_by_name("request").length) - 1
        # the wire's part of each stream's number (sequence * 16 + counter); the client keeps
        # the full number (modulo 2^REQUEST_NUMBER_BITS), whose epoch is in the frame's CRC
        self._wire_span = {
            n: 1 << (self.proto.message(n).get_signal_by_name("sequence").length + 4)
            for n in NUMBERED}
        self._raw_only = {self.proto.message(n).frame_id
                          for n in ("SYNC", "JOINT1_MEAS", "JOINT2_MEAS")}
        self.decode_all = False   # set while a view needs the joint frames (the monitor)
        self._notifier = can.Notifier(bus, [self._on_message], timeout=0.05)

    @property
    def notifier(self) -> can.Notifier:
        """The one reader of this client's bus: whatever else must read the same bus (the
        flasher's ISO-TP) listens on it rather than calling recv() and stealing frames."""
        return self._notifier

    # ------------------------------------------------------------ receiving
    def add_listener(self, fn: FrameListener) -> None:
        self._listeners.append(fn)

    def remove_listener(self, fn: FrameListener) -> None:
        if fn in self._listeners:
            self._listeners.remove(fn)

    def _on_message(self, msg: can.Message) -> None:
        rx: Received | FrameRejected | None
        if msg.arbitration_id in self._raw_only and not self.decode_all:
            # SYNC and the joint frames are 3 of every 4 frames at 1 kHz: decoded only when a
            # view needs them, so a loaded host keeps up with what it must answer
            self._notify(msg, None)
            return
        try:
            rx = self.proto.decode(msg)
        except FrameRejected as e:
            self.host_e2e_rejects += 1
            rx = e
        except ProtocolError:
            rx = None
        if isinstance(rx, Received):
            if rx.name == "PARAM_RESPONSE":
                self._params.put(rx)
            elif rx.name in ("TRACE_DATA", "TRACE_STATUS"):
                self._trace.put(rx)
            elif rx.name == "DRIVE_STATUS":
                self.last_status = rx.signals
                self.last_status_time = time.monotonic()
                self._status_event.set()
            elif rx.name == "TORQUE_CMD":
                self.last_torque = rx.signals
        self._notify(msg, rx)

    def _notify(self, msg: can.Message, rx: Received | FrameRejected | None) -> None:
        for fn in list(self._listeners):
            try:
                fn(msg, rx)
            except Exception as e:  # noqa: BLE001 - one bad listener must not stop reception
                self.listener_errors.append(f"{getattr(fn, '__name__', fn)}: {e}")
                del self.listener_errors[:-10]

    def close(self) -> None:
        self._notifier.stop()

    def send(self, name: str, signals: dict[str, object]) -> None:
        """Encode and send one frame; listeners see it too (as candump would), so monitors and
        recordings hold the host's own set-points and commands."""
        if name in NUMBERED:
            self._send_numbered(name, signals)
            return
        with self._enc_lock:
            msg = self.proto.encode(name, signals)
        self._transmit(name, msg)

    def _send_numbered(self, name: str, signals: dict[str, object]) -> int:
        """Send a frame of a request stream with the next request number; returns the number.
        Callers hold self._lock: the number is taken under _enc_lock but sent after it (a
        listener may send from the transmit path), so two unlocked senders could put N+1 on
        the bus before N, and the drive would drop N as stale.
        The number's low 4 bits are the E2E counter, the next bits the `sequence` signal, and
        the rest (the epoch) goes into the CRC (protocol/README.md, Request numbers)."""
        with self._enc_lock:
            number = self._next_number[name]
            if number is None:
                raise DriveError(f"no request number for {name} yet (internal: resync first)")
            number %= 1 << REQUEST_NUMBER_BITS
            sequence = self.proto.sender(name).request_number(number)
            msg = self.proto.encode(name, {**signals, "sequence": sequence})
            self._next_number[name] = (number + 1) % (1 << REQUEST_NUMBER_BITS)
        self._transmit(name, msg)
        return number

    def _resume_after(self, name: str, last: int) -> None:
        """The drive's last accepted number of a stream: continue right after it."""
        with self._enc_lock:
            self._next_number[name] = (int(last) + 1) % (1 << REQUEST_NUMBER_BITS)

    def _back_to_epoch_zero(self, name: str) -> None:
        """No answer at all: a drive that was reset knows only epoch 0 and fails our frames'
        CRC in silence. The next frame goes in epoch 0 (the same wire bits): a drive that was
        reset adopts it, one further on answers it STALE with its number."""
        with self._enc_lock:
            number = self._next_number[name]
            if number is not None:
                self._next_number[name] = number % self._wire_span[name]

    def _sync_number(self, name: str, force: bool = False) -> None:
        """Read where the drive's numbering of a stream is (a replayed frame cannot move it)."""
        if force or self._next_number[name] is None:
            self._resume_after(name, int(self.read(by_name(LAST_NUMBER_PARAM[name]))))

    def _transmit(self, name: str, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
        except can.CanError as e:
            raise DriveError(f"the bus refused {name}: {e}; {CHECKS}") from e
        msg.timestamp = time.time()
        decoded = self.proto.db.decode_message(msg.arbitration_id, msg.data,
                                               decode_choices=False)
        sent = Received(name, {k: v for k, v in decoded.items() if k not in ("crc", "counter")},
                        int(decoded["counter"]), E2EStatus.OK)
        self._notify(msg, sent)

    # ------------------------------------------------------------ state
    def state(self) -> str | None:
        """The drive's state from its last DRIVE_STATUS (None before one came)."""
        return None if self.last_status is None else STATES.get(int(self.last_status["drive_state"]))

    def wait_status(self, timeout: float = 1.0) -> dict[str, float]:
        """The next DRIVE_STATUS (the drive sends one every task cycle, and a heartbeat while idle)."""
        self._status_event.clear()
        if not self._status_event.wait(timeout):
            raise DriveNotAnswering(f"no DRIVE_STATUS within {timeout:g} s: {CHECKS}")
        assert self.last_status is not None
        return self.last_status

    def wait_state(self, wanted: str | tuple[str, ...], timeout: float = 2.0) -> str:
        wanted = (wanted,) if isinstance(wanted, str) else wanted
        deadline = time.monotonic() + timeout
        state = self.state()
        while state not in wanted:
            left = deadline - time.monotonic()
            if left <= 0:
                if state is None:
                    raise DriveError(f"no drive state heard in {timeout:g} s (wanted "
                                     f"{' or '.join(wanted)}): is the drive powered and on "
                                     "this bus, and is a cycle master sending SYNC?")
                raise DriveError(f"the drive stayed {state} (wanted {' or '.join(wanted)})")
            self._status_event.clear()
            self._status_event.wait(min(left, 0.1))
            state = self.state()
        return state

    def command(self, name: str) -> None:
        """DRIVE_COMMAND: DISARM, ARM, START or CLEAR_FAULT (numbered after the drive's last)."""
        with self._lock:
            self._sync_number("DRIVE_COMMAND")
            number = self._send_numbered("DRIVE_COMMAND", {"command": name})
            # the drive answers no command, and one whose number is stale (another console
            # sent more than 16 since we synced) it only counts: whether it took ours is its
            # drive_command_number; if not, resume after that and send once more
            last = int(self.read(by_name(LAST_NUMBER_PARAM["DRIVE_COMMAND"])))
            if last != number:
                self._resume_after("DRIVE_COMMAND", last)
                self._send_numbered("DRIVE_COMMAND", {"command": name})

    def estop(self, reason: str = "HOST_SOFTWARE") -> None:
        self.send("EMERGENCY_STOP", {"reason": reason})

    # ------------------------------------------------------------ parameters
    def _request(self, op: str, pid: int, value: float) -> Received:
        """One parameter request and the answer that names it (its number and op): a late
        answer to an earlier request is never taken for this one. A lost answer is resent with
        a new number; a STALE answer (the drive accepted newer numbers: another host, or this
        one restarted) resumes after the drive's number and sends again."""
        with self._lock:
            tries = resyncs = 0
            while tries <= self.retries:
                while not self._params.empty():
                    self._params.get_nowait()
                number = self._send_numbered("PARAM_REQUEST",
                                             {"op": op, "param_id": pid, "value": value})
                stale = False
                deadline = time.monotonic() + self.timeout
                while (left := deadline - time.monotonic()) > 0:
                    try:
                        rx = self._params.get(timeout=left)
                    except queue.Empty:
                        break
                    if (int(rx.signals["request"]) != number & self._response_mask
                            or int(rx.signals["op"]) != PARAM_OPS[op]):
                        continue  # the answer to another request
                    if PARAM_STATUS.get(int(rx.signals["status"])) == "STALE":
                        self._resume_after("PARAM_REQUEST", int(rx.signals["value"]))
                        stale = True
                        break
                    return rx
                if stale:
                    if resyncs == STALE_RESYNCS:   # someone keeps numbering past us
                        raise self._refusal(rx, None, None)
                    resyncs += 1
                    continue
                tries += 1
                self._back_to_epoch_zero("PARAM_REQUEST")
        raise DriveNotAnswering(f"no PARAM_RESPONSE to {op} within {self.timeout:g} s "
                                f"({self.retries + 1} tries): {CHECKS}")

    def _refusal(self, rx: Received, spec: ParamSpec | None, value: float | None) -> ParamRefused:
        status = PARAM_STATUS.get(int(rx.signals["status"]), str(rx.signals["status"]))
        name = spec.name if spec else "the request"
        v = rx.signals["value"]
        text = {
            "UNKNOWN_PARAM": f"the drive has no {name}: its firmware was built with another "
                             "parameter table (compare `get param_table_id`)",
            "READ_ONLY": f"{name} is read-only",
            "OUT_OF_RANGE": f"{name}: value out of range ({range_text(spec) if spec else '?'})",
            "WRONG_STATE": f"refused while the drive is {self.state() or 'busy'}: "
                           + (f"{name} is locked while armed or running; disarm first "
                              "(`run stop` ends a task)"
                              if spec else "only while IDLE, FAULT or ESTOP: disarm first "
                              "(`run stop` ends a task)"),
            "STORAGE_ERROR": "the drive has no parameter store" if v == NO_STORE
                             else f"the drive's parameter store failed (store code {int(v)})",
            "BAD_VALUE": f"{name}: not a value of type {spec.type if spec else '?'}",
            "INVALID_CONFIG": f"{name} = {value:g} makes the configuration invalid: "
                              f"{_status_name_of_core(int(v))}" if value is not None else
                              f"invalid configuration: {_status_name_of_core(int(v))}",
            "BAD_OP": "the drive does not know this operation",
            "STALE": "the drive keeps taking newer requests from elsewhere: is a second "
                     "console or a replay tool on this bus?",
        }.get(status, f"refused: {status}")
        return ParamRefused(status, text)

    def read(self, spec: ParamSpec) -> float:
        rx = self._request("READ", spec.id, 0.0)
        if rx.signals["status"] != 0:
            raise self._refusal(rx, spec, None)
        return float(rx.signals["value"])

    def write(self, spec: ParamSpec, value: float) -> float:
        """Write a wire value (host.parameters.parse_value); returns what the drive now holds."""
        if spec.read_only:
            raise ParamRefused("READ_ONLY", f"{spec.name} is read-only")
        if not spec.min <= value <= spec.max:
            raise ParamRefused("OUT_OF_RANGE", f"{spec.name} = {format_value(spec, value)} is "
                               f"out of range: {range_text(spec)}")
        rx = self._request("WRITE", spec.id, value)
        if rx.signals["status"] != 0:
            raise self._refusal(rx, spec, value)
        return float(rx.signals["value"])

    def save(self) -> int:
        """Save the running set in the drive's store; returns the store's new sequence number."""
        rx = self._request("SAVE", 0, 0.0)
        if rx.signals["status"] != 0:
            raise self._refusal(rx, None, None)
        return int(rx.signals["value"])

    def restore_defaults(self) -> None:
        rx = self._request("RESTORE_DEFAULTS", 0, 0.0)
        if rx.signals["status"] != 0:
            raise self._refusal(rx, None, None)

    def check_table(self) -> int:
        """The drive's parameter table id; DriveError if it is not the host's."""
        theirs = int(self.read(by_name("param_table_id")))
        ours = table_id()
        if theirs != ours:
            raise DriveError(f"the drive's parameter table is 0x{theirs:04X}, this console's "
                             f"0x{ours:04X}: use a console from the same release as the firmware")
        return theirs

    def read_many(self, specs: Iterable[ParamSpec]) -> dict[ParamSpec, float]:
        """Each parameter's value, in the order given (one request each)."""
        return {p: self.read(p) for p in specs}

    # ------------------------------------------------------------ trace
    def _trace_request(self, name: str, signals: dict[str, object]) -> dict[str, float]:
        """A trace request and its TRACE_STATUS. TRACE_CONFIG and TRACE_TRIGGER carry no
        request number: each goes right after a numbered TRACE_READ PREPARE, which lets the
        drive take exactly one of them."""
        with self._lock:
            exchange = self._trace_exchange if name == "TRACE_READ" else self._granted_exchange
            try:
                return exchange(name, signals)
            except DriveNotAnswering:
                # silence: a drive that was reset knows only epoch 0 and fails our frames' CRC;
                # its trace_read_number (0 then) says where to go on
                self._sync_number("TRACE_READ", force=True)
                return exchange(name, signals)

    def _granted_exchange(self, name: str, signals: dict[str, object]) -> dict[str, float]:
        """PREPARE and the TRACE_CONFIG / TRACE_TRIGGER back to back: the drive's grant lasts
        only until its next joint cycle. A STALE answer (the PREPARE's number was stale, or a
        joint cycle fell between the two frames) sends both again."""
        self._sync_number("TRACE_READ")
        st: dict[str, float] = {}
        for _ in range(GRANT_ATTEMPTS):
            while not self._trace.empty():
                self._trace.get_nowait()
            self.send("TRACE_READ", {"op": "PREPARE", "start": 0, "count": 1})
            self.send(name, signals)
            st = self._next_trace_status()
            if TRACE_RESULTS.get(int(st["result"])) == "STALE":
                try:                            # the second frame's answer, STALE as well
                    self._next_trace_status()
                except DriveNotAnswering:
                    pass                        # the PREPARE was lost: one answer only
                self._sync_number("TRACE_READ", force=True)
                continue
            st = self._next_trace_status()      # the PREPARE's was OK: now the request's
            if TRACE_RESULTS.get(int(st["result"])) != "STALE":
                return st
        return st

    def _trace_exchange(self, name: str, signals: dict[str, object]) -> dict[str, float]:
        self._sync_number("TRACE_READ")
        for _ in range(STALE_RESYNCS + 1):
            while not self._trace.empty():
                self._trace.get_nowait()
            self.send(name, signals)
            st = self._next_trace_status()
            if TRACE_RESULTS.get(int(st["result"])) != "STALE" or name != "TRACE_READ":
                return st
            self._sync_number("TRACE_READ", force=True)  # another host numbered after us
        return st

    def _next_trace_status(self) -> dict[str, float]:
        deadline = time.monotonic() + self.timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                rx = self._trace.get(timeout=left)
            except queue.Empty:
                break
            if rx.name == "TRACE_STATUS":
                return rx.signals
        raise DriveNotAnswering(f"no TRACE_STATUS within {self.timeout:g} s: {CHECKS}")

    def _trace_ok(self, st: dict[str, float], what: str) -> dict[str, float]:
        result = TRACE_RESULTS.get(int(st["result"]), "?")
        if result != "OK":
            hint = {"BUSY": "a capture is running: `trace abort` first",
                    "BAD_ARGUMENT": "a setting is out of range (signals, decimation 1..1000, "
                                    "pretrigger 0..99 %, STEP needs a level > 0)",
                    "NO_DATA": "nothing recorded there",
                    "STALE": "the drive took a newer trace request from elsewhere (a second "
                             "console or a replay tool on this bus?); try again"}.get(result,
                                                                                     result)
            raise DriveError(f"the drive refused {what}: {hint}")
        return st

    def trace_configure(self, signals: list[str], decimation: int = 1) -> None:
        known = {s.name: s.index for s in load_trace_signals()}
        if not 1 <= len(signals) <= 4:
            raise DriveError("a trace takes 1 to 4 signals")
        for s in signals:
            if s not in known:
                raise DriveError(f"no trace signal {s!r}; `trace signals` lists them")
        idx = [known[s] for s in signals] + [0] * (4 - len(signals))
        self._trace_ok(self._trace_request("TRACE_CONFIG", {
            "channels": len(signals), "signal1": idx[0], "signal2": idx[1], "signal3": idx[2],
            "signal4": idx[3], "decimation": decimation}), "the trace set-up")
        self._trace_setup = (tuple(signals), decimation)

    def trace_arm(self, mode: str = "IMMEDIATE", source: str | None = None, level: float = 0.0,
                  pretrigger_pct: int = 0) -> None:
        known = {s.name: s.index for s in load_trace_signals()}
        if mode not in TRACE_MODES.values():
            raise DriveError(f"trigger mode {mode!r}: one of {', '.join(TRACE_MODES.values())}")
        src = known.get(source or "", 0) if source else 0
        if source and source not in known:
            raise DriveError(f"no trace signal {source!r}")
        self._trace_ok(self._trace_request("TRACE_TRIGGER", {
            "mode": mode, "source": src, "pretrigger": pretrigger_pct, "level": level}),
            "the trigger")

    def trace_status(self) -> dict[str, object]:
        st = self._trace_request("TRACE_READ", {"op": "STATUS", "start": 0, "count": 1})
        return {"state": TRACE_STATES.get(int(st["state"]), "?"), "channels": int(st["channels"]),
                "recorded": int(st["recorded"]), "trigger_sample": int(st["trigger_sample"])}

    def trace_abort(self) -> None:
        self._trace_request("TRACE_READ", {"op": "ABORT", "start": 0, "count": 1})

    def trace_download(self, joint_period: float,
                       progress: Callable[[float], None] | None = None) -> TraceCapture:
        st = self.trace_status()
        if st["state"] not in ("DONE", "IDLE") or not st["recorded"]:
            raise DriveError(f"no capture to download (trace is {st['state']}, "
                             f"{st['recorded']} samples): arm one and wait for its trigger")
        signals, decimation = getattr(self, "_trace_setup", (None, 1))
        channels = int(st["channels"])
        n = int(st["recorded"]) * channels
        values = np.full(n, np.nan)
        start = 0
        with self._lock:
            while start < n:
                count = min(8, n - start)
                got = self._read_block(start, count, values)
                if got == 0:
                    raise DriveNotAnswering(f"the trace download stopped at value {start} of "
                                            f"{n}: {CHECKS}")
                start += got
                if progress is not None:
                    progress(start / n)
        by_index = load_trace_signals()
        names = signals or tuple(f"ch{i + 1}" for i in range(channels))
        units = tuple(next((s.unit for s in by_index if s.name == name), "") for name in names)
        return TraceCapture(tuple(names), units, int(decimation), joint_period,
                            int(st["trigger_sample"]), values.reshape(-1, channels))

    def _read_block(self, start: int, count: int, values: np.ndarray) -> int:
        self._sync_number("TRACE_READ")
        for _ in range(self.retries + 2):
            while not self._trace.empty():
                self._trace.get_nowait()
            self.send("TRACE_READ", {"op": "READ", "start": start, "count": count})
            seen = 0
            deadline = time.monotonic() + self.timeout
            while seen < count and (left := deadline - time.monotonic()) > 0:
                try:
                    rx = self._trace.get(timeout=left)
                except queue.Empty:
                    break
                if rx.name == "TRACE_DATA":
                    i = int(rx.signals["index"])
                    if start <= i < start + count:
                        values[i] = rx.signals["value"]
                        seen += 1
                elif rx.name == "TRACE_STATUS":
                    if TRACE_RESULTS.get(int(rx.signals["result"])) == "STALE":
                        self._sync_number("TRACE_READ", force=True)
                    break
            if seen == count:
                return count
        return 0

