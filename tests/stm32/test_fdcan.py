"""FDCAN driver (firmware/ports/stm32g474/fdcan.c) against the register-level fake: init
sequence and bit timing, acceptance filters, TX FIFO, RX FIFO 0 in the ISR, overruns,
bus-off and its recovery, error counters."""
from __future__ import annotations

import pytest

from .g4_fake import (CAN_E_ARG, CAN_E_BUS_OFF, CAN_E_FULL, CAN_E_TIMEOUT, CAN_OK, CCCR, ECR,
                      IE, ILE, ILS, IR, NBTP, RXGFC, TXBC, TXBCR, G4Fake, drive_rx_ids)

PROTOCOL_IDS = sorted(drive_rx_ids())
INIT, CCE, CSR = 1 << 0, 1 << 1, 1 << 4
DAR, FDOE, BRSE = 1 << 6, 1 << 8, 1 << 9
RF0N, RF0F, RF0L, EP, EW, BO = 1 << 0, 1 << 1, 1 << 2, 1 << 17, 1 << 18, 1 << 19
PSR_EP, PSR_EW, PSR_BO = 1 << 5, 1 << 6, 1 << 7
PROTECTED = {0x0C, 0x10, 0x14, 0x1C, 0x20, 0x28, 0x48, 0x80, 0x84, 0xC0}
TX_BUFFER_WORD = 0x278 // 4
STD_FILTER_WORD = 0


def nbtp_fields(v: int) -> tuple[int, int, int, int]:
    """(prescaler, tseg1, tseg2, sjw) in tq from an NBTP value (RM0440 44.4.8)."""
    return ((v >> 16) & 0x1FF) + 1, ((v >> 8) & 0xFF) + 1, (v & 0x7F) + 1, ((v >> 25) & 0x7F) + 1


def init(can: G4Fake, ids: list[int] = PROTOCOL_IDS) -> None:
    assert can.can_init(ids) == CAN_OK


def test_bit_timing_is_1_mbit_from_170_mhz(can: G4Fake) -> None:
    init(can)
    prescaler, tseg1, tseg2, sjw = nbtp_fields(can.reg(NBTP))
    tq_per_bit = 1 + tseg1 + tseg2
    assert prescaler * tq_per_bit == 170            # 170 MHz / 170 = 1 Mbit/s exactly
    assert 8 <= tq_per_bit <= 25                    # ISO 11898-1 range
    assert (prescaler, tseg1, tseg2, sjw) == (10, 13, 3, 3)
    assert abs((1 + tseg1) / tq_per_bit - 0.80) < 0.03   # sample point 82.4 %
    assert can.reg(NBTP) == 0x04090C02


def test_bit_timing_search(can: G4Fake) -> None:
    st, (prescaler, tseg1, tseg2, sjw) = can.timing(170_000_000, 500_000, 875)
    assert st == CAN_OK and prescaler * (1 + tseg1 + tseg2) == 340
    assert abs((1 + tseg1) / (1 + tseg1 + tseg2) - 0.875) < 0.04 and sjw == tseg2
    assert can.timing(170_000_000, 3_000_000, 800)[0] == CAN_E_ARG   # 56.67 cycles per bit
    assert can.timing(16_000_000, 4_000_000, 800)[0] == CAN_E_ARG    # 4 tq: too few
    assert can.timing(170_000_000, 1_000_000, 400)[0] == CAN_E_ARG   # sample point too early


