"""AUTOSAR E2E profile 2 on the host: the CRC, the sender (counter + CRC) and the receiver
check, with the same rules and status numbers as firmware/protocol/e2e_p02.h.

The CRC is AUTOSAR's CRC8H2F (polynomial 0x2F, initial value and final XOR 0xFF, not
reflected) over bytes 1..DLC-1 of the frame and then the data ID of the frame's counter. It is
table-driven (one 256-entry table built at import): one lookup per byte instead of crccheck's
bit loop, which was most of the host's time per frame. tests/protocol/test_fast_codec.py checks
it against cantools.autosar.end_to_end.compute_profile2_crc for every length and data ID.

Two kinds of stream hold more than the 4-bit counter can (protocol/README.md): request streams
(a request number, its epoch XORed into the data ID) and cycle-bound streams, whose frames
carry their joint cycle n: the counter is n mod 16 and the data ID is XORed with the cycle's
epoch (n // 16) mod 250 (`cycle_fold`). A node's cycle-bound senders and receivers share one
`CycleClock`: the cycle whose frames it sends and expects now.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import IntEnum

from protocol.dbc import COUNTER_RANGE, SYNC_MODULUS, E2EConfig, EncodeError

CRC8H2F_POLYNOMIAL = 0x2F


def _crc8h2f_table(polynomial: int) -> tuple[int, ...]:
    """table[i] = the CRC register after shifting byte i through it (MSB first)."""
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ polynomial) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


CRC8H2F_TABLE = _crc8h2f_table(CRC8H2F_POLYNOMIAL)


def profile2_crc(body: Iterable[int], data_id: int) -> int:
    """CRC8H2F over `body` (bytes 1..DLC-1 of a frame) followed by `data_id`."""
    table = CRC8H2F_TABLE
    crc = 0xFF
    for byte in body:
        crc = table[crc ^ byte]
    return table[crc ^ data_id] ^ 0xFF


def compute_profile2_crc(payload: bytes | bytearray, data_id: int) -> int | None:
    """The profile-2 CRC of a whole frame (byte 0 is skipped); None below 2 bytes, as cantools."""
    if len(payload) < 2:
        return None
    return profile2_crc(payload[1:], data_id)


def check_profile2_crc(payload: bytes | bytearray, data_id: int) -> bool:
    """True when byte 0 of `payload` is its profile-2 CRC under `data_id`."""
    table = CRC8H2F_TABLE  # profile2_crc inlined: one call less per received frame
    crc = 0xFF
    for byte in payload[1:]:
        crc = table[crc ^ byte]
    return len(payload) >= 2 and table[crc ^ data_id] ^ 0xFF == payload[0]


class E2EStatus(IntEnum):
    """Result of an E2E check; the values equal hdc_e2e_status_t in e2e_p02.h."""

    OK = 0
    OK_SOME_LOST = 1
    INITIAL = 2
    NO_NEW_DATA = 3
    WRONG_CRC = 4
    REPEATED = 5
    WRONG_SEQUENCE = 6
    BAD_LENGTH = 7
    BAD_ARGUMENT = 8

    @property
    def usable(self) -> bool:
        """True when the frame may be used (the same rule as hdc_e2e_status_usable)."""
        return self in _USABLE

    @property
    def is_error(self) -> bool:
        return self in _ERRORS


# Sets, not tuples of E2EStatus.X written in the properties: each member lookup on an enum
# class costs ~0.1 us and the receiver asks is_error for every frame.
_USABLE = frozenset({E2EStatus.OK, E2EStatus.OK_SOME_LOST, E2EStatus.INITIAL})
_ERRORS = frozenset({E2EStatus.WRONG_CRC, E2EStatus.REPEATED, E2EStatus.WRONG_SEQUENCE,
                     E2EStatus.BAD_LENGTH, E2EStatus.BAD_ARGUMENT})
# the statuses as module constants for the per-frame check (an enum attribute lookup costs more
# than the rest of a good frame's check)
_OK, _OK_SOME_LOST, _INITIAL = E2EStatus.OK, E2EStatus.OK_SOME_LOST, E2EStatus.INITIAL
_REPEATED, _WRONG_SEQUENCE = E2EStatus.REPEATED, E2EStatus.WRONG_SEQUENCE
_WRONG_CRC, _BAD_LENGTH = E2EStatus.WRONG_CRC, E2EStatus.BAD_LENGTH


# The full request number both ends keep (firmware/protocol/e2e_p02.h): modulo 2^24, exact
# in a float; its bits above the wire's (sequence * 16 + counter) are the epoch.
REQUEST_NUMBER_BITS = 24


def request_epoch_xor(config: E2EConfig, number: int) -> int:
    """The data ID XOR of a full request number: the low byte of its epoch."""
    return ((number % (1 << REQUEST_NUMBER_BITS)) >> (config.sequence_bits + 4)) & 0xFF


# Cycle-bound streams (firmware/protocol/e2e_p02.h): the joint cycle n counts modulo the SYNC
# count's 60000; its epoch n // 16 (0 .. 3749) is folded into the data ID modulo 250, a
# divisor of 3750, so the fold repeats every 4000 cycles, across the count's wrap too.
CYCLE_MODULUS = SYNC_MODULUS
CYCLE_EPOCHS = 250
_HALF = CYCLE_MODULUS // 2


def cycle_fold(cycle: int) -> int:
    """The data ID XOR of a cycle-bound frame of joint cycle `cycle`: (cycle // 16) mod 250;
    0 for cycles 0..15, so those frames carry the plain profile-2 CRC."""
    return (cycle >> 4) % CYCLE_EPOCHS


def cycle_offset(cycle: int, reference: int) -> int:
    """cycle - reference on the 60000-cycle count, in (-30000, 30000]."""
    d = (cycle - reference) % CYCLE_MODULUS
    return d - CYCLE_MODULUS if d > _HALF else d


@dataclass
class CycleClock:
    """The joint cycle whose cycle-bound frames a node sends and expects now (0 ..
    CYCLE_MODULUS - 1); one per node, shared by its senders and receivers."""

    cycle: int = 0

    def set(self, cycle: int) -> None:
        if isinstance(cycle, bool) or not isinstance(cycle, int) \
                or not 0 <= cycle < CYCLE_MODULUS:
            raise EncodeError(f"a joint cycle is a whole number in 0..{CYCLE_MODULUS - 1}, "
                              f"got {cycle!r}")
        self.cycle = cycle


@dataclass
class E2ESender:
    """Sender state of one message: the counter the next frame carries (a cycle-bound
    message: the clock's cycle)."""

    config: E2EConfig
    counter: int = 0
    # request streams: the low byte of the next frame's epoch (its request number's bits
    # above the wire's), XORed into the data ID; 0 is the plain profile-2 CRC
    id_xor: int = 0
    clock: CycleClock = field(default_factory=CycleClock)

    def request_number(self, number: int) -> int:
        """Set up the next frame for the full request number `number`: its counter and epoch;
        returns the frame's `sequence` signal."""
        bits = self.config.sequence_bits
        if bits == 0:
            raise EncodeError("this message carries no request number")
        number %= 1 << REQUEST_NUMBER_BITS
        self.counter = number & 0x0F
        self.id_xor = request_epoch_xor(self.config, number)
        return (number >> 4) & ((1 << bits) - 1)

    def protect(self, payload: bytes) -> bytes:
        """Write the counter into byte 1 and the profile-2 CRC into byte 0; a cycle-bound
        message takes the clock's cycle n: counter n mod 16, n itself where the frame carries
        it, the CRC with n's epoch."""
        config = self.config
        if len(payload) != config.length:
            raise EncodeError(f"payload has {len(payload)} bytes, the frame has "
                              f"{config.length}")
        frame = bytearray(payload)
        if config.cycle_bound:
            n = self.clock.cycle
            frame[1] = (frame[1] & 0xF0) | (n & 0x0F)
            if config.cycle_stamp_byte:
                frame[config.cycle_stamp_byte:config.cycle_stamp_byte + 2] = n.to_bytes(2, "little")
            frame[0] = profile2_crc(frame[1:], config.data_ids[n & 0x0F] ^ cycle_fold(n))
            return bytes(frame)
        frame[1] = (frame[1] & 0xF0) | self.counter
        frame[0] = profile2_crc(frame[1:], config.data_ids[self.counter] ^ self.id_xor)
        self.counter = (self.counter + 1) % COUNTER_RANGE
        return bytes(frame)


@dataclass
class E2EReceiver:
    """Receiver state of one message stream (the same rules as hdc_e2e_p02_check)."""

    config: E2EConfig
    synced: bool = False
    last_counter: int = 0
    last_request: int = 0  # request streams: number of the last accepted frame; cycle-bound: its cycle
    last_status: E2EStatus = E2EStatus.NO_NEW_DATA
    error_count: int = 0
    lost_count: int = 0
    status_count: Counter[E2EStatus] = field(default_factory=Counter)

    def _record(self, status: E2EStatus) -> E2EStatus:
        self.status_count[status] += 1
        if status in _ERRORS:
            self.error_count += 1
        self.last_status = status
        return status

    def no_new_data(self) -> E2EStatus:
        return self._record(E2EStatus.NO_NEW_DATA)

    clock: CycleClock = field(default_factory=CycleClock)

    def check(self, payload: bytes) -> E2EStatus:
        config = self.config
        if config.cycle_bound:
            return self.check_cycle(payload, self.clock.cycle)
        if len(payload) != config.length:
            return self._record(_BAD_LENGTH)
        counter = payload[1] & 0x0F
        if not check_profile2_crc(payload, config.data_ids[counter]):
            return self._record(_WRONG_CRC)
        if not self.synced:
            self.synced, self.last_counter = True, counter
            return self._record(_INITIAL)
        delta = (counter - self.last_counter) % COUNTER_RANGE
        if delta == 0:
            return self._record(_REPEATED)
        self.last_counter = counter  # in range: accepted; too far: re-anchor (as the C side)
        if delta == 1:
            return self._record(_OK)
        if delta <= config.max_delta_counter:
            self.lost_count += delta - 1
            return self._record(_OK_SOME_LOST)
        return self._record(_WRONG_SEQUENCE)

    def check_request(self, payload: bytes, sequence: int) -> E2EStatus:
        """A frame of a request stream (hdc_e2e_p02_check_request): its wire number
        sequence * 16 + counter names the full number n = last + d (d the step modulo the
        wire's span), whose epoch is in the CRC; n must be newer than the last accepted one by
        1 .. max_delta_sequence. An earlier or far frame, or one whose CRC holds only for the
        previous wrap's epoch or epoch 0, is WRONG_SEQUENCE and never re-anchors."""
        config = self.config
        bits = config.sequence_bits
        if bits == 0 or not 0 <= sequence < 1 << bits:
            return self._record(E2EStatus.BAD_ARGUMENT)
        if len(payload) != config.length:
            return self._record(E2EStatus.BAD_LENGTH)
        counter = payload[1] & 0x0F
        data_id = config.data_ids[counter]
        wire = sequence << 4 | counter
        mask = (1 << REQUEST_NUMBER_BITS) - 1
        if not self.synced:
            if not check_profile2_crc(payload, data_id):
                return self._record(E2EStatus.WRONG_CRC)
            self.synced, self.last_request, self.last_counter = True, wire, counter
            return self._record(E2EStatus.INITIAL)
        span = 1 << (bits + 4)
        delta = (wire - self.last_request) % span
        ahead = (self.last_request + delta) & mask
        if not check_profile2_crc(payload, data_id ^ request_epoch_xor(config, ahead)):
            behind = (ahead - span) & mask
            stale = (check_profile2_crc(payload, data_id ^ request_epoch_xor(config, behind))
                     or check_profile2_crc(payload, data_id))
            return self._record(E2EStatus.WRONG_SEQUENCE if stale else E2EStatus.WRONG_CRC)
        if delta == 0:
            return self._record(E2EStatus.REPEATED)
        if delta > config.max_delta_sequence:
            return self._record(E2EStatus.WRONG_SEQUENCE)
        self.last_request, self.last_counter = ahead, counter
        if delta == 1:
            return self._record(E2EStatus.OK)
        self.lost_count += delta - 1
        return self._record(E2EStatus.OK_SOME_LOST)

    def check_cycle(self, payload: bytes, cycle: int) -> E2EStatus:
        """A frame of a cycle-bound stream (hdc_e2e_p02_check_cycle), `cycle` the receiver's
        cycle r (which must not go back). The frame's cycle n is the one it carries, or the n
        its counter names in the window r - cycle_late .. r + cycle_ahead; its CRC must hold
        with n's epoch. In the window and newer than the last accepted frame: OK (INITIAL the
        first); the same n: REPEATED; older, or out of the window with a CRC that holds for n or
        for n - 16 (a late frame, a replay from 16 cycles back): WRONG_SEQUENCE; else
        WRONG_CRC. Nothing but an accepted frame moves the reference."""
        config = self.config
        if not config.cycle_bound or isinstance(cycle, bool) or not 0 <= cycle < CYCLE_MODULUS:
            return self._record(E2EStatus.BAD_ARGUMENT)
        if len(payload) != config.length:
            return self._record(_BAD_LENGTH)
        counter = payload[1] & 0x0F
        data_id = config.data_ids[counter]
        ahead, late, at = config.cycle_ahead, config.cycle_late, config.cycle_stamp_byte
        if at:
            n = payload[at] | payload[at + 1] << 8
            if n >= CYCLE_MODULUS or n & 0x0F != counter \
                    or not check_profile2_crc(payload, data_id ^ cycle_fold(n)):
                return self._record(_WRONG_CRC)
            offset = cycle_offset(n, cycle)
            if not -late <= offset <= ahead:
                return self._record(_WRONG_SEQUENCE)
        else:
            base = (cycle - late) % CYCLE_MODULUS
            step = (counter - base) & 0x0F
            n = (base + step) % CYCLE_MODULUS
            older = (n - COUNTER_RANGE) % CYCLE_MODULUS
            if step > late + ahead or not check_profile2_crc(payload, data_id ^ cycle_fold(n)):
                stale = check_profile2_crc(payload, data_id ^ cycle_fold(older)) or (
                    step > late + ahead and check_profile2_crc(payload, data_id ^ cycle_fold(n)))
                return self._record(_WRONG_SEQUENCE if stale else _WRONG_CRC)
            offset = step - late
        if self.synced:
            last = cycle_offset(self.last_request, cycle)
            # beyond the window ahead: accepted before the count moved on by half a wrap
            if last <= ahead and offset <= last:
                return self._record(_REPEATED if offset == last else _WRONG_SEQUENCE)
            status = _OK
        else:
            self.synced, status = True, _INITIAL
        self.last_request, self.last_counter = n, counter
        return self._record(status)


class E2EState(IntEnum):
    """State of the E2E state machine; the values equal hdc_e2e_sm_state_t."""

    NODATA = 0
    INIT = 1
    VALID = 2
    INVALID = 3


@dataclass
class E2EStateMachine:
    """AUTOSAR E2E_SMCheck over a window of check results (the same rules as
    hdc_e2e_sm_check): usable statuses count as ok, WRONG_CRC/BAD_LENGTH/BAD_ARGUMENT as
    errors, the rest as neither."""

    config: E2EConfig
    state: E2EState = E2EState.NODATA
    window: list[int] = field(default_factory=list)   # 1 ok, 2 error, 0 neither

    def check(self, status: E2EStatus) -> E2EState:
        (size, min_ok_init, max_err_init, min_ok_valid, max_err_valid, min_ok_invalid,
         max_err_invalid) = self.config.state_machine
        if size == 0:
            raise ValueError("this message has no E2E state machine (E2E_WindowSize 0)")
        if self.state == E2EState.NODATA:
            if status == E2EStatus.NO_NEW_DATA:
                return self.state
            self.state = E2EState.INIT
        self.window = (self.window + [1 if status.usable else 2 if status in (
            E2EStatus.WRONG_CRC, E2EStatus.BAD_LENGTH, E2EStatus.BAD_ARGUMENT) else 0])[-size:]
        ok, errors = self.window.count(1), self.window.count(2)
        if self.state == E2EState.INIT:
            if errors <= max_err_init and ok >= min_ok_init:
                self.state = E2EState.VALID
            elif errors > max_err_init:
                self.state = E2EState.INVALID
        elif self.state == E2EState.VALID:
            if errors > max_err_valid or ok < min_ok_valid:
                self.state = E2EState.INVALID
        elif errors <= max_err_invalid and ok >= min_ok_invalid:
            self.state = E2EState.VALID
        return self.state
