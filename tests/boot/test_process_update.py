"""The whole update as processes (no SocketCAN): the factory's drive N (hdc-drive, stripped and
signed) runs from slot A under hdc-boot on the boot bench with the plant node as cycle master;
the host's update procedure (host/flash/flasher.py: udsoncan on can-isotp) flashes N+1 while
the drive runs. The new image boots as a trial and says so, confirms itself only once it took
1000 SYNCs from the plant, and a reset then boots it again. All of it in one process: the
drive's PID never changes (an ECU reset and the jump are execs)."""
from __future__ import annotations

from pathlib import Path

from host.flash import dids

from .process_bench import (DRIVE_ARGS, BootBench, await_application, client_for, flasher_for,
                            images, write_factory)


def test_factory_n_is_updated_to_n1_which_confirms_after_1000_syncs_and_boots_again(
        tmp_path: Path) -> None:
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    new = images("drive_n1")
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        pid = bench.power_on()
        plant = bench.start_plant()
        with client_for(bench) as client:
            version, state = await_application(client)
            assert (version, state.running, state.state) == ("1.0.0+drive", "A", dids.RunState.CONFIRMED)

            def before_reset(step: str) -> None:
                if step == "reset":        # no SYNC from now on: the trial cannot confirm yet
                    bench.stop_plant()
            flasher = flasher_for(client, bench, on_request=before_reset)
            result = flasher.update(new)
            assert result.version_before == "1.0.0+drive"
            assert result.version_after == "1.1.0+drive"
            assert result.slot == "B" and result.state.running == "B"
            assert result.state.state == dids.RunState.TRIAL
            # the old image is kept, and named the one to fall back to
            assert result.state.slot("A").confirmed and not result.state.slot("B").confirmed
            assert bench.decide()["rule"] == "rollback"      # a reset now would go back to N

            plant = bench.start_plant()
            state = flasher.await_confirmed(120.0)
            assert state.running == "B" and state.state == dids.RunState.CONFIRMED
            assert plant.stats.cycles >= 1000    # the SYNCs it took came from this plant
            decision = bench.decide()
            assert (decision["rule"], decision["boot"]) == ("confirmed", "B")
            assert decision["slots"]["B"]["version"] == "1.1.0+drive"

            flasher.reset()                # the drive is IDLE: an ECU reset is allowed
            version, state = await_application(client)
            assert (version, state.running, state.state) == ("1.1.0+drive", "B", dids.RunState.CONFIRMED)
        assert bench.alive and bench.pid == pid     # one process all along: execs, no forks
    log = (tmp_path / "boot.log").read_text()
    assert "booting slot B (trial), version 1.1.0+drive" in log
    assert log.count("confirmed the image in slot B (mark written)") == 1
    assert "booting slot B (confirmed), version 1.1.0+drive" in log