def test_init_sequence(can: G4Fake) -> None:
    can.lib.fake_can_poke(CCCR, INIT | CSR | (1 << 3))   # left in clock-stop by a previous run
    can.lib.fake_can_set_init_lag(5)
    init(can)
    log = can.write_log()
    cccr_writes = [v for off, v in log if off == CCCR]
    assert cccr_writes[0] & CSR == 0                      # clock-stop released first
    first_cce = next(i for i, (off, v) in enumerate(log) if off == CCCR and v & CCE)
    first_init = next(i for i, (off, v) in enumerate(log) if off == CCCR and v & INIT)
    assert first_init <= first_cce
    protected = [i for i, (off, _) in enumerate(log) if off in PROTECTED]
    assert protected and all(first_cce < i for i in protected)
    assert cccr_writes[-1] & (INIT | CCE) == 0            # the last step leaves INIT
    assert can.fake_stat("protected_violations") == 0
    assert can.fake_stat("cce_refused") == 0
    assert can.fake_stat("ro_writes") == 0 and can.fake_stat("bad_access") == 0
    assert can.reg(CCCR) & (INIT | CCE | FDOE | BRSE | DAR) == 0   # on the bus, classic CAN
    assert can.reg(TXBC) & (1 << 24) == 0                 # TX FIFO, not queue
    assert can.reg(IE) & (RF0N | RF0F | RF0L | BO | EP | EW) == RF0N | RF0F | RF0L | BO | EP | EW
    assert can.reg(ILS) == 0 and can.reg(ILE) == 1
    # message RAM cleared beyond the filters (the fake starts it at 0xA5A5A5A5)
    assert all(can.ram(w) == 0 for w in range(0x70 // 4, 0x350 // 4))


def test_retransmission_can_be_disabled(can: G4Fake) -> None:
    assert can.can_init(PROTOCOL_IDS, disable_retransmission=True) == CAN_OK
    assert can.reg(CCCR) & DAR


def test_init_times_out_when_init_never_takes(can: G4Fake) -> None:
    can.lib.fake_can_poke(CCCR, 0)          # running, and the kernel clock is dead
    can.lib.fake_can_set_init_stuck(1)
    assert can.can_init(PROTOCOL_IDS) == CAN_E_TIMEOUT


def test_init_rejects_bad_arguments(can: G4Fake) -> None:
    assert can.can_init([]) == CAN_E_ARG
    assert can.can_init([0x800]) == CAN_E_ARG
    assert can.can_init(list(range(57))) == CAN_E_ARG     # more than 28 dual-ID elements


def test_filter_elements_hold_exactly_the_protocol_ids(can: G4Fake) -> None:
    init(can)
    g = can.reg(RXGFC)
    elements = (len(PROTOCOL_IDS) + 1) // 2
    assert (g >> 16) & 0x1F == elements and (g >> 24) & 0xF == 0
    assert (g >> 4) & 3 >= 2 and (g >> 2) & 3 >= 2       # non-matching std and ext: reject
    assert g & 3 == 3                                     # remote frames rejected
    assert g & (1 << 9) == 0                              # FIFO 0 blocking mode
    ids = set()
    for i in range(elements):
        e = can.ram(STD_FILTER_WORD + i)
        assert e >> 30 == 1 and (e >> 27) & 7 == 1        # dual ID, store in FIFO 0
        ids |= {(e >> 16) & 0x7FF, e & 0x7FF}
    assert ids == set(PROTOCOL_IDS)
    assert can.ram(STD_FILTER_WORD + elements) == 0       # no stray element after the list


def test_only_the_protocol_ids_get_through(can: G4Fake) -> None:
    init(can)
    accepted = set()
    for can_id in range(0x800):
        if can.push(can_id, b"\x01") == 0:
            accepted.add(can_id)
        can.lib.h_can_isr()
        can.receive_all()
    assert accepted == set(PROTOCOL_IDS)
    assert can.push(0x080, b"", xtd=True) == 2            # same number, extended: rejected
    assert can.push(0x080, b"", rtr=True) == 2            # remote frame: rejected


def test_transmit_writes_the_element_and_requests_it(can: G4Fake) -> None:
    init(can)
    assert can.send(0x180, bytes(range(1, 9))) == CAN_OK
    log = can.write_log()
    assert log[-1] == (0xCC, 1 << 0)                       # TXBAR, buffer of the put index
    assert can.ram(TX_BUFFER_WORD) == 0x180 << 18          # standard ID in T0[28:18]
    assert can.ram(TX_BUFFER_WORD + 1) == 8 << 16          # DLC 8, classic, no event
    assert can.pop_tx() == (0x180 << 18, 8 << 16, 0x04030201, 0x08070605)
    assert can.send(0x300, b"\xAA\xBB\xCC") == CAN_OK      # next put index, short frame
    assert can.pop_tx() == (0x300 << 18, 3 << 16, 0x00CCBBAA, 0)
    assert can.stat("tx_frames") == 2 and can.fake_stat("txbar_errors") == 0


def test_transmit_fifo_full_is_refused_and_counted(can: G4Fake) -> None:
    init(can)
    for k in range(3):
        assert can.send(0x180, bytes([k])) == CAN_OK
    assert can.lib.h_can_tx_free() == 0
    assert can.send(0x180, b"\x09") == CAN_E_FULL
    assert can.stat("tx_fifo_full") == 1 and can.fake_stat("txbar_errors") == 0
    sent = [can.pop_tx() for _ in range(3)]
    assert [s[2] for s in sent if s] == [0, 1, 2]          # in the order queued
    assert can.send(0x180, b"\x0A") == CAN_OK              # put index wrapped to 0
    assert can.pop_tx() == (0x180 << 18, 1 << 16, 0x0A, 0)


def test_transmit_validates_the_frame(can: G4Fake) -> None:
    init(can)
    assert can.send(0x800, b"") == CAN_E_ARG
    assert can.send(0x180, b"", dlc=9) == CAN_E_ARG
    assert can.pop_tx() is None


def test_receive_in_the_isr_with_acknowledgement(can: G4Fake) -> None:
    init(can)
    assert can.push(0x101, bytes(range(10, 18))) == 0
    assert can.push(0x080, b"\x05\x06\x07\x08") == 0
    assert can.receive() is None                           # nothing before the interrupt
    can.lib.h_can_isr()
    frames = can.receive_all()
    assert [(f.id, f.dlc, f.data) for f in frames] == [
        (0x101, 8, bytes(range(10, 18))), (0x080, 4, b"\x05\x06\x07\x08" + bytes(4))]
    assert can.fake_stat("rx_fill") == 0 and can.fake_stat("ack_errors") == 0
    assert can.reg(IR) & (RF0N | RF0F | RF0L) == 0         # flags cleared (write 1)
    assert can.stat("rx_frames") == 2


def test_fifo_full_then_overrun_is_counted(can: G4Fake) -> None:
    init(can)
    results = [can.push(0x101, bytes([k])) for k in range(4)]
    assert results == [0, 0, 0, 1]                         # the 4th is lost by the hardware
    can.lib.h_can_isr()
    assert can.stat("rx_fifo_lost") == 1 and can.stat("rx_fifo_full") == 1
    assert [f.data[0] for f in can.receive_all()] == [0, 1, 2]


def test_software_ring_overrun_is_counted(can: G4Fake) -> None:
    init(can)
    for k in range(20):                                    # the ring holds 15
        assert can.push(0x102, bytes([k])) == 0
        can.lib.h_can_isr()
    assert can.stat("rx_ring_overruns") == 5
    assert [f.data[0] for f in can.receive_all()] == list(range(15))
    assert can.fake_stat("rx_fill") == 0                   # the FIFO was acknowledged anyway


def test_bus_off_is_detected_and_recovered(can: G4Fake) -> None:
    init(can)
    assert can.send(0x180, b"\x01") == CAN_OK              # pending when the bus goes
    can.lib.fake_can_bus_off()
    can.lib.h_can_isr()
    assert can.stat("bus_off_events") == 1
    assert can.send(0x180, b"\x02") == CAN_E_BUS_OFF and can.stat("tx_bus_off_drops") == 1
    can.lib.h_can_service()
    can.lib.fake_can_settle()
    assert can.stat("bus_off") == 1 and can.stat("bus_off_recoveries") == 1
    assert can.fake_stat("recoveries_started") == 1
    assert can.reg(CCCR) & INIT == 0                       # INIT cleared: recovery runs
    assert can.fake_stat("tx_cancelled") == 1              # the stale frame never goes out
    assert any(off == TXBCR for off, _ in can.write_log())
    can.lib.h_can_service()                                # still bus-off: no second request
    assert can.stat("bus_off_recoveries") == 1
    assert can.lib.fake_can_recovery_done() == 1
    can.lib.h_can_isr()                                    # IR.BO again, now PSR.BO = 0
    can.lib.h_can_service()
    assert can.stat("bus_off_events") == 1 and can.stat("bus_off") == 0
    assert can.stat("recovering") == 0
    assert can.send(0x180, b"\x03") == CAN_OK
    can.lib.fake_can_bus_off()                             # a second episode counts again
    can.lib.h_can_isr()
    can.lib.h_can_service()
    can.lib.fake_can_settle()
    assert can.fake_stat("recoveries_started") == 2
    assert can.stat("bus_off_events") == 2 and can.stat("bus_off_recoveries") == 2


def test_error_counters_are_reported(can: G4Fake) -> None:
    init(can)
    can.lib.fake_can_set_errors(97, 12, 0, 5, PSR_EW | 3)   # warning level, last error: form
    can.lib.fake_can_poke(IR, EW)
    can.lib.h_can_isr()
    assert can.stat("warning_events") == 1
    can.lib.h_can_service()
    assert (can.stat("tec"), can.stat("rec"), can.stat("warning")) == (97, 12, 1)
    assert can.stat("error_passive") == 0 and can.stat("rx_error_passive") == 0
    assert can.stat("protocol_errors") == 5 and can.stat("last_error_code") == 3
    can.lib.h_can_service()                                 # CEL was cleared by the read
    assert can.stat("protocol_errors") == 5 and can.stat("last_error_code") == 3
    can.lib.fake_can_set_errors(140, 128 - 1, 1, 2, PSR_EP | PSR_EW | 7)
    can.lib.fake_can_poke(IR, EP)
    can.lib.h_can_isr()
    can.lib.h_can_service()
    assert can.stat("error_passive_events") == 1 and can.stat("error_passive") == 1
    assert can.stat("rx_error_passive") == 1 and can.stat("protocol_errors") == 7
    assert (can.stat("tec"), can.stat("rec")) == (140, 127)


@pytest.mark.parametrize("lag", [0, 1, 50])
def test_init_handshake_lags(can: G4Fake, lag: int) -> None:
    can.lib.fake_can_set_init_lag(lag)
    init(can)
    assert can.fake_stat("protected_violations") == 0
