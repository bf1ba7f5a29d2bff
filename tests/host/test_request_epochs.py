"""Request numbers beyond the wire's bits (protocol/README.md, Request numbers): the client and
the drive keep the full number and its epoch goes into the CRC; a client that does not know the
drive's epoch is told STALE with the full number and resumes there, and after a drive reset
(epoch 0 again) a client further on gets back in by falling back to epoch 0."""
from __future__ import annotations

from host.parameters import by_name

from .test_request_numbers import _client, clients, drive  # noqa: F401


def _span(client, name: str) -> int:
    return 1 << (client.proto.message(name).get_signal_by_name("sequence").length + 4)


def _far_on(d, stream: int, number: int) -> None:
    """The drive as after `number` accepted requests of a stream (a long session)."""
    d.rx[stream].synced = True
    d.rx[stream].last_request = number
    d.rx[stream].last_counter = number & 0x0F


def test_a_new_client_resumes_in_the_drives_epoch(drive, clients) -> None:
    lib, d = drive.fw.lib, drive.drive
    client = _client(drive.handle)
    clients.append(client)
    span = _span(client, "PARAM_REQUEST")
    far = 3 * span + 200
    _far_on(d, lib.HDC_RX_PARAM, far)
    rho1 = by_name("rho1")
    assert client.write(rho1, 66.0) == 66.0               # STALE (epoch 0), then resumed
    assert float(d.cfg.sliding.rho[0]) == 66.0
    assert int(d.rx[lib.HDC_RX_PARAM].last_request) == far + 1
    assert client.read(rho1) == 66.0
    assert int(d.rx[lib.HDC_RX_PARAM].last_request) == far + 2


def test_commands_and_traces_in_a_later_epoch(drive, clients) -> None:
    lib, d = drive.fw.lib, drive.drive
    client = _client(drive.handle)
    clients.append(client)
    far_cmd = 2 * _span(client, "DRIVE_COMMAND") + 7
    far_trace = _span(client, "TRACE_READ") + 30
    _far_on(d, lib.HDC_RX_DRIVE_COMMAND, far_cmd)
    _far_on(d, lib.HDC_RX_TRACE_READ, far_trace)
    client.estop()
    client.command("CLEAR_FAULT")                         # numbered after drive_command_number
    assert int(d.state) == lib.HDC_DRIVE_IDLE
    assert int(d.rx[lib.HDC_RX_DRIVE_COMMAND].last_request) == far_cmd + 1
    client.trace_configure(["force_normal", "force_desired"])
    assert int(d.trace.channels) == 2
    assert int(d.rx[lib.HDC_RX_TRACE_READ].last_request) == far_trace + 1


def test_after_a_drive_reset_a_client_further_on_gets_back_in(drive, clients) -> None:
    lib, d = drive.fw.lib, drive.drive
    client = _client(drive.handle)
    clients.append(client)
    span = _span(client, "PARAM_REQUEST")
    _far_on(d, lib.HDC_RX_PARAM, 5 * span + 3)
    rho1 = by_name("rho1")
    assert client.write(rho1, 61.0) == 61.0
    assert client._next_number["PARAM_REQUEST"] >= 5 * span   # the client is in epoch 5
    assert lib.hdc_e2e_p02_rx_init(drive.fw.ffi.addressof(d.rx[lib.HDC_RX_PARAM])) == 0
    assert client.write(rho1, 62.0) == 62.0               # silence, then epoch 0: adopted
    assert float(d.cfg.sliding.rho[0]) == 62.0
    assert int(d.rx[lib.HDC_RX_PARAM].last_request) < span


def test_after_a_drive_reset_trace_requests_get_back_in(drive, clients) -> None:
    lib, d = drive.fw.lib, drive.drive
    client = _client(drive.handle)
    clients.append(client)
    _far_on(d, lib.HDC_RX_TRACE_READ, 2 * _span(client, "TRACE_READ") + 9)
    client.trace_configure(["force_normal"])
    assert lib.hdc_e2e_p02_rx_init(drive.fw.ffi.addressof(d.rx[lib.HDC_RX_TRACE_READ])) == 0
    client.trace_configure(["force_normal", "force_desired"])   # silence, resync at 0, again
    assert int(d.trace.channels) == 2
    assert int(d.rx[lib.HDC_RX_TRACE_READ].last_request) < _span(client, "TRACE_READ")
