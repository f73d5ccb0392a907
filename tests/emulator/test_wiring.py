"""The board's netlist is data: every declared line is wired, by name, and
a name no device has is an error when the machine is built."""
import pytest

from scara86.emulator import board as B
from scara86.emulator.wiring import PinError
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from tests.conftest import MAIN_ROM


def machine(servo=True):
    return Machine(load(str(MAIN_ROM)), servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))) if servo else None)


def test_every_line_of_the_board_description_is_wired():
    m = machine()                                  # (no arm: the work cell's line is left out)
    wired = set(m.wiring)
    assert wired == {net for net in Machine.netlist() if not net[0].startswith("cell.")}
    assert ("servo_io.irq_main", "pic.IR3") in wired and ("estop.open", "i8085.trap") in wired
    assert ("pic.int", "i8086.intr") in wired


def test_without_the_servo_board_its_lines_are_left_out_and_the_rest_wired():
    m = machine(servo=False)
    assert all("servo_io" not in a + b and "i8155" not in a + b and "i8085" not in a + b for a, b in m.wiring)
    assert ("pit.out0", "pic.IR0") in m.wiring and ("estop.open", "pic.IR4") in m.wiring


def test_the_e_stop_chain_drives_irq4_trap_and_the_8255():
    m = machine()
    ppi, pic, core = m.main.ppi, m.main.pic, m.servo.core
    assert ppi.pins["C"] & B.PPI_C_ESTOP                       # closed at power-on
    m.main.estop.set_closed(False)
    assert not ppi.pins["C"] & B.PPI_C_ESTOP and pic._pins & (1 << 4) and core.pins["trap"]
    m.main.estop.set_closed(True)
    assert ppi.pins["C"] & B.PPI_C_ESTOP and not core.pins["trap"]


def test_irq3_crosses_the_boards_as_an_event_at_the_senders_time():
    m = machine()
    m.clock.now = 12345
    m.servo.io.write(0xF1, 0)                                   # the 8085 pulses IRQ3
    assert not m.main.pic.irr & 8                              # not yet: an event ...
    m.clock.fire_due(12345)
    assert m.main.pic.irr & 8                                   # ... at that time


def test_adding_an_interrupt_line_is_one_row(monkeypatch):
    """A throw-away line: the 8253's counter 2 on IR5.  One row in
    board.MAIN_IRQS and the machine wires it."""
    monkeypatch.setattr(B, "MAIN_IRQS", B.MAIN_IRQS + (B.Irq(5, "BAUD2", "pit.out2", "example"),))
    m = machine()
    assert ("pit.out2", "pic.IR5") in m.wiring
    m.main.pit.counters[2].on_out(True)
    assert m.main.pic._pins & (1 << 5)


@pytest.mark.parametrize("row, says", [
    (B.Irq(5, "X", "pit.out9", ""), "8253 pit has no output line 'out9' (it has out0, out1, out2)"),
    (B.Irq(5, "X", "ptt.out0", ""), "'ptt.out0' names no device"),
    (B.Irq(9, "X", "pit.out1", ""), "8259A pic has no input line 'IR9'"),
])
def test_a_name_no_device_has_is_an_error_at_build_time(monkeypatch, row, says):
    monkeypatch.setattr(B, "MAIN_IRQS", B.MAIN_IRQS + (row,))
    with pytest.raises(PinError, match=says.replace("(", r"\(").replace(")", r"\)")):
        machine()


def test_the_firmware_gets_each_irq_and_its_vector_from_the_description():
    from scara86.tools.genheader import board_h
    h = board_h()
    for irq in B.MAIN_IRQS:
        assert f"#define IRQ_{irq.name:<14} 0x{irq.n:X}" in h
        assert f"#define VEC_{irq.name:<14} 0x{(B.PIC_VECTOR_BASE + irq.n) * 4:X}" in h
    crt0 = (MAIN_ROM.parent.parent / "main" / "crt0.s").read_text()
    for name, handler in (("TICK", "_int_tick"), ("CONSOLE", "_int_console"), ("SERVO", "_int_servo")):
        assert f"mov\tdi,#VEC_{name}\n\tmov\tax,#{handler}" in crt0


def test_with_the_arm_the_work_cells_part_sensor_drives_its_external_input():
    from scara86.sim.arm import Arm
    m = Machine(load(str(MAIN_ROM)), servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))),
                arm=Arm(blocks=0))
    assert set(m.wiring) == set(Machine.netlist())
    bit = 1 << (B.PART_SENSOR_INPUT - 1)
    m.run_seconds(0.02)
    assert not m.main.ppi.pins["A"] & bit                      # the nest is empty
    m.cell.deliver(m.clock.seconds())
    m.run_seconds(0.05)
    assert m.main.ppi.pins["A"] & bit and m.cell.part          # a block in it breaks the beam
