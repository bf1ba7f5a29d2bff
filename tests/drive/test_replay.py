"""Issue 12 item 1: a replayed earlier request never acts on the drive.

A session is recorded the way a console drives it (commands, parameter writes, trace set-up,
arming and read-out, then DISARM); afterwards every host request frame of the recording is
played back to the drive, one by one and in order, with the plant's streams kept fresh so that
nothing but the frame's age can refuse it. The drive must stay IDLE, keep the last written
rho1 and the trace as it was, and answer no replayed parameter request with OK.

The frames are filled from the DBC at hand, so this runs unchanged on the old protocol (where
the 4-bit counter was the only freshness and the replay made the drive RUNNING again)."""
from __future__ import annotations

from typing import Any

import can

REQUESTS = ("DRIVE_COMMAND", "PARAM_REQUEST", "TRACE_CONFIG", "TRACE_TRIGGER", "TRACE_READ")


class Numbered:
    """Host requests filled in from the DBC: signals not given are 0; where the message has a
    request number (sequence * 16 + E2E counter) each frame takes the next one."""

    def __init__(self, h: Any) -> None:
        self.h = h
        self.next: dict[str, int] = {}
        self.recorded: list[can.Message] = []

    def send(self, name: str, **given: Any) -> list[Any]:
        message = self.h.host.message(name)
        names = [s.name for s in message.signals if s.name not in ("crc", "counter")]
        signals = {n: given.get(n, 0) for n in names}
        if "sequence" in names:
            n = self.next.get(name, 1)
            self.next[name] = n + 1
            signals["sequence"] = self.h.host.sender(name).request_number(n)  # and epoch
        msg = self.h.host.encode(name, signals)
        self.recorded.append(msg)
        return self.h.send_raw(msg)

    def lose(self, name: str, frames: int) -> None:
        """Frames sent and lost on the way: the next frame carries a later number."""
        names = [s.name for s in self.h.host.message(name).signals]
        if "sequence" in names:
            self.next[name] = self.next.get(name, 1) + frames
        else:
            sender = self.h.host.sender(name)
            sender.counter = (sender.counter + frames) % 16

    def prepare_trace(self) -> None:
        """Where the trace needs a fresh grant for TRACE_CONFIG/TRIGGER, ask for it."""
        ops = self.h.host.message("TRACE_READ").get_signal_by_name("op").choices or {}
        if "PREPARE" in {str(v) for v in ops.values()}:
            self.send("TRACE_READ", op="PREPARE", count=1)


def _command(h: Any, name: str) -> int:
    choices = h.host.message("DRIVE_COMMAND").get_signal_by_name("command").choices
    return next(int(k) for k, v in choices.items() if str(v) == name)


def _answers(replies: list[Any], name: str) -> list[Any]:
    return [r for r in replies if getattr(r, "name", None) == name]


def _record_session(harness: Any, host: Numbered) -> list[can.Message]:
    """The session; returns every frame the drive received (plant's and host's), in order."""
    lib, d = harness.lib, harness.drive.drive
    rho1 = lib.HDC_PARAM_RHO1
    log: list[can.Message] = []
    deliver = harness.send_raw

    def recorded(msg: can.Message) -> list[Any]:
        log.append(msg)
        return deliver(msg)

    harness.send_raw = recorded
    for _ in range(25):
        harness.cycle_frames()

    # the recorded session: tune, arm and run, trace, tune again, disarm
    assert _answers(host.send("PARAM_REQUEST", op=1, param_id=rho1, value=50.0),
                    "PARAM_RESPONSE")[0].signals["status"] == 0
    host.send("DRIVE_COMMAND", command=_command(harness, "ARM"))
    host.send("DRIVE_COMMAND", command=_command(harness, "START"))
    for _ in range(20):
        harness.cycle_frames()
    assert harness.state == lib.HDC_DRIVE_RUNNING
    host.prepare_trace()
    host.send("TRACE_CONFIG", channels=1, signal1=0, decimation=1)
    host.prepare_trace()
    host.send("TRACE_TRIGGER", mode=0, source=0, pretrigger=0, level=0.0)   # immediate
    for _ in range(5000):                                   # 4096 samples: the capture is done
        harness.cycle_frames()
    assert int(d.trace.state) == lib.HDC_TRACE_DONE
    host.send("TRACE_READ", op=1, start=0, count=8)
    assert _answers(host.send("PARAM_REQUEST", op=1, param_id=rho1, value=80.0),
                    "PARAM_RESPONSE")[0].signals["status"] == 0
    host.send("DRIVE_COMMAND", command=_command(harness, "DISARM"))
    harness.cycle_frames()
    assert harness.state == lib.HDC_DRIVE_IDLE
    harness.send_raw = deliver
    return log


