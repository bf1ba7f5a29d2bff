"""Review: the 12-bit PARAM_REQUEST number wrapped after 4096 requests; a recorded write from
4095 requests back was then 'newer' and acted again (an old rho1 came back). The wire number
has 14 bits now (op keeps the 2 bits its 4 values need), and both ends keep the full number,
whose epoch (the bits above the wire's) is in the CRC: a frame from an earlier wrap is
answered STALE and never acts (protocol/README.md, Request numbers)."""
import pytest

from protocol.parameter_table import load_parameters
from .requests import param

STALE = 9


def _number_bits(h):
    seq = h.host.message("PARAM_REQUEST").get_signal_by_name("sequence").length
    return seq + 4


# READs between the recorded write (and the write after it) and its replay: the review's
# 4093 (the old 12-bit wrap), the last distance the 14-bit wire number refuses by itself, and
# the 14-bit wrap, where only the epoch in the CRC refuses it
@pytest.mark.parametrize("reads", [4096 - 3, (1 << 14) - 16 - 2, (1 << 14) - 3])
def test_old_write_replayed_after_wrap(harness, reads):
    h = harness
    assert _number_bits(h) == 14
    rho1 = next(p for p in load_parameters() if p.name == "rho1")
    recorded = []
    orig = h.send_raw

    def rec(msg):
        recorded.append(msg)
        return orig(msg)
    h.send_raw = rec
    assert param(h, "WRITE", rho1.id, 50.0)["status"] == 0
    old = recorded[-1]
    assert param(h, "WRITE", rho1.id, 80.0)["status"] == 0
    for _ in range(reads):
        param(h, "READ", rho1.id)
    h.send_raw = orig
    last = int(h.drive.drive.rx[h.lib.HDC_RX_PARAM].last_request)
    out = h.send_raw(old)                       # a frame `reads` + 1 requests old
    (answer,) = [m for m in out if m.name == "PARAM_RESPONSE"]
    assert int(answer.signals["status"]) == STALE
    assert int(answer.signals["value"]) == last  # where a restarted host resumes
    assert int(h.drive.drive.rx[h.lib.HDC_RX_PARAM].last_request) == last  # not walked back
    assert param(h, "READ", rho1.id)["value"] == 80.0, "old write acted again"
