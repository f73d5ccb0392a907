"""Interrupts at the 8086's instruction boundary: INTR and NMI are taken
after the instruction during which they rise (however long the translated
block they fall in), not after STI or a segment-register load, and the
single-step trap follows every instruction while TF is set."""
import pytest

from scara86.emulator.cpu import fasthook, timing8086
from tests.emulator.cpu.test_i8086 import bare_cpu

IRET = timing8086.decode(b"\xCF").static      # (silicon's, with the queue's refill)

PATH = "reference"

# Clock sums by the data sheet: the accounting, without the queue (conftest).
pytestmark = pytest.mark.usefixtures("data_sheet_timing")


@pytest.fixture(autouse=True, params=("reference", "native"))
def _path(request):
    """Every test on both block hooks: the Python one, and the native one
    with the test's code taken as EPROM (so its blocks are plain: charged,
    held, cut and shadowed by fasthook's rule)."""
    global PATH
    PATH = request.param
    yield
    PATH = "reference"

HANDLER, TRAP_HANDLER, NMI_HANDLER = 0x2000, 0x2100, 0x2200
SEEN, TRAPS = 0x500, 0x600
INC_AX = 0x40                       # 2 clocks (data sheet: INC reg16)
MOV_SEEN_AX = timing8086.decode(bytes([0xA3, SEEN & 0xFF, SEEN >> 8])).static   # the handlers' first


class Controller:
    """What answers the INTA cycles: vector 40h, and INTR drops."""

    def __init__(self, cpu):
        self.cpu = cpu
        self.acks = 0

    def acknowledge(self):
        self.acks += 1
        self.cpu.set_intr(False)
        return 0x40


def cpu_with(code: bytes):
    with fasthook.path(PATH == "reference"):
        cpu, mem = bare_cpu()
    assert (cpu._native is None) == (PATH == "reference")
    if PATH == "native":
        cpu._rom_base = 0                   # (no code here changes: every block may be the native hook's)
    cpu.intr_source = Controller(cpu)
    # INTR handler: MOV [SEEN], AX; IRET.   Trap: INC WORD [TRAPS]; IRET.
    # NMI: MOV [SEEN], AX; MOV WORD [SEEN+2], 2; IRET.
    mem[HANDLER:HANDLER + 4] = bytes([0xA3, SEEN & 0xFF, SEEN >> 8, 0xCF])
    mem[TRAP_HANDLER:TRAP_HANDLER + 5] = bytes([0xFF, 0x06, TRAPS & 0xFF, TRAPS >> 8, 0xCF])
    mem[NMI_HANDLER:NMI_HANDLER + 10] = bytes([0xA3, SEEN & 0xFF, SEEN >> 8,
                                               0xC7, 0x06, (SEEN + 2) & 0xFF, SEEN >> 8, 2, 0, 0xCF])
    for vector, at in ((0x40, HANDLER), (1, TRAP_HANDLER), (2, NMI_HANDLER)):
        mem[vector * 4:vector * 4 + 4] = at.to_bytes(2, "little") + b"\0\0"
    mem[0x1000:0x1000 + len(code)] = code
    cpu.set_reg("cs", 0)
    cpu.set_reg("ip", 0x1000)
    return cpu, mem


def run(cpu, clocks, quantum=1000):
    """Machine.run's loop for the CPU alone: horizons at events and quanta."""
    clock, until = cpu.clock, clocks * cpu.tpc
    while clock.now < until:
        nxt = clock.next_time()
        horizon = min(until, clock.now + quantum * cpu.tpc)
        if nxt is not None and nxt < horizon:
            horizon = nxt
        clock.horizon = horizon
        start = clock.now
        cpu.run_until(horizon)
        clock.now = start
        clock.fire_due(horizon)


def word(mem, at):
    return int.from_bytes(mem[at:at + 2], "little")


# MOV SP,1000h (4 clocks); STI (2); 40 x INC AX (2 each); HLT.  One block.
STRAIGHT = bytes([0xBC, 0x00, 0x10, 0xFB]) + bytes([INC_AX]) * 40 + bytes([0xF4])
FIRST_INC = 4 + 2


