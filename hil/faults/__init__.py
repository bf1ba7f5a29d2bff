"""The fault-injection bench (issue 14): the paper task under each fault kind of the wire layer
(hil.bench.wire_faults) at several rates, on the frames the drive computes from, with a twin
drive that sees the wire without the faults. `make faults` (hil/faults.mk) runs it:

    python -m hil.faults --out out/faults [--quick] [--jobs N]

What is counted, per case (one fault kind at one rate and seed on SYNC, JOINT1_MEAS,
JOINT2_MEAS, FORCE_MEAS and TASK_SETPOINT at once, from the drive's first RUNNING cycle, the
paper task's deadbeat run on the lockstep bench) and summed per kind:

- injected: frames the layer impaired (WireFaultBus.events; a duplicate counts once, its
  second copy; a reorder once, the frame sent late). `while running`: of those, the ones
  injected while the drive was RUNNING.
- detected: by E2E -- the drive's own full-width E2E error count (hdc_drive.e2e_errors, read
  through cffi: DRIVE_STATUS.e2e_errors is 8 bits and saturates) rose while it handled the
  injected frame; by its value checks -- value_rejects rose (a SYNC not the next period); by
  supervision -- a frame the layer removed (drop) was missed at the next SYNC: the joint held
  (meas_missing_run), the force or set-point aged (force_age, setpoint_age), the SYNC's
  period counted as lost (deadline_misses). accepted: an injected frame the drive took
  (neither count rose). Valid when the protocol takes it too: a reorder's frame (in its own
  cycle), or a late or replayed frame that is still the newest of its stream and in the
  drive's cycle window when it arrives (its SYNC, or the frame it stands for, was impaired too:
  a late SYNC with no newer one delivered yet is the newest SYNC) -- judged bench-side from
  what reached the drive intact, by the rule of protocol/README.md, and then the twin is given
  it as well. Any other accepted frame is a finding.
- acted on: the twin (hil.faults.twin) is a second drive, same firmware and configuration, in
  the same bench loop, fed every frame the bench sends as a wire without the fault would carry
  it: an intact frame as it is, a duplicated or reordered one once and in order (the
  fault-free run), a dropped, corrupted, replayed or late one not at all (its reference is its
  loss: such a frame must have no effect), but for a late or replayed one the protocol still
  takes (above). The two drives' outputs are compared frame by
  frame -- TORQUE_CMD (state, cycle, both torques), DRIVE_STATUS (state, fault bits), any
  other frame after its E2E header. A difference is "acted on" unless it is the faulty drive
  stopping (FAULT or ESTOP, zero torque) while the twin runs on: that is a detection by
  supervision (a corrupted-frame count that turned its E2E state machine INVALID, a stream
  lost for longer than the drive bridges), a "stop". Each difference is counted once,
  attributed to the latest injection before it, and the twin then takes the faulty drive's
  state (a copy of the struct), so the comparison goes on from a common state. Acted on must
  be 0.
- time to zero torque (for cases that stop): from the first unrecoverable fault -- the first
  injection, on the stream whose loss the stop names (MEAS_LOST: the joints, FORCE_LOST,
  SETPOINT_LOST, SYNC_LOST), after the last cycle that stream was accepted -- to the cycle of
  the first zero-torque TORQUE_CMD, in joint cycles.
- within bounds: the run meets the paper task's bounds (hil.experiments.task_bounds) but
  bus.e2e_errors, which the bench breaks on purpose.

The measurement delay is no fault (the sensor is late, the frames are valid): its rows say how
many frames carried old readings and whether the task still met its bounds; nothing there is
judged acted on. The planted defect in tests/faults (a drive that is handed the faulty frames
resealed as fresh, TwinDrives(reseal=True)) shows the acted-on count is not vacuous."""
from __future__ import annotations

from hil.faults.cases import FaultCase, default_cases, quick_cases
from hil.faults.report import FaultReport, format_table, summarise
from hil.faults.run import CaseResult, run_case

__all__ = ["CaseResult", "FaultCase", "FaultReport", "default_cases", "format_table",
           "quick_cases", "run_case", "summarise"]
