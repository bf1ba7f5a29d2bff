"""drive_port.c, the drive application on the port, run natively on the FDCAN and flash
fakes: the filter list is what the drive handles, the drive boots from the (empty) store,
and the loop reports a completed control cycle (the watchdog feed) only when one happened."""
from __future__ import annotations

from .g4_fake import G4Fake, Wwdg, drive_rx_ids

DRIVE_STATUS = 0x300
HEARTBEAT_PERIODS = 100   # HDC_DRIVE_HEARTBEAT_PERIODS (drive.h)
IDLE = 0


def test_filter_list_is_what_the_drive_handles(port: G4Fake) -> None:
    ids = []
    i = 0
    while (v := port.lib.h_port_rx_id(i)) != 0xFFFFFFFF:
        ids.append(int(v))
        i += 1
    assert sorted(ids) == sorted(drive_rx_ids()) and len(ids) == len(set(ids))


def test_boot_and_timer_period(port: G4Fake) -> None:
    port.can_reset()
    assert port.lib.h_port_init(0) == 0
    assert port.lib.h_port_state() == IDLE           # booted (empty store: defaults)
    assert port.lib.h_port_joint_period_us() == 1000  # paper defaults: Ts 10 ms / 10
    assert port.lib.h_port_timer_us() == 1500         # SYNC watchdog: 1.5 periods
    port.can_reset()
    assert port.lib.h_port_init(1) == 0
    assert port.lib.h_port_timer_us() == 1000         # master: the period itself


def test_watchdog_is_fed_only_when_a_cycle_completes(port: G4Fake) -> None:
    port.can_reset()
    assert port.lib.h_port_init(0) == 0
    assert [port.lib.h_port_poll() for _ in range(50)] == [0] * 50   # nothing happened
    assert port.push(0x020, b"\x00\x00\x00\x00\x00") == 0            # a (bad) command frame
    port.lib.h_can_isr()
    assert port.lib.h_port_poll() == 0                               # handled, not a cycle
    port.lib.h_port_tick()                                           # 1.5 periods, no SYNC
    assert port.lib.h_port_poll() == 1                               # sync timeout handled
    assert port.lib.h_port_poll() == 0


def test_idle_heartbeat_reaches_the_tx_fifo(port: G4Fake) -> None:
    """No cycle master: every 1.5 periods a SYNC timeout, each one refreshes the WWDG."""
    port.can_reset()
    assert port.lib.h_port_init(0) == 0
    wd = Wwdg(port)
    sent = []
    for _ in range(HEARTBEAT_PERIODS + 1):
        wd.advance_us(1500)
        port.lib.h_port_tick()
        assert port.lib.h_port_poll() == 1
        while (t := port.pop_tx()) is not None:
            sent.append(t)
    ids = [t0 >> 18 for t0, *_ in sent]
    assert DRIVE_STATUS in ids
    assert wd.resets == 0 and port.lib.h_port_stat(b"refreshed") == HEARTBEAT_PERIODS + 1
    assert all(t1 >> 16 & 0xF == 8 for _, t1, _, _ in sent)
