"""Host requests (DRIVE_COMMAND, PARAM_REQUEST) from the tests of issue 12 items 2-5, filled
in from the DBC at hand: a signal the test does not name is 0, except a request number's
high part (`sequence`, if the message has one), which counts up with the E2E counter so
that every request is newer than the one before (sequence * 16 + counter)."""
from __future__ import annotations

from typing import Any

from protocol.parameter_table import load_parameters

_high: dict[tuple[int, str], int] = {}


def request(h: Any, name: str, **given: Any) -> list[Any]:
    names = [s.name for s in h.host.message(name).signals if s.name not in ("crc", "counter")]
    sigs = {n: given.get(n, 0) for n in names}
    unknown = set(given) - set(names)
    assert not unknown, f"{name} has no signals {unknown}"
    if "sequence" in names and "sequence" not in given:
        key = (id(h), name)
        counter = h.host.sender(name).counter
        if key in _high and counter == 0:
            _high[key] += 1                       # the counter wrapped: the next sixteen
        _high.setdefault(key, 0)
        # the full number (sequence * 16 + counter, and above the wire's bits the epoch,
        # which goes into the CRC)
        sigs["sequence"] = h.host.sender(name).request_number(_high[key] << 4 | counter)
    return h.send(name, **sigs)


def command(h: Any, name: str) -> list[Any]:
    return request(h, "DRIVE_COMMAND", command=name)


def param(h: Any, op: str, param_id: int = 0, value: float = 0.0) -> dict[str, Any]:
    """One parameter request; the answer's signals."""
    ops = {"READ": 0, "WRITE": 1, "SAVE": 2, "RESTORE_DEFAULTS": 3}
    replies = request(h, "PARAM_REQUEST", op=ops[op], param_id=param_id, value=value)
    (r,) = [m for m in replies if m.name == "PARAM_RESPONSE"]
    return dict(r.signals)


def ride_out_sync_gaps(h: Any, periods: int) -> None:
    """Let the drive ride out `periods` lost SYNCs (sync_timeout_cycles raised to `periods`):
    with more lost than its port counted plus 16, a SYNC is refused as not the next period."""
    pid = next(p.id for p in load_parameters() if p.name == "sync_timeout_cycles")
    assert int(param(h, "WRITE", pid, periods)["status"]) == 0


def lose_syncs(h: Any, n: int) -> None:
    """`n` SYNCs lost on the wire: the plant's count moves on and the drive's port times out
    once per lost period (hdc_drive_sync_timeout), as a port's SYNC watchdog does."""
    for _ in range(n):
        h.lib.hdc_drive_sync_timeout(h.drive.drive)
    h.cycle += n


def cycle(h: Any, setpoint: bool = False, skip: int = 0) -> list[Any]:
    """One joint cycle of a plant that keeps measuring (in task cycles the force, and the
    host's set-point if `setpoint`), then SYNC; `skip` lost SYNC periods before it. The
    frames carry their cycle (they are cycle-bound): the plant's, lost SYNCs or not."""
    h.cycle += skip
    h.host.open_cycle(h.cycle % 60000)
    if h.cycle % int(h.drive.drive.cfg.joint_ratio) == 0:
        h.send("FORCE_MEAS", fx=0.0, fy=10.0)
        if setpoint:
            h.send("TASK_SETPOINT", force_axes=2, f_d=10.0, v_d=0.2)
    for j in (0, 1):
        h.send(f"JOINT{j + 1}_MEAS", position=float(h.q0[j]), velocity=0.0)
    replies = h.send("SYNC", cycle=h.cycle % 60000)
    h.cycle += 1
    return replies
