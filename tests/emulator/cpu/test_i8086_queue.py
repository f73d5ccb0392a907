"""The emulated 8086 with its prefetch queue: each block runs through the
bus interface unit from the state a jump leaves, so code that outruns the
bus costs what it does on silicon, and instruction boundaries (interrupts,
the trace) fall where the queue puts them."""
import pytest

from scara86.emulator.cpu import biu8086, eu8086, fasthook, timing8086
from scara86.emulator.cpu.i8086 import I8086
from tests.emulator.cpu.test_i8086 import FAR_JMP_CLOCKS, machine, run_ms
from tests.emulator.cpu.test_i8086_interrupts import Controller, run, word

PATH = "reference"


@pytest.fixture(autouse=True, params=("reference", "native"))
def _path(request):
    global PATH
    PATH = request.param
    yield
    PATH = "reference"


def model(code: bytes, start: int) -> list:
    """Each instruction's clocks by the bus interface unit, straight line
    from a jump to `start` (the test's own oracle: biu8086 and eu8086)."""
    biu = biu8086.BIU.flushed(bool(start & 1))
    out, at = [], 0
    while at < len(code):
        t = timing8086.decode(code[at:])
        raw = code[at:at + t.length]
        prog = eu8086.program(raw, t, t.static)
        out.append(biu.execute(prog) if prog is not None else t.static)
        at += t.length
    return out


def test_the_reset_jump_waits_for_its_own_bytes():
    # After reset the queue is empty: the far jump's five bytes are fetched
    # while it runs, so the IN after it starts later than the data sheet's 15.
    m = machine(bytes([0xE4, 0x99, 0xF4]))        # IN AL,99h (no device): the fault stamps its start
    run_ms(m, 1)
    (f,) = m.faults
    jump = model(bytes([0xEA, 0x00, 0x00, 0x00, 0xF0]), 0xFFFF0)[0]
    assert f.cycle == jump > FAR_JMP_CLOCKS


def cpu_with(code: bytes):
    from tests.emulator.cpu.test_i8086 import bare_cpu
    with fasthook.path(PATH == "reference"):
        cpu, mem = bare_cpu()
    if PATH == "native":
        cpu._rom_base = 0
    cpu.intr_source = Controller(cpu)
    mem[0x2000:0x2004] = bytes([0xA3, 0x00, 0x05, 0xCF])           # MOV [500h],AX; IRET
    mem[0x40 * 4:0x40 * 4 + 4] = (0x2000).to_bytes(2, "little") + b"\0\0"
    mem[0x1000:0x1000 + len(code)] = code
    cpu.set_reg("cs", 0)
    cpu.set_reg("ip", 0x1000)
    cpu.set_reg("sp", 0x1000)
    cpu.set_reg("eflags", 0x0202)                                  # IF set
    return cpu, mem


# ADD BX,imm16 (81 C3, 4 bytes in 4 clocks) and INC AX by turns, which the
# bus cannot keep queued; HLT.  One block, entered as a jump enters it.
BODY = bytes([0x81, 0xC3, 0x01, 0x00, 0x40]) * 12
CODE = BODY + bytes([0xF4])


def test_a_block_that_outruns_the_bus_costs_the_queues_clocks():
    cpu, mem = cpu_with(CODE)
    run(cpu, 3000)
    costs = model(CODE[:-1], 0x1000)
    data_sheet = sum(timing8086.decode(CODE[a:]).static for a in _starts(CODE[:-1]))
    assert sum(costs) > data_sheet                  # the bus brings 2 bytes in 4 clocks: it waits
    assert cpu.busy_cycles == sum(costs) + timing8086.decode(b"\xF4").static


@pytest.mark.parametrize("k", [3, 10, 17])
def test_an_interrupt_is_taken_at_the_boundary_the_queue_puts_it(k):
    # INTR rises one clock into the k-th instruction, by the queue's
    # clocks: the CPU takes it after that instruction.
    costs = model(CODE[:-1], 0x1000)
    start = sum(costs[:k])
    cpu, mem = cpu_with(CODE)
    cpu.clock.schedule((start + 1) * cpu.tpc, cpu.set_intr, True)
    run(cpu, 3000)
    assert cpu.intr_source.acks == 1
    done = k + 1                                    # instructions of BODY finished when it was taken
    assert word(mem, 0x500) == sum(1 for i in range(done) if i % 2 == 1)   # AX = the INC AXs run


def test_without_the_queue_each_instruction_costs_its_data_sheet_clocks(monkeypatch):
    monkeypatch.setattr(I8086, "prefetch_queue", False)
    cpu, mem = cpu_with(CODE)
    run(cpu, 3000)
    expect = sum(timing8086.decode(CODE[a:]).static for a in _starts(CODE))
    assert cpu.busy_cycles == expect


def _starts(code):
    at, out = 0, []
    while at < len(code):
        out.append(at)
        at += timing8086.decode(code[at:]).length
    return out
