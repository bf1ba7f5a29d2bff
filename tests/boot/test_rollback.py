"""Acceptance 4: a new image that never confirms itself is rolled back on the next reset.

N+1 here is hdc-drive built with -DHDC_BOOT_NEVER_CONFIRM=1 (a test-only switch): it runs,
answers, takes the plant's SYNCs, but never writes its confirmed mark. After an ECU reset the
bootloader boots N again and says why (FD00: rolled back). The same for an N+1 that does not
even start (the probe built to exit at once): its process ends, and the next power-on runs N."""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from host.flash import dids

from .process_bench import (DRIVE_ARGS, HANG_GUARD_S, BootBench, FlashError, PowerCut,
                            await_application, client_for, flasher_for, images, write_factory)


def test_an_image_that_never_confirms_is_rolled_back_at_the_next_reset(tmp_path: Path) -> None:
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        bench.power_on()
        with client_for(bench) as client:
            f = flasher_for(client, bench)
            result = f.update(images("drive_n1_never_confirm"))
            assert (result.version_after, result.slot) == ("1.1.0+never-confirms", "B")
            assert result.state.state == dids.RunState.TRIAL
            plant = bench.start_plant()
            # well past the 1000 SYNCs a confirming image needs (a count, not a time)
            deadline = time.monotonic() + HANG_GUARD_S
            while plant.stats.cycles - plant.stats.lost_torques < 1500:
                assert time.monotonic() < deadline, f"the drive answered {plant.stats} only"
                time.sleep(0.1)
            state = f.boot_state()
            assert state is not None and state.running == "B" and state.state == dids.RunState.TRIAL
            assert bench.decide()["slots"]["B"]["confirmed"] is False
            bench.stop_plant()
            f.reset()
            version, state = await_application(client)
            assert (version, state.running) == ("1.0.0+drive", "A")
            assert state.state == dids.RunState.ROLLED_BACK
            assert state.slot("B").tried and not state.slot("B").confirmed
        decision = bench.decide()
        assert (decision["rule"], decision["boot"], decision["rolled_back_from"]) == ("rollback", "A", "B")


def test_an_image_that_does_not_start_is_rolled_back_at_the_next_power_on(tmp_path: Path) -> None:
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        bench.power_on()
        with client_for(bench) as client:
            with pytest.raises((FlashError, PowerCut)):
                flasher_for(client, bench).update(images("probe_n1_exit"))
            assert bench.wait_exit(HANG_GUARD_S) == 3           # the image's own exit status
            assert "booting slot B (trial), version 1.1.0+probe-exits" in bench.log_text()
            bench.power_on()
            version, state = await_application(client)
            assert (version, state.running, state.state) == ("1.0.0+drive", "A", dids.RunState.ROLLED_BACK)
