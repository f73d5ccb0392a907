"""Multiplies and divides charged by their operands, as the microcode's
loops take them (timing8086.muldiv_clocks), on both block hooks: a
register-form MUL/IMUL/AAM from the registers as it starts (a code hook
on it: fasthook.loop_hook, I8086._on_loop), a DIV/IDIV as sem8086
carries it out."""
import pytest

from scara86.emulator.cpu import fasthook, timing8086 as T
from tests.emulator.cpu.test_i8086 import bare_cpu
from tests.emulator.cpu.test_i8086_interrupts import run


@pytest.fixture(params=("reference", "native"))
def path(request):
    return request.param


def clocks_of(path, body: bytes, ax: int, cx: int, dx: int = 0):
    """Busy clocks and registers after: MOV AX/CX/DX, a jump over a NOP (so
    that `body` starts a block whose inputs it did not write), `body`, HLT;
    run twice (the second time from decoded blocks), both runs' clocks alike."""
    with fasthook.path(path == "reference"):
        cpu, mem = bare_cpu()
    if path == "native":
        cpu._rom_base = 0                       # (its blocks are the native hook's)
    code = (bytes([0xB8]) + ax.to_bytes(2, "little") + bytes([0xB9]) + cx.to_bytes(2, "little")
            + bytes([0xBA]) + dx.to_bytes(2, "little") + bytes([0xEB, 0x01, 0x90]) + body + bytes([0xF4]))
    mem[0x1000:0x1000 + len(code)] = code
    cpu.set_reg("cs", 0)
    cpu.set_reg("ip", 0x1000)
    run(cpu, 5000)
    assert cpu.halted
    # Once more, every block decoded (on the native path: the native hook's)
    first = cpu.busy_cycles
    cpu.halted = False
    cpu.set_reg("ip", 0x1000)
    run(cpu, cpu.cycles + 5000)
    assert cpu.halted
    assert cpu.busy_cycles - first == first        # (the two runs alike)
    return first, cpu.reg("ax"), cpu.reg("dx")


CASES = [
    # body, kind, bits, (hi, lo, src) from (ax, cx, dx)
    (bytes([0xF7, 0xE1]), T.MUL, 16, lambda ax, cx, dx: (0, ax, cx)),                 # MUL CX
    (bytes([0xF7, 0xE9]), T.IMUL, 16, lambda ax, cx, dx: (0, ax, cx)),                # IMUL CX
    (bytes([0xF6, 0xED]), T.IMUL, 8, lambda ax, cx, dx: (ax >> 8, ax & 0xFF, cx >> 8)),  # IMUL CH
    (bytes([0xF7, 0xF1]), T.DIV, 16, lambda ax, cx, dx: (dx, ax, cx)),                # DIV CX
    (bytes([0xF6, 0xF9]), T.IDIV, 8, lambda ax, cx, dx: (ax >> 8, ax & 0xFF, cx & 0xFF)),  # IDIV CL
    (bytes([0xD4, 0x0A]), T.AAM, 8, lambda ax, cx, dx: (ax >> 8, ax & 0xFF, 10)),     # AAM
]
OPERANDS = [(0x0003, 0x0002, 0), (0x7FFF, 0xFFFF, 0), (0x8001, 0x1234, 0x0012), (0x00F7, 0x7E35, 0x0001),
            (0x0155, 0x4C7F, 0x0003), (0xFF85, 0x3909, 0)]


@pytest.mark.parametrize("body, kind, bits, ops", CASES)
def test_a_multiply_or_divide_costs_its_operands_loop(path, body, kind, bits, ops):
    seen = []
    for ax, cx, dx in OPERANDS:
        hi, lo, src = ops(ax, cx, dx)
        loop, error = T.muldiv_clocks(kind, bits, hi, lo, src, False)
        if error:
            continue                            # (a divide error: its trap's own test)
        cycles, _, _ = clocks_of(path, body, ax, cx, dx)
        seen.append((cycles, loop))
    assert len(seen) >= 3
    # The same code, other operands: the clocks move by the loop's difference
    # (and the operands chosen do move it).
    base_cycles, base_loop = seen[0]
    assert [c - base_cycles for c, _ in seen] == [lp - base_loop for _, lp in seen]
    assert len({lp for _, lp in seen}) > 1


