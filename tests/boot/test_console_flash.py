"""The console's `flash IMAGE` (host/console_flash.py) against hdc-drive under hdc-boot on the
boot bench: it flashes through the console's own bus and notifier (the DriveClient keeps
working beside it), draws its progress, reports the new version from the drive itself and
waits for the confirm; a refused image leaves the old one running and fails the command."""
from __future__ import annotations

import io
from pathlib import Path

from hil.scenario import DEFAULT_SCENARIO
from host.connection import Connection
from host.console import Console, main
from host.flash import image

from .process_bench import DRIVE_ARGS, BootBench, image_path, write_factory


def _console(bench: BootBench, out: io.StringIO) -> Console:
    return Console(Connection(bench.connect(), "boot bench"), DEFAULT_SCENARIO, stdout=out)


def test_flash_from_the_console_updates_reports_and_confirms(tmp_path: Path) -> None:
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    out = io.StringIO()
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        bench.power_on()
        bench.start_plant()
        console = _console(bench, out)
        try:
            assert console.connect()
            console.onecmd(f"flash {image_path('drive_n1')}")
            assert not console.failed, out.getvalue()
            console.onecmd("status")             # the drive application answers the console again
        finally:
            console.close()
    text = out.getvalue()
    assert "drive: 1.0.0+drive, confirmed in slot A" in text, text
    assert "flash 100.0 %" in text                # the progress, a line per 10 % in a pipe
    assert "verified and installed in slot B" in text
    assert "running 1.1.0+drive from slot B" in text
    assert "confirmed: 1.1.0+drive in slot B" in text or "slot B, confirmed" in text
    assert "state IDLE" in text


def test_a_refused_image_fails_the_command_and_the_old_image_runs_on(tmp_path: Path) -> None:
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    bad = bytearray(image.read_images(image_path("drive_n1"))[1])
    bad[image.AREA + 100] ^= 0xFF                 # one payload byte: the hash no longer holds
    bad_file = tmp_path / "bad.hdcimg"
    bad_file.write_bytes(bytes(bad))
    out = io.StringIO()
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        bench.power_on()
        console = _console(bench, out)
        try:
            console.onecmd(f"flash {bad_file}")
        finally:
            console.close()
        assert console.failed
        assert bench.decide()["boot"] == "A"
        assert "programming session" not in bench.log_text()   # refused before the drive stopped
    text = out.getvalue()
    # refused on the host before anything was sent: the hash does not match the signed header
    assert "flash failed at preflight" in text and "SHA-256" in text, text


def test_hdcon_boot_flash_runs_the_loopback_drive_under_its_bootloader_and_flashes_it(
        tmp_path: Path, capfd) -> None:
    """`hdcon --interface loopback --boot-flash FILE`: a new flash file gets the factory image
    in slot A; `flash` updates the drive to slot B, which confirms itself; the next console on
    the same file boots the new image (what a power-on decides is read from the file)."""
    flash, store = tmp_path / "drive_flash.bin", tmp_path / "store.bin"
    base = ["--interface", "loopback", "--boot-flash", str(flash), "--store", str(store)]
    assert main([*base, "flash", str(image_path("drive_n1"))]) == 0
    captured = capfd.readouterr()
    out = captured.out + captured.err
    assert "loopback bench with bootloader" in captured.err      # the banner
    assert "drive: 1.0.0, confirmed in slot A" in out        # the factory image, from make
    assert "confirmed: 1.1.0+drive in slot B" in out, out
    decided = BootBench(flash, log=tmp_path / "decide.log").decide()
    assert decided["boot"] == "B", decided
    assert main([*base, "status"]) == 0                        # the new image answers
    assert "IDLE" in capfd.readouterr().out


def test_flash_on_the_in_process_loopback_says_how_to_get_a_bootloader(tmp_path: Path,
                                                                       capfd) -> None:
    assert main(["--interface", "loopback", "--store", str(tmp_path / "store.bin"),
                 "flash", str(image_path("drive_n1"))]) != 0
    err = capfd.readouterr()
    assert "--boot-flash FLASH_FILE" in err.out + err.err