@pytest.mark.parametrize("k, within", [(17, 0), (17, 1), (3, 1), (39, 1), (25, 0)])
def test_intr_is_taken_after_the_instruction_it_rises_in(k, within):
    # Raised `within` clocks into the k-th INC (0 = exactly on the boundary
    # before it): the CPU finishes the instruction running and takes it there.
    cpu, mem = cpu_with(STRAIGHT)
    cpu.clock.schedule((FIRST_INC + 2 * k + within) * cpu.tpc, cpu.set_intr, True)
    run(cpu, 2000)
    assert word(mem, SEEN) == k + (1 if within else 0)
    assert cpu.reg("ax") == 40 and cpu.intr_source.acks == 1
    # Every clock and instruction charged once, the cut block included:
    # 6 + 40 INCs + HLT, the acknowledge (61), MOV [m],AX, IRET.
    assert cpu.busy_cycles == 6 + 80 + 2 + 61 + MOV_SEEN_AX + IRET
    assert cpu.instructions == 2 + 40 + 1 + 2


def test_the_cut_costs_nothing_when_no_interrupt_comes():
    # Events that raise nothing fall inside the block: it runs whole, with
    # the same clocks as a run without them.
    cpu, mem = cpu_with(STRAIGHT)
    for at in (7, 21, 40, 63):
        cpu.clock.schedule(at * cpu.tpc, lambda: None)
    run(cpu, 2000)
    plain, _ = cpu_with(STRAIGHT)
    run(plain, 2000)
    assert (cpu.busy_cycles, cpu.instructions, cpu.reg("ax")) == \
        (plain.busy_cycles, plain.instructions, plain.reg("ax")) == (88, 43, 40)


def test_sti_holds_intr_off_for_one_more_instruction():
    # CLI; INTR raised while IF is clear; 5 INCs; STI; 10 INCs; HLT.  The
    # interrupt waits for the INC after STI.
    code = bytes([0xBC, 0x00, 0x10, 0xFA]) + bytes([INC_AX]) * 5 + bytes([0xFB]) \
        + bytes([INC_AX]) * 10 + bytes([0xF4])
    cpu, mem = cpu_with(code)
    cpu.clock.schedule(8 * cpu.tpc, cpu.set_intr, True)
    run(cpu, 2000)
    assert word(mem, SEEN) == 6 and cpu.reg("ax") == 15


def test_a_segment_register_load_holds_interrupts_off_for_one_instruction():
    # MOV SP; STI; INC; MOV SS,BX (8E D3: 2 clocks); INC x 10.  Raised on the
    # boundary right after MOV SS: taken one INC later.
    code = bytes([0xBC, 0x00, 0x10, 0xFB, INC_AX, 0x8E, 0xD3]) + bytes([INC_AX]) * 10 + bytes([0xF4])
    cpu, mem = cpu_with(code)
    cpu.clock.schedule((6 + 2 + 2) * cpu.tpc, cpu.set_intr, True)
    run(cpu, 2000)
    assert word(mem, SEEN) == 2


def test_nmi_is_taken_with_if_clear_at_its_boundary():
    code = bytes([0xBC, 0x00, 0x10, 0xFA]) + bytes([INC_AX]) * 30 + bytes([0xF4])
    cpu, mem = cpu_with(code)
    cpu.clock.schedule((6 + 2 * 12 + 1) * cpu.tpc, cpu.set_nmi, True)
    run(cpu, 2000)
    assert word(mem, SEEN) == 13 and word(mem, SEEN + 2) == 2
    assert cpu.intr_source.acks == 0 and not cpu.nmi
    # A level held high is one edge: taken once.
    assert cpu.busy_cycles == 6 + 60 + 2 + 50 + MOV_SEEN_AX + 16 + IRET     # MOV m,imm: 10 + EA (6)


def test_intr_raised_by_the_cpus_own_out_is_taken_after_the_out():
    # The OUT's device raises INTR at once (an unmasked request): taken right
    # after the OUT, though the block goes on.
    code = bytes([0xBC, 0x00, 0x10, 0xFB, INC_AX, 0xE6, 0x99]) + bytes([INC_AX]) * 20 + bytes([0xF4])
    cpu, mem = cpu_with(code)

    class Raising:
        def read(self, port):
            return 0xFF

        def write(self, port, value):
            cpu.set_intr(True)
    cpu.bus = Raising()
    run(cpu, 2000)
    assert word(mem, SEEN) == 1 and cpu.reg("ax") == 21