def test_both_hooks_charge_a_loop_alike():
    for body, kind, bits, ops in CASES:
        for ax, cx, dx in OPERANDS:
            if T.muldiv_clocks(kind, bits, *ops(ax, cx, dx), False)[1]:
                continue
            assert clocks_of("reference", body, ax, cx, dx) == clocks_of("native", body, ax, cx, dx)


def test_a_multiply_whose_operands_its_block_set_is_charged_by_them(path):
    # MOV CX,AX then MUL CX in one block: its inputs are not the registers
    # at the block's start, and the hook on the multiply charges its loop
    # from the registers as it starts.
    body = bytes([0x89, 0xC1, 0xF7, 0xE1])                    # MOV CX,AX; MUL CX
    seen = {}
    for ax in (0x0001, 0x00FF, 0xFFFF):
        seen[ax] = clocks_of(path, body, ax, 0, 0)[0] - T.muldiv_clocks(T.MUL, 16, 0, ax, ax, False)[0]
    assert len(set(seen.values())) == 1, seen                 # the clocks move by the loop's own
    assert T.muldiv_clocks(T.MUL, 16, 0, 1, 1, False)[0] != T.muldiv_clocks(T.MUL, 16, 0, 0xFFFF, 0xFFFF, False)[0]


def test_a_cut_after_a_multiply_keeps_its_loop(path):
    # An interrupt taken after the multiply, in the middle of its block (a
    # split): the clocks up to there are the loop's, not the estimate's.
    from tests.emulator.cpu.test_i8086_interrupts import Controller
    body = bytes([0x89, 0xC1, 0xF7, 0xE1]) + bytes([0x40]) * 20   # MOV CX,AX; MUL CX; 20 x INC AX
    totals = {}
    for ax in (0x0001, 0xFFFF):
        with fasthook.path(path == "reference"):
            cpu, mem = bare_cpu()
        if path == "native":
            cpu._rom_base = 0
        code = bytes([0xB8]) + ax.to_bytes(2, "little") + bytes([0xEB, 0x01, 0x90]) + body + bytes([0xF4])
        mem[0x1000:0x1000 + len(code)] = code
        mem[0x2000:0x2002] = bytes([0xFB, 0xCF])              # the handler: STI; IRET
        mem[0x40 * 4:0x40 * 4 + 4] = bytes([0x00, 0x20, 0, 0])
        cpu.intr_source = Controller(cpu)
        cpu.set_reg("cs", 0)
        cpu.set_reg("ip", 0x1000)
        cpu.set_reg("sp", 0x0800)
        cpu.set_reg("flags", 0x0202)                          # IF set
        loop = T.muldiv_clocks(T.MUL, 16, 0, ax, ax, False)[0]
        t = T.decode(bytes([0xF7, 0xE1]))
        # INTR rises 5 INCs after the multiply's true end
        at = 4 + 15 + 2 + (t.static - t.muldiv_est + loop) + 5 * 2
        cpu.clock.schedule(at * cpu.tpc, cpu.set_intr, True)
        run(cpu, 5000)
        assert cpu.halted and cpu.intr_source.acks == 1
        totals[ax] = cpu.busy_cycles - loop
    assert totals[0x0001] == totals[0xFFFF], totals


def test_aad_costs_its_immediates_bits(path):
    # AAD's loop adds once per 1 bit of the immediate (the multiplier): static.
    a = clocks_of(path, bytes([0xD5, 0x01]), 0x0305, 0, 0)[0]
    b = clocks_of(path, bytes([0xD5, 0x7F]), 0x0305, 0, 0)[0]
    c = clocks_of(path, bytes([0xD5, 0x7F]), 0xFF00, 0, 0)[0]
    assert b - a == 6 and b == c
