"""8251A: mode/command words, status bits, real character timing, RX IRQ."""
import pytest

from scara86.emulator.board import PIT_CLK
from scara86.emulator.chips.i8251 import OE, RXRDY, TXEMPTY, TXRDY, I8251
from scara86.emulator.clock import MASTER_HZ, Clock

DIV = 130                      # the board's divisor: 1.25 MHz / 130 = 9615 baud, x1


def usart(mode=0x4D):
    clock = Clock()
    u = I8251(clock, lambda: DIV * PIT_CLK.ticks)
    for v in (0, 0, 0, 0x40, mode, 0x37):     # the data sheet's safe reset, mode, command
        u.write(1, v)
    return clock, u


def run(clock, ticks):
    clock.fire_due(clock.now + ticks)


def test_status_after_reset_and_mode():
    clock, u = usart()
    st = u.read(1)
    assert st & TXRDY and st & TXEMPTY and not st & RXRDY
    assert u.factor == 1 and u.bits_per_char == 10


def test_character_takes_its_real_time():
    clock, u = usart()
    sent = []
    u.on_tx = lambda b: sent.append((b, clock.now))
    u.write(0, 0x41)
    st = u.read(1)
    assert st & TXRDY and not st & TXEMPTY   # buffer moved to the shift register
    run(clock, MASTER_HZ)
    (byte, t), = sent
    assert byte == 0x41
    assert t / MASTER_HZ == pytest.approx(10 / 9615.4, rel=1e-4)   # 1.04 ms
    assert u.read(1) & TXEMPTY


def test_back_to_back_transmission_is_paced():
    clock, u = usart()
    times = []
    u.on_tx = lambda b: times.append(clock.now)
    u.write(0, 1)
    u.write(0, 2)                      # into the buffer while the first shifts out
    assert not u.read(1) & TXRDY       # both full now
    run(clock, MASTER_HZ)
    assert len(times) == 2 and times[1] == 2 * times[0]


def test_x16_and_two_stop_bits_change_the_timing():
    clock, u = usart(mode=0xCE)        # x16, 8 bits, 2 stop bits
    assert u.factor == 16 and u.bits_per_char == 11
    assert u.char_ticks() == 16 * 11 * DIV * PIT_CLK.ticks


def test_receive_sets_rxrdy_and_raises_the_pin():
    clock, u = usart()
    pin = []
    u.on_rxrdy = pin.append
    u.receive(b"A")
    assert not u.read(1) & RXRDY       # still on the wire
    run(clock, MASTER_HZ)
    assert u.read(1) & RXRDY and pin == [True]
    assert u.read(0) == 0x41
    assert not u.read(1) & RXRDY and pin == [True, False]


def test_overrun_when_not_read_and_error_reset():
    clock, u = usart()
    u.receive(b"AB")
    run(clock, MASTER_HZ)
    assert u.read(1) & OE
    assert u.read(0) == 0x42           # the later character overwrote the first
    u.write(1, 0x37)                   # command with ER
    assert not u.read(1) & OE


def test_receiver_disabled_ignores_the_line():
    clock, u = usart()
    u.write(1, 0x21)                   # TxEN and RTS: no RxE
    u.receive(b"A")
    run(clock, MASTER_HZ)
    assert not u.read(1) & RXRDY


def test_transmitter_waits_for_txen():
    clock, u = usart()
    sent = []
    u.on_tx = sent.append
    u.write(1, 0x04)                   # RxE only
    u.write(0, 0x55)
    run(clock, MASTER_HZ)
    assert sent == []
    u.write(1, 0x05)
    run(clock, MASTER_HZ)
    assert sent == [0x55]


def test_internal_reset_returns_to_mode_expected():
    clock, u = usart()
    u.write(1, 0x40)
    assert u.expect_mode
    u.write(1, 0x4E)
    assert u.factor == 16


def test_seven_bit_characters_are_masked():
    clock, u = usart(mode=0x49)        # 7 data bits
    sent = []
    u.on_tx = sent.append
    u.write(0, 0xC1)
    run(clock, MASTER_HZ)
    assert sent == [0x41]


def test_no_baud_clock_is_a_clear_error():
    clock = Clock()
    u = I8251(clock, lambda: None)
    for v in (0x4D, 0x37):
        u.write(1, v)
    with pytest.raises(RuntimeError, match="no baud clock"):
        u.write(0, 0x41)


def test_the_far_end_sends_only_while_rts_is_on():
    clock, u = usart()                 # (command 37h: RTS on)
    u.write(1, 0x17)                   # RTS off
    u.receive(b"AB")
    run(clock, MASTER_HZ // 100)
    assert not u.read(1) & RXRDY and not u.line_idle      # held at the far end
    u.write(1, 0x37)                   # RTS on again
    run(clock, MASTER_HZ // 100)
    assert u.read(1) & RXRDY and u.line_idle
