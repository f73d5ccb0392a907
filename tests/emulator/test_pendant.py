"""The teach pendant's host model: key bytes on the serial line as
docs/pendant.md has them (held jog keys repeated, then released), and the
display's frames decoded, bad ones counted and ignored."""
import pytest

from scara86.emulator import board as B
from scara86.emulator.chips.i8251 import I8251
from scara86.emulator.clock import MASTER_HZ, Clock
from scara86.emulator.pendant import Pendant, PendantError, key_code

PERIOD = MASTER_HZ // 9600          # a stand-in baud clock: 9600 bits a second, x1


def line():
    clock = Clock()
    usart = I8251(clock, lambda: PERIOD, "pendant")
    usart.write_control(0x4D)                       # async x1, 8N1
    usart.write_control(0x37)                       # TxEN, RxE
    got = []
    usart.on_rxrdy = lambda level: level and got.append((clock.now, usart.read_data()))
    return clock, usart, Pendant(clock, usart), got


def run(clock, seconds):
    end = clock.now + round(seconds * MASTER_HZ)
    while (t := clock.next_time()) is not None and t <= end:
        clock.now = t
        clock.fire_due(t)
    clock.now = end


def test_a_tap_is_one_byte_and_a_jog_tap_a_press_and_its_release():
    clock, usart, pendant, got = line()
    pendant.tap("record")
    pendant.tap("+")
    run(clock, 0.01)
    assert [b for _, b in got] == [key_code("RECORD"), key_code("+"), key_code("+") | B.PENDANT_RELEASE]


def test_a_held_jog_key_repeats_every_100_ms_and_is_let_go_on_time():
    clock, usart, pendant, got = line()
    pendant.hold("-", 0.35)
    run(clock, 1.0)
    codes = [b for _, b in got]
    assert codes == [key_code("-")] * 4 + [key_code("-") | B.PENDANT_RELEASE]
    times = [t / MASTER_HZ for t, _ in got]
    assert times[1] - times[0] == pytest.approx(B.PENDANT_REPEAT_S, abs=1e-6)
    assert times[-1] == pytest.approx(0.35 + 10 / 9600, abs=1e-6)     # let go at 0.35 s, one character later
    assert pendant.held == []


def test_extending_a_hold_keeps_the_key_down():
    clock, usart, pendant, got = line()
    pendant.extend("+", 0.15)
    run(clock, 0.1)
    pendant.extend("+", 0.15)                       # the terminal's auto-repeat, 0.1 s later
    run(clock, 1.0)
    release = [t for t, b in got if b & B.PENDANT_RELEASE]
    assert len(release) == 1 and release[0] / MASTER_HZ == pytest.approx(0.25 + 10 / 9600, abs=1e-6)


def test_keys_are_checked():
    clock, usart, pendant, got = line()
    with pytest.raises(PendantError, match="no key 'JUMP'"):
        pendant.tap("JUMP")
    with pytest.raises(PendantError, match="only the jog keys"):
        pendant.hold("RECORD", 1)


def frame(row, text):
    return bytes([B.PENDANT_STX, ord(str(row))]) + text.ljust(B.PENDANT_COLS).encode() + bytes([B.PENDANT_ETX])


def test_display_frames_set_their_row_and_bad_ones_are_counted_and_ignored():
    clock, usart, pendant, got = line()
    for b in frame(1, "JOINT J1     LOW") + frame(2, "J1    12.50 deg"):
        pendant._rx(b)
    assert pendant.rows == ["JOINT J1     LOW", "J1    12.50 deg ".ljust(16)]
    for b in b"\x02" + b"3" + b"x" * 16 + b"\x03" + b"stray" + frame(2, "SHORT")[:-5] + b"\x03":
        pendant._rx(b)
    # a row 3 that is not there, five bytes outside any frame, a frame cut short
    assert pendant.rows[1].startswith("J1    12.50 deg") and pendant.bad_frames == 1 + 5 + 1
    assert pendant.frames == 2
