"""The 8085A core: every opcode, a differential run against an 8080 core,
and the interrupt system."""
import random
import re

import pytest
import z80

from scara86.emulator.cpu.i8085 import I8085
from scara86.emulator.cpu.i8085_ops import OPS
from tests.conftest import TESTDATA

TIMING_MD = TESTDATA / "i8085" / "timing.md"


def timing_table():
    """opcode -> (not taken, taken) from testdata/i8085/timing.md."""
    table = {}
    for line in TIMING_MD.read_text().splitlines():
        m = re.match(r"^\| ([0-9A-F]) \|(.*)\|$", line)
        if not m:
            continue
        cells = [c.strip() for c in m.group(2).split("|")]
        assert len(cells) == 16
        for lo, cell in enumerate(cells):
            a, _, b = cell.partition("/")
            table[int(m.group(1), 16) << 4 | lo] = (int(a), int(b or a))
    assert len(table) == 256
    return table


TIMING = timing_table()

# --- the 8080 oracle --------------------------------------------------------
# Opcodes both CPUs have.  RIM/SIM are NOPs on an 8080; IN/OUT/EI/DI/HLT
# touch the outside world and are tested below by hand.
SHARED_OPS = [o.code for o in OPS if o.documented and o.family not in ("rim", "sim", "hlt", "in", "out", "ei", "di")]
# The known 8085 differences, masked: K (bit 5) and V (bit 1) do not exist
# on the 8080 (it reads 0 and 1 there), bit 3 is always 0, and ANA/ANI set
# AC on the 8085 where the 8080 sets it to the OR of the operands' bit 3.
FLAG_MASK = 0xD5
AC = 0x10


def flag_mask(op):
    o = OPS[op]
    if o.family in ("alu", "alui") and o.args[0] == 4:
        return FLAG_MASK & ~AC
    return FLAG_MASK


def differential(count, seed, only=None):
    """Run `count` random instructions (or `only` one opcode) on both cores."""
    rng = random.Random(seed)
    m = z80.I8080Machine()
    c = I8085()
    bad = []
    zero = bytes(16)
    for _ in range(count):
        op = only if only is not None else rng.choice(SHARED_OPS)
        pc = rng.randrange(0x100, 0xF000)
        prog = bytes([op, rng.randrange(256), rng.randrange(256)])
        regs = {r: rng.randrange(256) for r in "abcdehl"}
        f = rng.randrange(256)
        sp = rng.randrange(0x100, 0xFF00)
        windows = {pc - 4, sp - 4, (regs["h"] << 8 | regs["l"]) - 4, (regs["b"] << 8 | regs["c"]) - 4,
                   (regs["d"] << 8 | regs["e"]) - 4, (prog[1] | prog[2] << 8) - 4}
        windows = sorted(w & 0xFFFF for w in windows if 0 <= w <= 0xFFF0)
        for w in windows:
            blob = bytes(rng.randrange(256) for _ in range(12))
            m.set_memory_block(w, blob)
            c.write_memory(w, blob)
        m.set_memory_block(pc, prog)
        c.write_memory(pc, prog)
        for r, v in regs.items():
            setattr(m, r, v)
            setattr(c, r, v)
        m.f = (f & 0xD7) | 0x02
        c.f = f & 0xF7
        m.sp = c.sp = sp
        m.pc = c.pc = pc
        m.ticks_to_stop = 1
        m.run()
        c.step()
        mask = flag_mask(op)
        diff = [r for r in "abcdehl" if getattr(m, r) != getattr(c, r)]
        if (m.f & mask) != (c.f & mask):
            diff.append("f")
        if (m.sp, m.pc) != (c.sp, c.pc):
            diff.append("sp/pc")
        for w in windows + [(sp - 2) & 0xFFFF]:
            got, exp = bytearray(c.mem[w:w + 12]), bytearray(m.memory[w:w + 12])
            k = ((sp - 2) & 0xFFFF) - w
            if op == 0xF5 and 0 <= k < 12:
                # PUSH PSW: the flags byte on the stack carries K and V.
                got[k] &= FLAG_MASK
                exp[k] &= FLAG_MASK
            if got != exp:
                diff.append(f"mem {w:04X}")
        if diff:
            bad.append(f"{OPS[op].mnemonic} ({prog.hex()}) f={f:02X}: {diff}")
        for w in windows:
            m.set_memory_block(w, zero[:12])
            c.write_memory(w, zero[:12])
    return bad


def test_differential_against_the_8080_core():
    bad = differential(100_000, seed=8085)
    assert not bad, "\n".join(bad[:30])


# --- every opcode: result, flags, T-states -----------------------------------

def cpu_with(code, **regs):
    c = I8085()
    c.write_memory(0x1000, bytes(code) + b"\x00\x00")
    c.pc = 0x1000
    c.sp = 0x8000
    for k, v in regs.items():
        setattr(c, k, v)
    return c


COND_FLAGS = {0: (0x40, 0x00), 1: (0x00, 0x40), 2: (0x01, 0x00), 3: (0x00, 0x01),
              4: (0x04, 0x00), 5: (0x00, 0x04), 6: (0x80, 0x00), 7: (0x00, 0x80)}   # (false, true)