def test_single_step_traps_after_every_instruction_while_tf_is_set():
    # PUSHF; POP AX; OR AH,1; PUSH AX; POPF (TF on); INC CX x 3; PUSHF; POP AX;
    # AND AH,FEh; PUSH AX; POPF (TF off); INC CX; HLT.  TF as an instruction
    # starts decides: no trap after the POPF that sets it, one after every
    # later instruction up to and including the POPF that clears it.
    code = bytes([0xBC, 0x00, 0x10, 0x9C, 0x58, 0x80, 0xCC, 0x01, 0x50, 0x9D,
                  0x41, 0x41, 0x41, 0x9C, 0x58, 0x80, 0xE4, 0xFE, 0x50, 0x9D, 0x41, 0xF4])
    cpu, mem = cpu_with(code)
    run(cpu, 3000)
    assert cpu.reg("cx") == 4 and cpu.halted
    assert word(mem, TRAPS) == 3 + 5
    # Each trap: 50 clocks, the handler's INC m16 (15 + EA 6) and IRET.
    plain, _ = cpu_with(code[:9] + bytes([0x90]) + code[10:])     # the first POPF a NOP: TF never set
    run(plain, 3000)
    assert cpu.busy_cycles - plain.busy_cycles == 8 * (50 + 21 + IRET) + 8 - 3     # POPF 8, NOP 3


def test_rep_is_interrupted_between_iterations_and_resumes_from_its_last_prefix():
    # MOV SP; STI; MOV CX,20; MOV SI,3000h; MOV DI,3100h; REP CS: MOVSB; HLT.
    # Raised during the 5th iteration: taken after it, and IRET returns to the
    # CS: prefix (the 8086 pushes the last prefix's address), so the REP is
    # lost: one more MOVSB, then on.
    code = bytes([0xBC, 0x00, 0x10, 0xFB, 0xB9, 20, 0, 0xBE, 0x00, 0x30, 0xBF, 0x00, 0x31,
                  0xF3, 0x2E, 0xA4, 0xF4])
    cpu, mem = cpu_with(code)
    mem[0x3000:0x3014] = bytes(range(1, 21))
    start = 4 + 2 + 4 + 4 + 4 + 2 + 9           # the REP's set-up and override done
    cpu.clock.schedule((start + 17 * 4 + 5) * cpu.tpc, cpu.set_intr, True)
    run(cpu, 3000)
    assert cpu.intr_source.acks == 1 and cpu.halted
    assert mem[0x3100:0x3106] == bytes(range(1, 7)) and mem[0x3106] == 0
    assert cpu.reg("cx") == 20 - 5          # (the lone MOVSB after IRET does not count CX)


def again(cpu, mem):
    """Run the test's code to its HLT once more, from the top, with AX = 0:
    every block already decoded (on the native path, the native hook's)."""
    run(cpu, cpu.cycles + 5000)
    assert cpu.halted
    cpu.halted = False
    cpu.set_reg("ip", 0x1000)
    cpu.set_reg("ax", 0)
    mem[SEEN:SEEN + 2] = b"\xff\xff"
    return cpu.cycles, cpu.busy_cycles


def test_sti_ending_a_block_shields_the_next_instruction_from_an_interrupt_raised_there():
    # MOV SP; CLI; STI -- a translated block ends after STI -- then INCs.
    # INTR rises exactly on the boundary after STI, between two blocks: the
    # hold-off the STI block left (the native hook's too) defers it past one INC.
    code = bytes([0xBC, 0x00, 0x10, 0xFA, 0xFB]) + bytes([INC_AX]) * 10 + bytes([0xF4])
    cpu, mem = cpu_with(code)
    start, _ = again(cpu, mem)
    cpu.clock.schedule((start + 4 + 2 + 2) * cpu.tpc, cpu.set_intr, True)
    run(cpu, start + 2000)
    assert word(mem, SEEN) == 1 and cpu.reg("ax") == 10


@pytest.mark.parametrize("cx", (0, 1, 3))
def test_a_rep_ending_a_block_is_charged_its_first_iteration_by_cx(cx):
    # MOV SP; MOV CX,n; MOV SI; MOV DI; REP MOVSB (ending the block: its first
    # iteration is charged at the next block, by the CX the block set); HLT.
    code = bytes([0xBC, 0x00, 0x10, 0xB9, cx, 0, 0xBE, 0x00, 0x30, 0xBF, 0x00, 0x31, 0xF3, 0xA4, 0xF4])
    cpu, mem = cpu_with(code)
    start, busy = again(cpu, mem)
    run(cpu, start + 2000)
    assert cpu.reg("cx") == 0 and cpu.halted
    # Data sheet: MOV reg,imm 4 each; REP MOVSB 9 + 17 per iteration and
    # (silicon) its end; HLT 2.
    assert cpu.busy_cycles - busy == 4 * 4 + 9 + 17 * cx + (timing8086.REP_END if cx else 0) + 2
