"""8085A interrupts: priorities, masks, the RST 7.5 latch, TRAP, EI, HLT --
on the native loop and on the reference core alike (run(); step() is the
reference's on both)."""
import pytest

from scara86.emulator.cpu.i8085 import I8085

VECTORS = {0x24: "trap", 0x3C: "rst75", 0x34: "rst65", 0x2C: "rst55", 0x38: "intr"}
NATIVE = True


@pytest.fixture(autouse=True, params=(True, False), ids=("native", "reference"))
def _path(request):
    global NATIVE
    NATIVE = request.param
    yield
    NATIVE = True


def cpu(program=b"\x00" * 64, ie=True, masks=0):
    c = I8085(native=NATIVE)
    assert c.native == NATIVE
    c.write_memory(0x1000, program)
    # Each vector: HLT, so where the core went is plain to see.
    for v in VECTORS:
        c.write_memory(v, b"\x76")
    c.pc, c.sp = 0x1000, 0x8000
    c.ie, c.masks = ie, masks
    c.intr_vector = lambda: b"\xff"          # RST 7 on the bus
    return c


def taken(c):
    c.step()
    return VECTORS.get(c.pc)


def test_priority_order():
    c = cpu()
    for pin in ("rst55", "rst65", "intr", "trap"):
        c.set_pin(pin, True)
    c.set_pin("rst75", True)
    order = []
    for _ in range(5):
        order.append(taken(c))
        c.ie = True
        c.pc = 0x1000
        if order[-1] == "trap":
            c.set_pin("trap", False)
        elif order[-1] == "rst65":
            c.set_pin("rst65", False)
        elif order[-1] == "rst55":
            c.set_pin("rst55", False)
        elif order[-1] == "intr":
            c.set_pin("intr", False)
    assert order == ["trap", "rst75", "rst65", "rst55", "intr"]


def test_acknowledge_pushes_pc_costs_a_restart_and_clears_ie():
    c = cpu()
    c.set_pin("rst65", True)
    c.step()
    assert c.pc == 0x34 and not c.ie and c.t == 12
    assert c.mem[0x7FFE] | c.mem[0x7FFF] << 8 == 0x1000


def test_masks_hold_back_x5_levels_but_not_trap():
    c = cpu(masks=0x07)
    c.set_pin("rst65", True)
    c.set_pin("rst55", True)
    c.set_pin("rst75", True)
    c.step()
    assert c.pc == 0x1001                      # a NOP ran: all three masked
    c.set_pin("trap", True)
    assert taken(c) == "trap"


def test_rst75_latch_remembers_an_edge_while_masked():
    c = cpu(masks=0x04)
    c.set_pin("rst75", True)
    c.set_pin("rst75", False)                  # gone again, but latched
    c.step()
    assert c.pc == 0x1001 and c.r75
    c.a = 0x20
    c.write_memory(0x1001, b"\x20")            # RIM shows it pending
    c.step()
    assert c.a & 0x40
    c.masks = 0
    assert taken(c) == "rst75" and not c.r75  # acknowledge resets the latch


def test_sim_resets_the_rst75_latch():
    c = cpu(program=b"\x3e\x10\x30\x00", masks=0x04)    # MVI A,10h; SIM; NOP
    c.set_pin("rst75", True)
    c.step()
    c.step()
    assert not c.r75
    c.masks = 0
    c.step()
    assert c.pc == 0x1004                      # nothing taken


def test_trap_during_di_and_rim_reports_the_old_ie():
    c = cpu(program=b"\xf3\x00\x00", ie=True)  # DI
    c.step()
    assert not c.ie
    c.set_pin("trap", True)
    assert taken(c) == "trap"
    c.write_memory(0x24, b"\x20\x20")          # RIM; RIM at the TRAP vector
    c.pc = 0x24
    c.step()
    assert not c.a & 0x08                      # IE was off before the TRAP
    c2 = cpu(ie=True)
    c2.set_pin("trap", True)
    c2.step()
    c2.write_memory(0x24, b"\x20\x20")
    c2.pc = 0x24
    c2.step()
    assert c2.a & 0x08                         # ... and here it was on
    c2.step()
    assert not c2.a & 0x08                     # the second RIM shows today's IE


def test_trap_needs_an_edge_and_a_held_level():
    c = cpu()
    c.set_pin("trap", True)
    c.set_pin("trap", False)                   # released before sampling: no TRAP
    c.step()
    assert c.pc == 0x1001
    c.set_pin("trap", True)
    assert taken(c) == "trap"
    c.pc = 0x1000
    c.step()
    assert c.pc == 0x1001                      # still high, no new edge: not again


def test_ei_shields_the_next_instruction():
    c = cpu(program=b"\xfb\x00\x00", ie=False)  # EI; NOP; NOP
    c.set_pin("rst55", True)
    c.step()                                    # EI
    c.step()                                    # the NOP after it runs first
    assert c.pc == 0x1002
    assert taken(c) == "rst55"


def test_ei_shield_inside_run():
    c = cpu(program=b"\xfb\xc9", ie=False)      # EI; RET -- the classic end of a handler
    c.write_memory(0x7FFE, b"\x00\x20")         # return address 2000h
    c.sp = 0x7FFE
    c.write_memory(0x2000, b"\x00" * 16)
    c.set_pin("rst65", True)
    c.run(100)
    assert c.mem[0x7FFE] | c.mem[0x7FFF] << 8 == 0x2000   # RET completed, then RST 6.5 pushed 2000h
    assert c.halted and c.pc == 0x35


def test_hlt_waits_and_wakes_on_an_interrupt():
    c = cpu(program=b"\x76\x00", ie=True)
    c.run(1_000_000)
    assert c.halted and c.t == 1_000_000 and c.icount == 1    # no host time spent spinning
    c.set_pin("rst55", True)
    c.run(1_000_100)
    assert c.mem[0x7FFE] | c.mem[0x7FFF] << 8 == 0x1001       # returns after the HLT


def test_intr_takes_the_instruction_from_the_bus():
    c = cpu()
    c.intr_vector = lambda: b"\xcd\x00\x30"     # CALL 3000h
    c.write_memory(0x3000, b"\x76")
    c.set_pin("intr", True)
    c.step()
    assert c.pc == 0x3000 and c.t == 18 and not c.ie


def test_interrupt_lands_at_the_instruction_boundary_after_its_t_state():
    # A long run of 4-T-state NOPs: a limit at T = 22 stops at 24 exactly.
    c = cpu(program=b"\x00" * 64, ie=True)
    c.run(22)
    assert c.t == 24 and c.pc == 0x1006
