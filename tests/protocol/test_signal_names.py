"""One name and one unit per signal (issue 15): protocol/signals.toml names every signal, and
the trace, the DBC's comments, the monitor, the run records and the scenario keys take their
names (and units) from it, or from the parameter table for what a scenario configures."""
from __future__ import annotations

import re
import tomllib

import numpy as np
import pytest

from protocol import signals
from protocol.dbc import E2E_SIGNALS, load_database
from protocol.parameter_table import TRACE_PATH, load_parameters, load_trace_signals

# DBC fields that are protocol, not signals: request numbering, the parameter and trace
# services' arguments, the E2E header.
PROTOCOL_MESSAGES = ("EMERGENCY_STOP", "DRIVE_COMMAND", "PARAM_REQUEST", "PARAM_RESPONSE",
                     "TRACE_CONFIG", "TRACE_TRIGGER", "TRACE_READ", "TRACE_DATA", "TRACE_STATUS")


def test_the_table_is_well_formed_and_its_units_are_written_one_way():
    table = signals.load_signals()
    assert len({s.name for s in table}) == len(table)
    assert all(s.unit in signals.UNITS for s in table)
    assert "Nm" not in signals.UNITS and "N m" in signals.UNITS
    with pytest.raises(signals.UnknownSignal, match="did you mean force_normal"):
        signals.signal("force_normall")


def test_the_trace_takes_its_names_and_units_from_the_table():
    raw = tomllib.loads(TRACE_PATH.read_text())["signal"]
    assert all("unit" not in e for e in raw), "a unit in trace.toml would be a second one"
    for s in load_trace_signals():
        assert s.unit == signals.unit(s.name), s.name


def test_every_dbc_signal_carries_the_table_s_name_and_unit():
    db = load_database()
    claimed = {w for s in signals.load_signals() for w in s.wire}
    for message in db.messages:
        for sig in message.signals:
            key = f"{message.name}.{sig.name}"
            if sig.name in E2E_SIGNALS or message.name in PROTOCOL_MESSAGES \
                    or sig.name == "sequence":
                assert key not in claimed, key
                continue
            entry = signals.for_wire(message.name, sig.name)
            assert entry is not None, f"{key} is in no protocol/signals.toml entry's wire"
            assert (sig.unit or "") == entry.unit, (key, sig.unit, entry.unit)
            head = f"{entry.name} [{entry.unit}]: " if entry.unit else f"{entry.name}: "
            assert (sig.comment or "").startswith(head), (key, sig.comment)
    for key in claimed:                 # no entry names a DBC signal that is not there
        message, sig = key.split(".")
        db.get_message_by_name(message).get_signal_by_name(sig)


def _monitor_names(text: str) -> list[tuple[str, str]]:
    """(name, unit) of each labelled value of the monitor's force, speed and torque rows."""
    units = "|".join(re.escape(u) for u in sorted(signals.UNITS, key=len, reverse=True) if u)
    return re.findall(rf"([a-z][a-z0-9_]*)\s+[-+]?[0-9.]+ ({units})\b", text)


def test_the_monitor_labels_each_value_with_the_table_s_name_and_unit():
    from hil.plant.surface import LineSurface
    from host.monitor_view import Telemetry, TelemetryTracker, render_monitor
    for surface in (None, LineSurface((0.0, 0.6), (0.0, -1.0))):
        labels = TelemetryTracker(surface=surface).snapshot(now=0.0)
        tel = Telemetry(drive_state="RUNNING", force=1.0, force_desired=2.0, velocity=0.1,
                        velocity_desired=0.2, tau1=3.0, tau2=4.0, status_age_s=0.0,
                        force_label=labels.force_label, velocity_label=labels.velocity_label,
                        force_history=(1.0, 2.0))
        text = "\n".join(render_monitor(tel))
        found = _monitor_names("\n".join(text.splitlines()[2:5]))   # force, speed, torque
        assert len(found) == 6, text
        for name, unit in found:
            assert signals.unit(name) == unit, (name, unit)
        assert text.splitlines()[-1].startswith(labels.force_label + " ")


def test_the_run_record_csv_columns_are_table_names_with_units():
    from hil.bench.lockstep import RunRecord, _Recording
    from hil.experiments.records import record_columns
    n = 3
    arrays = {name: np.zeros((n, width) if width > 1 else n, dtype=dtype)
              for name, width, dtype in _Recording._COLUMNS}
    rec = RunRecord(**arrays, joint_period=1e-3, task_period=1e-2, torque_limit=500.0)
    columns = record_columns(rec)
    assert len(columns) == sum(w for _, w, _ in _Recording._COLUMNS)
    for column in columns:
        name, _, unit = column.partition(" [")
        assert signals.unit(name) == unit.rstrip("]"), column
    assert "force_normal [N]" in columns and "q2 [rad]" in columns and "tau1 [N m]" in columns


def test_scenario_keys_are_parameter_or_signal_names():
    from hil.campaign.inputs import BOTH_JOINTS, CONTROLLER_KEYS
    from hil.scenario import _CONTROLLER_KEYS, _TASK_KEYS, CONTROLLER_ONLY_KEYS
    params = {p.name for p in load_parameters()}
    for key in _CONTROLLER_KEYS:
        assert key in params or key in CONTROLLER_ONLY_KEYS, key
    for key in CONTROLLER_KEYS:            # what a campaign may vary
        assert key in _CONTROLLER_KEYS or key in BOTH_JOINTS, key
    for key in BOTH_JOINTS:
        assert {f"{key}1", f"{key}2"} <= params, key
    for key, signal in (("force_desired_steps", "force_desired"),
                        ("velocity_desired_steps", "velocity_desired"),
                        ("initial_force_normal", "force_normal")):
        assert key in _TASK_KEYS and signals.signal(signal).unit == _TASK_KEYS[key].unit
