"""Acceptance 1 over real SocketCAN (vcan0; `make hil-vcan` runs it in a VM where this kernel
has none): hdc-boot runs the factory's drive N from its flash file on vcan0, the plant node is
the cycle master, and `hdcon flash` (typed into tmux, so the progress bar is what a person sees)
updates the running drive to N+1 with udsoncan. The drive reboots into N+1, reports it, confirms
it after 1000 SYNCs, the paper task then runs on it, and an ECU reset boots N+1 again.

The second test is the cross-check of the drive's ISO-TP framing by an implementation that is
not python can-isotp: the kernel's can-isotp module (udsoncan's IsoTPSocketConnection, padding
0xAA checked on reception: the kernel refuses wrong padding and a wrong sequence number), for
the DIDs and a whole download; and candump's record of the session, frame by frame."""
from __future__ import annotations

import re
import socket
from pathlib import Path

import can
import pytest

from hil.bench.boot_bench import BOOT_BINARY
from hil.bench.vcan import Candump
from host.flash import dids, keys, uds_link
from host.flash.flasher import Flasher
from protocol.dbc import load_database
from tests.boot.process_bench import image_path, images, write_factory
from tests.console.tmux_console import TmuxConsole, console_env_ok
from tests.vcan.node_process import NodeProcess, await_frame, plant_node

SLOW = 10.0   # the VM runs Python about ten times slower than the host
DRIVE_ARGS = ["--sync-watchdog-ms", "0"]
TORQUE_CMD_ID = load_database().get_message_by_name("TORQUE_CMD").frame_id


def _boot(channel: str, flash: Path, log: Path, extra: list[str]) -> NodeProcess:
    return NodeProcess([str(BOOT_BINARY), "--interface", channel, "--flash", str(flash), "--",
                    *DRIVE_ARGS, *extra], log)


def test_hdcon_flash_updates_the_running_drive_from_n_to_n1_over_vcan(channel: str,
                                                                      tmp_path: Path) -> None:
    why = console_env_ok()
    if why:
        pytest.fail(f"the vcan flash session cannot run: {why}")
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    n1 = image_path("drive_n1")
    procs = {"boot": _boot(channel, flash, tmp_path / "boot.log",
                           ["--store", str(tmp_path / "store.bin")])}
    procs["plant"] = plant_node(channel, tmp_path / "plant.log")
    await_frame(channel, TORQUE_CMD_ID, procs)   # the plant's Python starts slowly in the VM
    console = TmuxConsole(["--interface", "socketcan", "--channel", channel], tmp_path / "home",
                          slow=SLOW)
    try:
        console.wait_for(r"connected: socketcan vcan\d+; drive IDLE", 30)
        out = console.command(f"flash {n1}", r"confirmed: 1\.1\.0\+drive in slot B|flash failed.*",
                              600)
        assert "flash failed" not in out, out
        print(f"hdcon flash over {channel}: " + " ".join(
            re.findall(r"\(\d+ blocks, [\d,]+ B, [\d.]+ s\)", out)))
        assert "drive: 1.0.0+drive, confirmed in slot A" in out, out
        assert "flash [" in out and "100.0 %" in out, out            # the progress bar
        assert "verified and installed in slot B" in out, out
        assert re.search(r"running 1\.1\.0\+drive from slot B, (trial|confirmed)", out), out
        # the paper task on the new image: the dead-beat force step settles in 3 samples
        out = console.command(f"run --record {tmp_path / 'paper.asc'}", r"faults seen", 240)
        assert "completed" in out, out
        assert re.search(r"seg 1 force settle \[samples\]\s+3\b", out), out
        console.send("quit")
        console.wait_for(r"CONSOLE-EXITED 0", 30)
        # an ECU reset (the drive is IDLE again) boots N+1, confirmed, once more
        bus = can.Bus(interface="socketcan", channel=channel)
        try:
            with uds_link.open_client(bus) as client:
                f = Flasher(client, attach_timeout_s=120.0)
                f.reset()
                version, state = f.await_image("B", "1.1.0+drive")
                assert (version, state.state) == ("1.1.0+drive", dids.RunState.CONFIRMED)
        finally:
            bus.shutdown()
        assert procs["boot"].proc.poll() is None          # one process: execs, never an exit
    finally:
        console.close()
        for p in procs.values():
            p.stop()
        for name in ("boot.log", "plant.log"):       # shown by pytest when the test fails
            print(f"--- {name}\n{(tmp_path / name).read_text()[-4000:]}")
    log = (tmp_path / "boot.log").read_text()
    assert "booting slot B (trial), version 1.1.0+drive" in log
    assert "confirmed the image in slot B (mark written)" in log