def _trace(d: Any) -> tuple[int, int, int]:
    return int(d.trace.state), int(d.trace.channels), int(d.trace.recorded)


def test_replaying_every_earlier_request_of_a_session_acts_on_none(harness) -> None:
    lib, d = harness.lib, harness.drive.drive
    host = Numbered(harness)
    _record_session(harness, host)
    recorded = list(host.recorded)
    assert len(recorded) >= 8
    trace_before = _trace(d)

    # every earlier request frame again, in order, with the streams kept fresh
    for msg in recorded:
        replies = harness.send_raw(msg)
        for _ in range(12):                                  # past a task cycle: a START acts
            replies += harness.cycle_frames()
        assert harness.state == lib.HDC_DRIVE_IDLE, (
            f"replayed {harness.host.db.get_message_by_frame_id(msg.arbitration_id).name} "
            f"{bytes(msg.data).hex()} moved the drive to state {harness.state}")
        assert float(d.cfg.sliding.rho[0]) == 80.0, "a replayed write put an old rho1 back"
        assert _trace(d) == trace_before, "a replayed trace request acted"
        for r in _answers(replies, "PARAM_RESPONSE"):
            assert r.signals["status"] != 0, "a replayed parameter request was executed"


def test_replaying_the_whole_recorded_bus_log_acts_on_nothing(harness) -> None:
    """The whole log played back as it was recorded (canplayer on a candump), plant frames
    included: they make the streams look fresh, so only the requests' age can stop them."""
    lib, d = harness.lib, harness.drive.drive
    log = _record_session(harness, Numbered(harness))
    trace_before = _trace(d)
    for i, msg in enumerate(log):
        replies = harness.send_raw(msg)
        assert harness.state == lib.HDC_DRIVE_IDLE, f"frame {i} of the replay moved the drive"
        assert float(d.cfg.sliding.rho[0]) == 80.0, "a replayed write put an old rho1 back"
        assert _trace(d) == trace_before, "a replayed trace request acted"
        for r in _answers(replies, "PARAM_RESPONSE"):
            assert r.signals["status"] != 0, "a replayed parameter request was executed"


def test_a_lost_request_is_recovered_by_the_resend_with_the_next_number(harness) -> None:
    """Frames the drive never saw (up to 14 in a row here: the old counter window was 15) do
    not block the next one."""
    lib = harness.lib
    host = Numbered(harness)
    for _ in range(25):
        harness.cycle_frames()
    host.send("PARAM_REQUEST", op=0, param_id=lib.HDC_PARAM_RHO1)          # accepted: anchor
    host.lose("PARAM_REQUEST", 14)                           # never delivered
    (r,) = _answers(host.send("PARAM_REQUEST", op=1, param_id=lib.HDC_PARAM_RHO1, value=70.0),
                    "PARAM_RESPONSE")
    assert r.signals["status"] == 0 and r.signals["value"] == 70.0
    host.send("DRIVE_COMMAND", command=_command(harness, "DISARM"))       # anchors the stream
    host.lose("DRIVE_COMMAND", 3)
    host.send("DRIVE_COMMAND", command=_command(harness, "ARM"))
    assert harness.state == lib.HDC_DRIVE_ARMED
