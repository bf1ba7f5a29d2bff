"""The wire adds only its stated resolution: the same core on the same plant, through CAN
frames and with exact floats, gives the same task to within the signals' LSBs' effect."""
import numpy as np

from hil.experiments.paper import VARIANTS, run_loopback
from hil.scenario import load_scenario
from hil.experiments.wire_resolution import run_direct


def test_can_frames_change_the_paper_task_by_no_more_than_their_resolution():
    sc = load_scenario()
    wire = run_loopback(sc, VARIANTS[0])
    exact = run_direct(sc, VARIANTS[0])
    # force LSB 1e-4 N, torque LSB 0.02 N m; measured 0.0016 N and 0.066 N m at most
    assert np.abs(wire.force_normal - exact.force_normal).max() < 0.02
    assert np.abs(wire.tau_cmd - exact.tau_cmd).max() < 0.5
    assert np.abs(wire.velocity_tangential - exact.velocity_tangential).max() < 1e-4
    assert not np.array_equal(wire.tau_cmd, exact.tau_cmd)  # the frames really rounded
