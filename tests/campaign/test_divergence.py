"""A run whose plant diverges is a result, not a crash: found by the tuning sweep (sample 165:
the relay, rho 300 N m, a heavy arm), whose force left FORCE_MEAS's range on the very last
cycle, where the bench's disarm cycle raised EncodeError and the sample was lost as "failed
to run"."""
from __future__ import annotations

from hil.campaign.drive_setup import run_lockstep
from hil.campaign.sample import run_sample, sample_run
from hil.campaign.spec import CAMPAIGNS_DIR, load_campaign
from protocol.codec import Protocol

SAMPLE = 165


def test_a_plant_that_diverges_at_the_end_is_recorded_and_the_drive_disarmed():
    campaign = load_campaign(CAMPAIGNS_DIR / "tuning_sweep.toml")
    rec, _ = run_lockstep(campaign, sample_run(campaign, SAMPLE))
    assert "left the protocol's range at the end of the task" in rec.stop_reason, rec.stop_reason
    last_tx = [f for f in rec.frames if f.direction == "tx"][-1]
    decoded = Protocol().decode_values(last_tx.msg)
    assert decoded.name == "DRIVE_COMMAND"
    row = run_sample(campaign, SAMPLE)
    assert row["status"] == "ok" and not row["passed"] and "protocol's range" in row["violations"]
