"""8255A mode 0: directions, latches, bit set/reset, unsupported modes."""
import pytest

from scara86.emulator.chips.i8255 import I8255, PPIModeError


def test_reset_state_all_inputs():
    p = I8255()
    p.set_input("A", 0x5A)
    assert p.read(0) == 0x5A


def test_board_configuration_a_in_b_out_c_split():
    p = I8255()
    out = []
    p.on_output = lambda port, v: out.append((port, v))
    p.write(3, 0x98)                  # A in, C upper in, B out, C lower out
    assert ("B", 0) in out            # mode set clears the latches
    p.set_input("A", 0x81)
    p.set_input("C", 0x10)
    p.write(1, 0xC3)
    assert p.read(0) == 0x81
    assert p.read(1) == 0xC3          # an output reads back its latch
    assert p.output("B") == 0xC3
    p.write(2, 0x0F)
    assert p.read(2) == 0x1F          # upper from the pins, lower from the latch
    assert p.output("C") == 0x0F


def test_bit_set_reset_on_port_c():
    p = I8255()
    p.write(3, 0x80)                  # all outputs
    p.write(3, 0x01)                  # set PC0
    p.write(3, 0x07)                  # set PC3
    assert p.read(2) == 0x09
    p.write(3, 0x00)                  # reset PC0
    assert p.read(2) == 0x08


def test_strobed_modes_are_refused():
    p = I8255()
    with pytest.raises(PPIModeError, match="mode 1 or 2"):
        p.write(3, 0xA0)
    with pytest.raises(PPIModeError):
        p.write(3, 0x84)
