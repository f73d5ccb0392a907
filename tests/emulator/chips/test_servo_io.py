"""The servo I/O block: encoder latching, DAC volts, switches, doorbell."""
import pytest

from scara86.emulator.chips.servo_io import ServoIO


def test_low_byte_read_latches_the_count():
    io = ServoIO()
    io.set_encoder(1, 0x12FF)
    lo = io.read(0x10)
    io.set_encoder(1, 0x1300)              # the count moves between the two reads
    hi = io.read(0x11)
    assert (hi << 8 | lo) == 0x12FF         # still one consistent reading
    assert io.read(0x10) == 0x00 and io.read(0x11) == 0x13


def test_encoder_wraps_at_16_bits():
    io = ServoIO()
    io.set_encoder(0, -1)
    assert io.read(0x00) == 0xFF and io.read(0x01) == 0xFF


def test_dac_is_offset_binary_and_double_buffered():
    io = ServoIO()
    seen = []
    io.on_dac = lambda axis, code: seen.append((axis, code))
    io.write(0x22, 0x00)
    assert io.dac_volts(2) == 0.0           # nothing converted until the high byte
    io.write(0x23, 0x0C)                    # C00h
    assert io.dac_volts(2) == pytest.approx(5.0)
    io.write(0x22, 0x00)
    io.write(0x23, 0x00)
    assert io.dac_volts(2) == pytest.approx(-10.0)
    io.write(0x22, 0xFF)
    io.write(0x23, 0x0F)
    assert io.dac_volts(2) == pytest.approx(10.0 - 10.0 / 2048)
    assert seen == [(2, 0xC00), (2, 0x000), (2, 0xFFF)]


def test_switches_amplifier_and_reset():
    io = ServoIO()
    io.set_switches(3, home=True, upper=True)
    assert io.read(0x34) == 0b101
    io.write(0x35, 0x03)
    assert io.amplifier(3) == {"enabled": True, "brake_released": True} and io.read(0x35) == 3
    io.set_encoder(3, 500)
    io.write(0x36, 0)
    assert io.count[3] == 0


def test_doorbell_latch_and_irq_to_main():
    io = ServoIO()
    levels, pulses = [], []
    io.on_doorbell = levels.append
    io.on_irq_main = pulses.append
    io.ring_in(True)
    io.ring_in(False)
    assert io.read(0xF0) == 1
    io.write(0xF0, 0)
    assert io.read(0xF0) == 0 and levels == [True, False]
    io.write(0xF1, 0)
    assert pulses == [True, False]


def test_holes_are_reported():
    io = ServoIO()
    faults = []
    io.on_fault = lambda off, detail: faults.append(off)
    assert io.read(0x80) == 0xFF
    io.write(0x0F, 1)
    assert faults == [0x80, 0x0F]


def test_register_names_are_the_slot_table():
    from scara86.emulator.chips.servo_io import SLOT, SLOT_REGS, ServoIO
    assert ServoIO.register_name(1 * SLOT + 3) == ("servo I/O J2", "DAC high")
    assert ServoIO.register_name(4 * SLOT + 5) == ("servo I/O GRIP", "amplifier")
    assert ServoIO.register_name(0xF1) == ("servo I/O", "IRQ3 to the main board")
    assert ServoIO.register_name(0x0E)[1].endswith("(no register)")
    assert [ServoIO.register_name(k)[1] for k in range(len(SLOT_REGS))] == list(SLOT_REGS)


def test_the_native_loop_may_touch_only_registers_without_effects_beyond_the_block():
    # (cpu/i8085_native.py reads and writes these in `regs` itself)
    from scara86.emulator.chips import servo_io as S
    io = ServoIO()
    reads, writes = io.native_offsets()
    slot = [(a * S.SLOT) for a in range(len(S.AXES))]
    assert {o for o in range(256) if reads[o]} == \
        {b + r for b in slot for r in (S.ENC_LO, S.ENC_HI, S.SWITCHES, S.AMP)} | {S.DOORBELL_LATCH}
    assert {o for o in range(256) if writes[o]} == \
        {b + r for b in slot for r in (S.DAC_LO, S.DAC_HI, S.AMP, S.CLEAR)}
    # The doorbell's clear and the IRQ pulse drive other devices' pins: never native.
    assert not writes[S.DOORBELL_LATCH] and not writes[S.IRQ_TO_MAIN]
    # A DAC someone observes (on_dac) converts through write(), which tells it.
    io.on_dac = lambda axis, code: None
    _, observed = io.native_offsets()
    assert not any(observed[b + S.DAC_HI] for b in slot) and all(observed[b + S.DAC_LO] for b in slot)


def test_the_registers_are_one_array_that_the_named_rows_view():
    from scara86.emulator.chips import servo_io as S
    io = ServoIO()
    io.write(0x25, 0x03)                    # Z (slot 2): amplifier on, brake released
    io.set_encoder(3, 0x4321)
    assert io.amp[2] == 3 and io.count[3] == 0x4321
    assert io.regs[S.ROW_AMP, 2] == 3 and io.regs[S.ROW_COUNT, 3] == 0x4321
    io.ring_in(True)
    assert io.doorbell and io.read(0xF0) == 1