def tstates(op, taken):
    o = OPS[op]
    f = 0
    if o.family in ("jcc", "ccc", "rcc"):
        f = COND_FLAGS[o.args[0]][1 if taken else 0]
    elif o.family == "jk":
        f = (0x20 if taken else 0) if o.args[0] else (0 if taken else 0x20)
    elif o.family == "rstv":
        f = 0x02 if taken else 0
    c = cpu_with([op, 0x34, 0x12], f=f, h=0x20, l=0x00)
    c.step()
    return c.t


@pytest.mark.parametrize("op", range(256), ids=lambda op: f"{op:02X}")
def test_opcode(op):
    o = OPS[op]
    # T-states: the data sheet's, both ways for conditionals.
    assert (tstates(op, False), tstates(op, True)) == TIMING[op], o.mnemonic
    if op in SHARED_OPS:
        bad = differential(40, seed=op, only=op)
        assert not bad, bad[:3]
        return
    HAND[op]()


def hand_rim():
    c = cpu_with([0x20])
    c.masks, c.r75, c.sid = 0x05, True, 1          # IE off, so nothing is taken
    c.set_pin("rst65", True)
    c.step()
    assert c.a == 0x80 | 0x40 | 0x20 | 0x05        # SID, I7.5, I6.5, masks
    c = cpu_with([0x20])
    c.ie, c.masks = True, 0x07
    c.step()
    assert c.a == 0x08 | 0x07                      # IE


def hand_sim():
    c = cpu_with([0x30, 0x30], a=0x1B)             # MSE, R7.5, masks 011
    c.r75 = True
    c.step()
    assert c.masks == 0x03 and not c.r75
    levels = []
    c.on_sod = levels.append
    c.a = 0xC0                                     # SDE with SOD = 1
    c.step()
    assert c.sod == 1 and levels == [1] and c.masks == 0x03


def hand_hlt():
    c = cpu_with([0x76])
    c.step()
    assert c.halted and c.pc == 0x1001


def hand_in():
    c = cpu_with([0xDB, 0x22])
    seen = []
    c.on_in = lambda port, t: seen.append(port) or 0x5A
    c.step()
    assert c.a == 0x5A and seen == [0x22]


def hand_out():
    c = cpu_with([0xD3, 0x23], a=0x77)
    seen = []
    c.on_out = lambda port, v, t: seen.append((port, v, t))
    c.step()
    assert seen == [(0x23, 0x77, 0)]


def hand_ei():
    c = cpu_with([0xFB, 0x00, 0x00])
    c.step()
    assert not c.ie                                # not yet: the next instruction is shielded
    c.step()
    assert c.ie


def hand_di():
    c = cpu_with([0xF3])
    c.ie = True
    c.step()
    assert not c.ie


def hand_dsub():
    c = cpu_with([0x08], h=0x12, l=0x34, b=0x02, c=0x35)
    c.step()
    assert (c.h, c.l) == (0x0F, 0xFF) and not c.f & 0x01 and not c.f & 0x80
    c = cpu_with([0x08], h=0x00, l=0x01, b=0x00, c=0x02)
    c.step()
    assert (c.h, c.l) == (0xFF, 0xFF) and c.f & 0x01 and c.f & 0x80
    c = cpu_with([0x08], h=0x80, l=0x00, b=0x00, c=0x01)  # -32768 - 1 overflows
    c.step()
    assert (c.h, c.l) == (0x7F, 0xFF) and c.f & 0x02 and c.f & 0x20   # V, and K = S xor V
    c = cpu_with([0x08], h=0x10, l=0x00, b=0x10, c=0x00)
    c.step()
    assert c.f & 0x40                               # zero


def hand_arhl():
    c = cpu_with([0x10], h=0x80, l=0x03)
    c.step()
    assert (c.h, c.l) == (0xC0, 0x01) and c.f & 1


def hand_rdel():
    c = cpu_with([0x18], d=0x80, e=0x01, f=0x00)
    c.step()
    assert (c.d, c.e) == (0x00, 0x02) and c.f & 1 and c.f & 0x02
    c = cpu_with([0x18], d=0x01, e=0x80, f=0x01)
    c.step()
    assert (c.d, c.e) == (0x03, 0x01) and not c.f & 1 and not c.f & 0x02


def hand_ldhi():
    c = cpu_with([0x28, 0x10], h=0x1F, l=0xF8)
    c.step()
    assert (c.d, c.e) == (0x20, 0x08) and (c.h, c.l) == (0x1F, 0xF8)


def hand_ldsi():
    c = cpu_with([0x38, 0x04])
    c.sp = 0x3000
    c.step()
    assert (c.d, c.e) == (0x30, 0x04)


def hand_rstv():
    c = cpu_with([0xCB], f=0x02)
    c.step()
    assert c.pc == 0x40 and c.sp == 0x7FFE and c.mem[0x7FFE] | c.mem[0x7FFF] << 8 == 0x1001
    c = cpu_with([0xCB], f=0x00)
    c.step()
    assert c.pc == 0x1001 and c.sp == 0x8000