def isotp_frame_problems(frames: list[can.Message], can_id: int) -> tuple[int, list[str]]:
    """The drive's frames on `can_id`: every one DLC 8 with 0xAA after what its PCI carries;
    each multi-frame message's CFs numbered 1..15, 0, ... in order and of the announced length.
    Returns (messages, problems)."""
    problems: list[str] = []
    messages = left = sn = 0
    for m in (f for f in frames if f.arbitration_id == can_id):
        d = bytes(m.data)
        if m.dlc != 8:
            problems.append(f"DLC {m.dlc}: {d.hex()}")
            continue
        kind = d[0] >> 4
        if kind == 0:                                     # single frame
            used = 1 + (d[0] & 0x0F)
            messages += 1
        elif kind == 1:                                   # first frame
            left, sn, used = (((d[0] & 0x0F) << 8) | d[1]) - 6, 1, 8
        elif kind == 2:                                   # consecutive frame
            if (d[0] & 0x0F) != sn or left <= 0:
                problems.append(f"CF with SN {d[0] & 0x0F}, expected {sn} ({left} bytes left)")
            take = min(7, left)
            left -= take
            sn = (sn + 1) & 0x0F
            used = 1 + take
            messages += left == 0
        elif kind == 3:                                   # flow control
            used = 3
        else:
            problems.append(f"no ISO-TP PCI: {d.hex()}")
            continue
        if any(b != 0xAA for b in d[used:]):
            problems.append(f"padding is not 0xAA: {d.hex()}")
    return messages, problems


def test_the_kernel_isotp_talks_to_the_drive_and_its_frames_are_well_formed(channel: str,
                                                                           tmp_path: Path) -> None:
    if not hasattr(socket, "CAN_ISOTP"):
        pytest.fail("this Python has no socket.CAN_ISOTP (3.7+ on Linux)")
    try:
        uds_link.kernel_socket().close()
    except (ConnectionError, OSError) as e:
        pytest.fail(f"no kernel ISO-TP here ({e}): `sudo modprobe can-isotp` (hil/bench/vm.py "
                    "loads it in the VM)")
    flash = tmp_path / "flash.bin"
    write_factory(flash, "probe_n")
    boot = _boot(channel, flash, tmp_path / "boot.log", [])
    service = keys.load_private(keys.DEV_KEYS / "service.pem")
    try:
        with Candump(channel, tmp_path) as dump:
            with uds_link.open_socket_client(channel, service_key=service) as client:
                f = Flasher(client, attach_timeout_s=120.0)
                before = f.identify()
                assert (before.version, before.boot_state.running) == ("1.0.0+probe", "A")
                result = f.update(images("probe_n1"), wait_confirmed_s=120.0)
        assert (result.version_after, result.slot, result.confirmed) == ("1.1.0+probe", "B", True)
        print(f"kernel ISO-TP update: {result.blocks} blocks, {result.bytes_sent} B, "
              f"{result.seconds:.1f} s")
    finally:
        boot.stop()
        print(f"--- boot.log\n{(tmp_path / 'boot.log').read_text()[-4000:]}")
    assert dump.path is not None
    frames = sorted(can.LogReader(str(dump.path)), key=lambda m: m.timestamp)
    messages, problems = isotp_frame_problems(frames, 0x7E8)
    assert not problems, problems[:10]
    # every TransferData answered, and the rest of the session (DIDs, session, unlock, erase,
    # download, exit, check, reset, the new image's DIDs)
    assert messages >= result.blocks + 10
    assert sum(1 for m in frames if m.arbitration_id == 0x7E0) > result.bytes_sent // 7
