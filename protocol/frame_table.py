#!/usr/bin/env python3
"""Print the frame table of protocol/README.md from protocol/hdc.dbc.

    .venv/bin/python protocol/frame_table.py

tests/protocol checks that the README contains exactly this text, so the README cannot drift
from the DBC: after changing the DBC, paste this output into the README.
"""
from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from cantools.database.can import Database  # noqa: E402
from cantools.database.can import Message, Signal  # noqa: E402

from protocol.dbc import e2e_config, load_database  # noqa: E402


def _period(m: Message) -> str:
    return f"{m.cycle_time} ms" if m.cycle_time else "event"


def _data_ids(m: Message) -> str:
    ids = e2e_config(m).data_ids
    contiguous = list(ids) == list(range(ids[0], ids[0] + 16))
    return f"0x{ids[0]:02X}..0x{ids[-1]:02X}" if contiguous else ",".join(f"0x{d:02X}" for d in ids)


def _freshness(m: Message) -> str:
    """The counter window, or for a cycle-bound frame its cycle window (E2E_CycleBound)."""
    cfg = e2e_config(m)
    if not cfg.cycle_bound:
        return str(cfg.max_delta_counter)
    return f"cycle -{cfg.cycle_late}..+{cfg.cycle_ahead}" if cfg.cycle_late \
        else f"cycle 0..+{cfg.cycle_ahead}"


def overview(db: Database) -> str:
    lines = ["| ID | Name | Sender | Receivers | DLC | Period | E2E data IDs | Max delta counter |",
             "|---|---|---|---|---|---|---|---|"]
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        lines.append(f"| 0x{m.frame_id:03X} | {m.name} | {', '.join(m.senders)} | "
                     f"{', '.join(sorted(m.receivers))} | {m.length} | {_period(m)} | "
                     f"{_data_ids(m)} | {_freshness(m)} |")
    return "\n".join(lines) + "\n"


def _type(s: Signal) -> str:
    if s.is_float:
        return "float32"
    return f"{'int' if s.is_signed else 'uint'}{s.length}"


def _meaning(s: Signal) -> str:
    text = (s.comment or "").replace("|", "/")
    if s.choices:
        text += " " + ", ".join(f"{k} {v}" for k, v in s.choices.items())
    return text


def signals(m: Message) -> str:
    lines = [f"#### 0x{m.frame_id:03X} {m.name}: {', '.join(m.senders)} -> "
             f"{', '.join(sorted(m.receivers))}, DLC {m.length}, {_period(m)}",
             "", m.comment or "", "",
             "| Signal | Bits (start, length) | Type | Scale = resolution | Offset | Range | Unit "
             "| Meaning |",
             "|---|---|---|---|---|---|---|---|"]
    for s in m.signals:
        scale = "IEEE float" if s.is_float else f"{s.scale:g}"
        lines.append(f"| {s.name} | {s.start}, {s.length} | {_type(s)} | {scale} | "
                     f"{s.offset:g} | {s.minimum:g} .. {s.maximum:g} | {s.unit or '-'} | "
                     f"{_meaning(s)} |")
    return "\n".join(lines) + "\n"


def frame_table(db: Database | None = None) -> str:
    db = db if db is not None else load_database()
    parts = [overview(db)]
    parts += [signals(m) for m in sorted(db.messages, key=lambda m: m.frame_id)]
    return "\n".join(parts)


if __name__ == "__main__":
    print(frame_table(), end="")