def hand_shlx():
    c = cpu_with([0xD9], d=0x40, e=0x00, h=0xBE, l=0xEF)
    c.step()
    assert c.mem[0x4000:0x4002] == b"\xef\xbe"


def hand_lhlx():
    c = cpu_with([0xED], d=0x40, e=0x00)
    c.write_memory(0x4000, b"\xef\xbe")
    c.step()
    assert (c.h, c.l) == (0xBE, 0xEF)


def hand_jk(op, jumps_on_k):
    def check():
        for k in (0, 1):
            c = cpu_with([op, 0x00, 0x30], f=0x20 if k else 0)
            c.step()
            assert (c.pc == 0x3000) == (bool(k) == jumps_on_k)
    return check


HAND = {0x20: hand_rim, 0x30: hand_sim, 0x76: hand_hlt, 0xDB: hand_in, 0xD3: hand_out,
        0xFB: hand_ei, 0xF3: hand_di, 0x08: hand_dsub, 0x10: hand_arhl, 0x18: hand_rdel,
        0x28: hand_ldhi, 0x38: hand_ldsi, 0xCB: hand_rstv, 0xD9: hand_shlx, 0xED: hand_lhlx,
        0xDD: hand_jk(0xDD, False), 0xFD: hand_jk(0xFD, True)}


def test_every_opcode_is_covered():
    assert set(range(256)) == set(SHARED_OPS) | set(HAND)


def test_k_flag_on_inx_dcx_wrap():
    c = cpu_with([0x23, 0x2B, 0x2B], h=0xFF, l=0xFF)    # INX H; DCX H; DCX H
    c.step()
    assert (c.h, c.l) == (0, 0) and c.f & 0x20
    c.step()
    assert (c.h, c.l) == (0xFF, 0xFF) and c.f & 0x20
    c.step()
    assert not c.f & 0x20


def test_ana_sets_ac_on_the_8085():
    c = cpu_with([0xA0], a=0x01, b=0x02)                # ANA B
    c.step()
    assert c.f & AC and c.f & 0x40


# --- self-modifying code: a store into the block being run ----------------------
def _run_source(src, limit, native=False):
    from scara86.tools.asm85 import assemble
    mem = bytearray(0x10000)
    img = assemble(src).image(size=0x100, base=0)
    mem[:0x100] = img
    cpu = I8085(mem, native=native)
    assert cpu.native == native
    cpu.run(limit)
    return cpu


@pytest.mark.parametrize("native", (False, True), ids=("reference", "native"))
def test_a_store_over_the_next_instruction_takes_effect_there(native):
    # STA over a NOP with 3Ch, INR A: silicon ends with A = 3Dh (the compiled
    # block used to run its old NOP and end with 3Ch)
    cpu = _run_source("""
        MVI A,3CH
        STA NEXT
NEXT:   NOP
        HLT
""", 200, native)
    assert cpu.a == 0x3D and cpu.halted
    # ... in run(), cycle for cycle as the data sheet counts: MVI 7, STA 13, INR 4, HLT 5
    assert cpu.icount == 4 and cpu.t >= 7 + 13 + 4 + 5


@pytest.mark.parametrize("native", (False, True), ids=("reference", "native"))
def test_a_loop_patches_its_own_immediate_operand_every_pass(native):
    # Each pass stores C into the MVI just ahead (the same block): D must be
    # the C of this pass, not of the pass before.
    cpu = _run_source("""
        MVI B,6
        MVI C,0
        LXI H,0
LOOP:   INR C
        MOV A,C
        STA IMM
        MVI D,0
IMM     EQU $-1
        MOV A,D
        ADD L
        MOV L,A
        DCR B
        JNZ LOOP
        HLT
""", 5000, native)
    assert cpu.halted and cpu.c == 6 and cpu.d == 6
    assert cpu.l == 1 + 2 + 3 + 4 + 5 + 6            # every pass saw its own patch


def test_data_beside_a_loop_in_its_page_leaves_the_loop_compiled():
    # (the reference core's compiled blocks)  The loop writes COUNT in its own page: only a write into a block's
    # bytes drops it (and one that keeps the byte's value drops nothing).
    cpu = _run_source("""
LOOP:   LDA COUNT
        INR A
        STA COUNT
        JMP LOOP
COUNT:  DB 0
OTHER:  DB 41H
""", 2000)
    loop = cpu._blocks[0]
    cpu.run(cpu.t + 2000)
    assert cpu._blocks[0] is loop and cpu.mem[0x0A] > 50      # many passes, one compile
    cpu.wr(0x0000, cpu.mem[0x0000], cpu.t)                    # the same value into the loop's first byte
    assert cpu._blocks[0] is loop
    cpu.wr(0x0001, 0x0B, cpu.t)                               # LDA OTHER now: a real change
    assert 0 not in cpu._blocks
    cpu.run(cpu.t + 2000)
    assert cpu.mem[0x0A] == 0x42                             # the new code ran: COUNT = OTHER + 1
