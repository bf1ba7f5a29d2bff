"""Review: a PREPARE grant does not expire and is not tied to the frame right after it: a
PREPARE whose TRACE_CONFIG is lost leaves a grant that a recorded TRACE_TRIGGER replayed much
later uses (the drive arms a capture no host asked for; a finished capture is overwritten)."""
from tests.drive.test_replay import Numbered


def test_lingering_grant(harness):
    h = harness
    lib = h.lib
    d = h.drive.drive
    host = Numbered(h)
    for _ in range(25):
        h.cycle_frames()
    host.prepare_trace()
    host.send("TRACE_CONFIG", channels=1, signal1=0, decimation=1)
    host.prepare_trace()
    host.send("TRACE_TRIGGER", mode=0, source=0, pretrigger=0, level=0.0)
    trigger = host.recorded[-1]
    for _ in range(5000):
        h.cycle_frames()
    assert int(d.trace.state) == lib.HDC_TRACE_DONE          # a capture the user reads later
    host.prepare_trace()                                       # the host's next CONFIG is lost
    for _ in range(3000):                                      # 3 s of normal traffic
        h.cycle_frames()
    h.send_raw(trigger)                                        # a replayed old TRIGGER
    assert int(d.trace.state) == lib.HDC_TRACE_DONE, "replayed TRACE_TRIGGER re-armed the trace"


def test_a_grant_lasts_until_the_next_joint_cycle(harness):
    h = harness
    lib = h.lib
    d = h.drive.drive
    host = Numbered(h)
    for _ in range(25):
        h.cycle_frames()
    host.prepare_trace()
    h.cycle_frames()                                           # a joint cycle in between
    out = host.send("TRACE_CONFIG", channels=2, signal1=0, signal2=1, decimation=1)
    (st,) = [m for m in out if m.name == "TRACE_STATUS"]
    assert int(st.signals["result"]) == lib.HDC_TRACE_E_STALE
    assert int(d.trace.channels) != 2                          # not configured
    host.prepare_trace()                                       # right after its PREPARE: taken
    out = host.send("TRACE_CONFIG", channels=2, signal1=0, signal2=1, decimation=1)
    (st,) = [m for m in out if m.name == "TRACE_STATUS"]
    assert int(st.signals["result"]) == lib.HDC_TRACE_OK
    assert int(d.trace.channels) == 2
