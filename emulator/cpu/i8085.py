"""The 8085A servo CPU: a cycle-exact core in Python.

Every opcode of `i8085_ops.OPS` becomes a few lines of Python source, and a
run of straight-line code is compiled into one Python function (a basic
block) with the registers in local variables, so the core keeps up with a
real 3.072 MHz 8085 many times over.  Exactness comes first:

- T-states are the data sheet's, charged per instruction, with conditional
  instructions charged their taken or not-taken figure;
- a block runs only if it cannot cross the time limit (the next event on
  the master clock); near the limit the core steps one instruction at a
  time, so an interrupt raised at T-state n is taken at the first
  instruction boundary at or after n, as on the chip;
- memory and I/O accesses that reach a device carry the T-state at which
  their instruction started.

Interrupts (8085A data sheet): TRAP (non-maskable, edge and level), RST
7.5 (rising edge, latched, visible to RIM, reset by SIM or acknowledge),
RST 6.5 and 5.5 (level), INTR (level; the instruction comes from the bus),
in that priority order; acknowledging any clears IE; EI takes effect after
the next instruction; HLT waits for an interrupt without spending host time.
The undocumented flags V (bit 1) and K (bit 5) follow Dehnhardt & Sorensen
(1979): V is two's-complement overflow, K is S xor V after arithmetic and
the carry/borrow out of bit 15 for INX/DCX.
"""
from __future__ import annotations

import re

import numpy as np

from ..wiring import NO_EDGE, EdgeTaker, Lines
from .i8085_ops import OPS

S_, Z_, K_, AC_, P_, V_, CY_ = 0x80, 0x40, 0x20, 0x10, 0x04, 0x02, 0x01

# Acknowledge costs (data sheet): TRAP and the RST x.5 restarts are a
# 12-T-state restart; INTR runs the instruction on the bus, whose own
# T-states (RST 12, CALL 18) are charged.
ACK_RESTART = 12
NO_RISE = NO_EDGE            # (I8085.rise_at: no edge announced to the core)


def _szp(v):
    p = bin(v).count("1") % 2 == 0
    return (v & 0x80) | (Z_ if v == 0 else 0) | (P_ if p else 0)


def _tables():
    szp = bytes(_szp(v) for v in range(256))
    add = bytearray(131072)
    sub = bytearray(131072)
    for cin in (0, 1):
        for a in range(256):
            base = cin << 16 | a << 8
            for v in range(256):
                r = a + v + cin
                res = r & 0xFF
                fl = szp[res] | (r >> 8)
                if (a & 15) + (v & 15) + cin > 15:
                    fl |= AC_
                if (a ^ res) & (v ^ res) & 0x80:
                    fl |= V_
                if bool(fl & S_) != bool(fl & V_):
                    fl |= K_
                add[base | v] = fl
                r = a - v - cin
                res = r & 0xFF
                fl = szp[res] | (1 if r < 0 else 0)
                if (a & 15) + ((~v) & 15) + (1 - cin) > 15:
                    fl |= AC_
                if (a ^ v) & (a ^ res) & 0x80:
                    fl |= V_
                if bool(fl & S_) != bool(fl & V_):
                    fl |= K_
                sub[base | v] = fl
    inr = bytearray(256)
    dcr = bytearray(256)
    andf = bytearray(256)
    orf = bytearray(256)
    for v in range(256):
        r = (v + 1) & 0xFF
        fl = szp[r] | (AC_ if (v & 15) == 15 else 0) | (V_ if v == 0x7F else 0)
        inr[v] = fl | (K_ if bool(fl & S_) != bool(fl & V_) else 0)
        r = (v - 1) & 0xFF
        fl = szp[r] | (AC_ if (v & 15) != 0 else 0) | (V_ if v == 0x80 else 0)
        dcr[v] = fl | (K_ if bool(fl & S_) != bool(fl & V_) else 0)
        andf[v] = szp[v] | AC_ | (K_ if v & 0x80 else 0)     # 8085: ANA sets AC
        orf[v] = szp[v] | (K_ if v & 0x80 else 0)
    return szp, bytes(add), bytes(sub), bytes(inr), bytes(dcr), bytes(andf), bytes(orf)


SZP, ADDF, SUBF, INRF, DCRF, ANDF, ORF = _tables()

_RNAME = ("b", "c", "d", "e", "h", "l", None, "a")
_PAIRS = (("b", "c"), ("d", "e"), ("h", "l"))
_COND = ("not f & 0x40", "f & 0x40", "not f & 0x01", "f & 0x01",
         "not f & 0x04", "f & 0x04", "not f & 0x80", "f & 0x80")
_REGS = ("a", "f", "b", "c", "d", "e", "h", "l", "sp")
_WORD = re.compile(r"\b(a|f|b|c|d|e|h|l|sp)\b")
_SMC_EXIT = "@exit"         # placeholder: the early way out of a block a store patched


def _rd(dst, addr, off):
    return [f"x = {addr}", f"{dst} = rd(x, t + {off}) if RK[x >> 8] else mem[x]"]


def _wr(addr, val, off):
    # WK 1: a device's page (or ROM, or a hole); 2: RAM holding compiled code,
    # where only a byte of that code (CODE) needs the slow path; 3: the
    # dual-port RAM with the main board's writes pending (the board's path).
    return [f"x = {addr}", f"if WK[x >> 8] and (WK[x >> 8] != 2 or CODE[x]): wr(x, {val}, t + {off})",
            f"else: mem[x] = {val}"]


def _push(hi, lo, off):
    return (["sp = (sp - 1) & 0xFFFF"] + _wr("sp", hi, off) +
            ["sp = (sp - 1) & 0xFFFF"] + _wr("sp", lo, off))


def _pop(hi, lo, off):
    return _rd(lo, "sp", off) + ["sp = (sp + 1) & 0xFFFF"] + _rd(hi, "sp", off) + ["sp = (sp + 1) & 0xFFFF"]


def _get_rp(i):
    if i == 3:
        return "sp"
    hi, lo = _PAIRS[i]
    return f"({hi} << 8 | {lo})"


def _set_rp(i, expr):
    if i == 3:
        return [f"sp = {expr}"]
    hi, lo = _PAIRS[i]
    return [f"w = {expr}", f"{hi} = w >> 8", f"{lo} = w & 0xFF"]


def _alu(k, v):
    """Accumulator operation k (ADD ADC SUB SBB ANA XRA ORA CMP) with operand v."""
    if k == 0:
        return [f"v = {v}", "f = ADDF[a << 8 | v]", "a = (a + v) & 0xFF"]
    if k == 1:
        return [f"v = {v}", "cy = f & 1", "f = ADDF[cy << 16 | a << 8 | v]", "a = (a + v + cy) & 0xFF"]
    if k == 2:
        return [f"v = {v}", "f = SUBF[a << 8 | v]", "a = (a - v) & 0xFF"]
    if k == 3:
        return [f"v = {v}", "cy = f & 1", "f = SUBF[cy << 16 | a << 8 | v]", "a = (a - v - cy) & 0xFF"]
    if k == 4:
        return [f"a &= {v}", "f = ANDF[a]"]
    if k == 5:
        return [f"a ^= {v}", "f = ORF[a]"]
    if k == 6:
        return [f"a |= {v}", "f = ORF[a]"]
    return [f"f = SUBF[a << 8 | {v}]"]


def ret_end(lines):
    """An instruction that ends its block (it sets npc and dt itself)."""
    return lines, True


# One generator per family of i8085_ops.OPS (the family names of its
# declarations): Python lines for one instruction, given its operands
# (args), operand bytes (b1, b2, imm16 = b2:b1), its start `off` T-states into
# the block, the next address and the T-states at its end (not taken / taken).
# Each returns (lines, ends_block).
GENERATORS = {}


def family(*names):
    def register(fn):
        for n in names:
            assert n not in GENERATORS, n
            GENERATORS[n] = fn
        return fn
    return register


@family("nop")
def _gen_nop(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return [], False


@family("lxi")
def _gen_lxi(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _set_rp(args[0], str(imm16)), False


@family("inx")
def _gen_inx(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    i = args[0]
    return ([f"w = {_get_rp(i)} + 1", "f = (f & 0xDF) | (0x20 if w > 0xFFFF else 0)"]
            + _set_rp(i, "w & 0xFFFF")), False


@family("dcx")
def _gen_dcx(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    i = args[0]
    return ([f"w = {_get_rp(i)} - 1", "f = (f & 0xDF) | (0x20 if w < 0 else 0)"]
            + _set_rp(i, "w & 0xFFFF")), False


@family("dad")
def _gen_dad(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ([f"w = (h << 8 | l) + {_get_rp(args[0])}", "f = (f & 0xFE) | (w >> 16)"]
            + _set_rp(2, "w & 0xFFFF")), False


@family("stax")
def _gen_stax(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _wr(_get_rp(args[0]), "a", off), False


@family("ldax")
def _gen_ldax(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _rd("a", _get_rp(args[0]), off), False


@family("inr", "dcr")
def _gen_inr(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    table, delta = ("INRF", "+ 1") if fam == "inr" else ("DCRF", "- 1")
    i = args[0]
    if i == 6:
        return (_rd("v", "h << 8 | l", off) + [f"f = (f & 1) | {table}[v]", f"v = (v {delta}) & 0xFF"]
                + ["if WK[x >> 8]: wr(x, v, t + %d)" % off, "else: mem[x] = v"]), False
    r = _RNAME[i]
    return [f"f = (f & 1) | {table}[{r}]", f"{r} = ({r} {delta}) & 0xFF"], False


@family("mvi")
def _gen_mvi(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    i = args[0]
    if i == 6:
        return _wr("h << 8 | l", str(b1), off), False
    return [f"{_RNAME[i]} = {b1}"], False


@family("rlc")
def _gen_rlc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["f = (f & 0xFE) | (a >> 7)", "a = ((a << 1) | (a >> 7)) & 0xFF"], False


@family("rrc")
def _gen_rrc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["f = (f & 0xFE) | (a & 1)", "a = ((a >> 1) | (a << 7)) & 0xFF"], False


@family("ral")
def _gen_ral(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["w = (a << 1) | (f & 1)", "f = (f & 0xFE) | (w >> 8)", "a = w & 0xFF"], False


@family("rar")
def _gen_rar(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["w = (a >> 1) | ((f & 1) << 7)", "f = (f & 0xFE) | (a & 1)", "a = w"], False


@family("shld")
def _gen_shld(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _wr(str(imm16), "l", off) + _wr(str((imm16 + 1) & 0xFFFF), "h", off), False


@family("lhld")
def _gen_lhld(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _rd("l", str(imm16), off) + _rd("h", str((imm16 + 1) & 0xFFFF), off), False


@family("sta")
def _gen_sta(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _wr(str(imm16), "a", off), False


@family("lda")
def _gen_lda(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _rd("a", str(imm16), off), False


@family("daa")
def _gen_daa(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["a, f = DAA[(f & 0x11) << 8 | a]"], False


@family("cma")
def _gen_cma(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["a ^= 0xFF"], False


@family("stc")
def _gen_stc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["f |= 1"], False


@family("cmc")
def _gen_cmc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["f ^= 1"], False


@family("rim")
def _gen_rim(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["a = cpu.read_rim()"], False


@family("sim")
def _gen_sim(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(["cpu.write_sim(a)", f"npc = {nxt}", f"dt = {end_t}"])


@family("hlt")
def _gen_hlt(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(["cpu.halted = True", f"npc = {nxt}", f"dt = {end_t}"])


@family("mov")
def _gen_mov(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    d, s = args
    if s == 6:
        return _rd(_RNAME[d], "h << 8 | l", off), False
    if d == 6:
        return _wr("h << 8 | l", _RNAME[s], off), False
    if d == s:
        return [], False
    return [f"{_RNAME[d]} = {_RNAME[s]}"], False


@family("alu")
def _gen_alu(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    k, s = args
    if s == 6:
        return _rd("m", "h << 8 | l", off) + _alu(k, "m"), False
    return _alu(k, _RNAME[s]), False


@family("alui")
def _gen_alui(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _alu(args[0], str(b1)), False


@family("jmp")
def _gen_jmp(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end([f"npc = {imm16}", f"dt = {end_t}"])


@family("jcc")
def _gen_jcc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end([f"if {_COND[args[0]]}: npc = {imm16}; dt = {jmp_t}",
                    f"else: npc = {nxt}; dt = {end_t}"])


@family("jk")
def _gen_jk(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    cond = "f & 0x20" if args[0] else "not f & 0x20"
    return ret_end([f"if {cond}: npc = {imm16}; dt = {jmp_t}", f"else: npc = {nxt}; dt = {end_t}"])


@family("call")
def _gen_call(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(_push(str(nxt >> 8), str(nxt & 0xFF), off) + [f"npc = {imm16}", f"dt = {end_t}"])


def _taken_or_not(cond, body, nxt, end_t):
    """A conditional call, return or restart: `body` when cond holds, else
    on to the next instruction at the not-taken T-states."""
    return ret_end([f"if {cond}:"] + ["    " + x for x in body] + ["else:", f"    npc = {nxt}", f"    dt = {end_t}"])


@family("ccc")
def _gen_ccc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    body = _push(str(nxt >> 8), str(nxt & 0xFF), off) + [f"npc = {imm16}", f"dt = {jmp_t}"]
    return _taken_or_not(_COND[args[0]], body, nxt, end_t)


@family("ret")
def _gen_ret(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(_pop("hi", "lo", off) + ["npc = hi << 8 | lo", f"dt = {end_t}"])


@family("rcc")
def _gen_rcc(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    body = _pop("hi", "lo", off) + ["npc = hi << 8 | lo", f"dt = {jmp_t}"]
    return _taken_or_not(_COND[args[0]], body, nxt, end_t)


@family("rst")
def _gen_rst(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(_push(str(nxt >> 8), str(nxt & 0xFF), off) + [f"npc = {args[0] * 8}", f"dt = {end_t}"])


@family("rstv")
def _gen_rstv(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    body = _push(str(nxt >> 8), str(nxt & 0xFF), off) + ["npc = 0x40", f"dt = {jmp_t}"]
    return _taken_or_not("f & 0x02", body, nxt, end_t)


@family("pop")
def _gen_pop(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    i = args[0]
    if i == 3:
        return _pop("a", "f", off) + ["f &= 0xF7"], False
    hi, lo = _PAIRS[i]
    return _pop(hi, lo, off), False


@family("push")
def _gen_push(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    i = args[0]
    hi, lo = ("a", "f") if i == 3 else _PAIRS[i]
    return _push(hi, lo, off), False


@family("out")
def _gen_out(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end([f"cpu.on_out({b1}, a, t + {off})", f"npc = {nxt}", f"dt = {end_t}"])


@family("in")
def _gen_in(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return [f"a = cpu.on_in({b1}, t + {off})"], False


@family("xthl")
def _gen_xthl(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return (_rd("lo", "sp", off) + _rd("hi", "(sp + 1) & 0xFFFF", off) + _wr("sp", "l", off)
            + _wr("(sp + 1) & 0xFFFF", "h", off) + ["h = hi", "l = lo"]), False


@family("pchl")
def _gen_pchl(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(["npc = h << 8 | l", f"dt = {end_t}"])


@family("xchg")
def _gen_xchg(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["d, h = h, d", "e, l = l, e"], False


@family("di")
def _gen_di(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["cpu.ie = False"], False


@family("ei")
def _gen_ei(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ret_end(["cpu.ei_pending = True", f"npc = {nxt}", f"dt = {end_t}"])


@family("sphl")
def _gen_sphl(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["sp = h << 8 | l"], False


@family("dsub")
def _gen_dsub(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return (["hl = h << 8 | l", "bc = b << 8 | c", "w = hl - bc", "r = w & 0xFFFF",
             "fl = (r >> 8) & 0x80 | (0x40 if r == 0 else 0) | (SZP[r & 0xFF] & 0x04) | (1 if w < 0 else 0)",
             "fl |= 0x10 if (hl & 0xFFF) < (bc & 0xFFF) else 0",
             "fl |= 0x02 if (hl ^ bc) & (hl ^ r) & 0x8000 else 0",
             "fl |= 0x20 if bool(fl & 0x80) != bool(fl & 0x02) else 0",
             "f = fl", "h = r >> 8", "l = r & 0xFF"]), False


@family("arhl")
def _gen_arhl(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["f = (f & 0xFE) | (l & 1)", "w = (h << 8 | l)", "w = (w >> 1) | (w & 0x8000)",
            "h = w >> 8", "l = w & 0xFF"], False


@family("rdel")
def _gen_rdel(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return ["w = (d << 8 | e)", "r = ((w << 1) | (f & 1)) & 0xFFFF",
            "f = (f & 0xFC) | (w >> 15) | (0x02 if (w ^ r) & 0x8000 else 0)",
            "d = r >> 8", "e = r & 0xFF"], False


@family("ldhi")
def _gen_ldhi(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _set_rp(1, f"((h << 8 | l) + {b1}) & 0xFFFF"), False


@family("ldsi")
def _gen_ldsi(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _set_rp(1, f"(sp + {b1}) & 0xFFFF"), False


@family("shlx")
def _gen_shlx(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _wr("d << 8 | e", "l", off) + _wr("((d << 8 | e) + 1) & 0xFFFF", "h", off), False


@family("lhlx")
def _gen_lhlx(fam, args, b1, b2, off, nxt, imm16, end_t, jmp_t):
    return _rd("lo", "d << 8 | e", off) + _rd("h", "((d << 8 | e) + 1) & 0xFFFF", off) + ["l = lo"], False


def gen(op, pc, b1, b2, off):
    """Python lines for one instruction at `pc` (operand bytes b1, b2), its
    start `off` T-states into the block.  Returns (lines, ends_block); an
    ending instruction sets `npc` and `dt` (T-states of the block so far
    plus its own) itself."""
    return GENERATORS[op.family](op.family, op.args, b1, b2, off, (pc + op.size) & 0xFFFF, b1 | b2 << 8,
                                 off + op.t, off + op.t_taken)


assert {o.family for o in OPS} == set(GENERATORS), {o.family for o in OPS} ^ set(GENERATORS)


def _daa_table():
    out = []
    for key in range(0x1200):
        fl, a = key >> 8, key & 0xFF
        cy, ac = fl & 1, fl & 0x10
        corr = 0
        if (a & 15) > 9 or ac:
            corr |= 0x06
        if a > 0x99 or cy or (a >> 4 >= 9 and (a & 15) > 9):
            corr |= 0x60
        if a > 0x99 or cy:
            cy = 1
        r = (a + corr) & 0xFF
        f = SZP[r] | cy | (AC_ if (a & 15) + (corr & 15) > 15 else 0)
        if (a ^ r) & (corr ^ r) & 0x80:
            f |= V_
        if bool(f & S_) != bool(f & V_):
            f |= K_
        out.append((r, f))
    return tuple(out)


DAA = _daa_table()
MAX_BLOCK = 24
_SERVED, _TAKEN, _HALTED, _WOKE = "served", "taken", "halted", "woke"      # I8085._between_blocks


class Block:
    __slots__ = ("fn", "tmax", "pages", "count", "source", "offsets", "lo", "length")


class I8085(Lines, EdgeTaker):
    """The core.  `mem` is the 64 KB address space as one bytearray; pages
    marked in `rk` / `wk` (one byte per 256-byte page, nonzero = slow) go
    through `on_read(addr, t)` / `on_write(addr, value, t)` instead."""

    PART = "8085A"
    INPUTS = {pin: (lambda self, level, pin=pin: self.set_pin(pin, level))
              for pin in ("trap", "rst75", "rst65", "rst55", "intr")}
    # The compiled code and what marks its pages (wk = 2) are a cache, and
    # the slow-page marks are the board's and its instruments' (a probe
    # routes the dual-port RAM's reads through its tap): a snapshot leaves
    # them out, the loading board sets its own and the core compiles again.
    SNAPSHOT_SKIP = ("_blocks", "_singles", "_code_pages", "code_map", "rk", "wk", "breakpoints", "on_break",
                     "_bp_resume", "_nat", "native_mmio", "pending", "on_physics", "watch_pc", "watch_sp")
    # What a state file may set these to: the native loop indexes the
    # memory with them, unchecked.
    SNAPSHOT_RANGES = {**{r: (0, 0xFF) for r in ("a", "f", "b", "c", "d", "e", "h", "l")},
                       "sp": (0, 0xFFFF), "pc": (0, 0xFFFF), "masks": (0, 0xFF),
                       "t": (0, (1 << 62) - 1), "icount": (0, (1 << 62) - 1), "limit": (0, (1 << 62) - 1)}

    def __init__(self, mem=None, on_read=None, on_write=None, on_in=None, on_out=None, native=None):
        self.name = "i8085"
        self.mem = mem if mem is not None else bytearray(0x10000)
        self.rk = bytearray(256)
        self.wk = bytearray(256)
        # The generated code calls these directly (no wrapper in between);
        # on_read and on_in must answer 0-255.
        self.on_read = on_read or (lambda addr, t: 0xFF)
        self.on_write = on_write or (lambda addr, value, t: None)
        self.on_in = on_in or (lambda port, t: 0xFF)
        self.on_out = on_out or (lambda port, value, t: None)
        self.on_sod = None           # callback(level)
        self.intr_vector = None      # callback() -> instruction bytes put on the bus by INTA
        # Instruments (emulator/probe.py): None costs one test per run() / interrupt.
        self.on_ack = None           # callback(pin): an interrupt acknowledged, before the push
        self.on_block = None         # callback(): after every block or single step while set
        self.on_edge = None          # callback(level, T-state): the handed timer's edges, watched (the probe)
        # on_watch() at the first block boundary where pc and sp are these
        # (the probe's watch for a handler's return); the native loop keeps
        # running while one is set (-1: none).
        self.watch_pc = self.watch_sp = -1
        self.on_watch = None
        # A debugger's: addresses to stop before (run() returns there, short of
        # its limit), and on_break(pc) told when it does.
        self.breakpoints = set()
        self.on_break = None
        self._bp_resume = None
        self._blocks = {}
        self._singles = {}
        self._code_pages = {}
        self.code_map = bytearray(0x10000)   # per byte: how many compiled blocks hold it (255: many)
        self.smc = False             # a store hit the bytes of the block being run
        self._run_lo = self._run_len = 0
        # The native loop (i8085_native.py), unless the reference path is
        # asked for (SCARA86_REFERENCE=1); `native_mmio`: (page, ServoIO)
        # whose registers it may touch itself, set by the board.
        from .. import native as native_paths
        self.native = native_paths.enabled() if native is None else bool(native and _N.available())
        self.native_mmio = None
        self.pending = None          # the board's pending dual-port RAM writes (i8085_native.PENDING_PAGE)
        self.on_physics = None       # callback(master tick): the physics brought up to it (i8085_native.PHYSICS_DUE)
        self._nat = None
        self.reset()

    # --- state ------------------------------------------------------------
    def reset(self) -> None:
        self.a = self.f = self.b = self.c = self.d = self.e = self.h = self.l = 0
        self.sp = 0
        self.pc = 0
        self.t = 0                   # T-states since power-on
        self.halted_t = 0            # of which halted (waiting for an interrupt)
        self.icount = 0
        self.limit = 0
        self.ie = False
        self.ei_pending = False
        self.halted = False
        self.masks = 0x07            # M7.5 M6.5 M5.5 set after RESET
        self.r75 = False             # the RST 7.5 latch
        self.pins = {"trap": False, "rst75": False, "rst65": False, "rst55": False, "intr": False}
        self._trap_latch = False
        self._ie_before_trap = None
        self.sid = 0
        self.sod = 0
        # RST 7.5's rising edges from a periodic source that hands them to the
        # core (the 8155's timer: I8155.announce_rises_to) instead of clock events:
        # the T-state of the next one (NO_RISE: none) and the period (0: once).
        # The core cuts its blocks there as at a limit and latches the edge at
        # the first boundary at or after it -- where the edge's event would
        # have ended the run -- so the run is the event's, without the event.
        # `fall_at` / `on_edge`: for an instrument that watches the line (the
        # probe): both edges go to on_edge(level, T-state) at their boundary.
        self.rise_at = NO_RISE
        self.rise_period = 0
        self.fall_at = NO_RISE

    # --- RST 7.5 takes announced edges (wiring.EdgeTaker) -------------------
    def announce(self, rise: int, period: int, fall: int) -> None:
        self.rise_at, self.rise_period, self.fall_at = rise, period, fall

    def withdraw(self) -> None:
        self.rise_at = self.fall_at = NO_RISE
        self.rise_period = 0

    def watch(self, on_edge) -> None:
        self.on_edge = on_edge

    def level(self) -> bool:
        return self.pins["rst75"]

    # --- the timer's edges handed to the core -------------------------------
    def _edges(self, falls_only: bool = False) -> None:
        """At a boundary: the handed edges due by now (a fall carried out
        just before its rise unless watched)."""
        while ((self.t >= self.rise_at and not falls_only)
               or (self.on_edge is not None and self.t >= self.fall_at and self.fall_at < self.rise_at)):
            if self.fall_at < self.rise_at:
                at, self.fall_at = self.fall_at, self.fall_at + self.rise_period if self.rise_period else NO_RISE
                if self.on_edge is not None:
                    self.on_edge(False, at)
                else:
                    self.pins["rst75"] = False
                continue
            at, self.rise_at = self.rise_at, self.rise_at + self.rise_period if self.rise_period else NO_RISE
            if self.on_edge is not None:
                self.on_edge(True, at)
            else:
                self.pins["rst75"] = True
                self.r75 = True

    def _edge_due(self) -> bool:
        """A handed edge to take at this boundary (a fall only when watched:
        else it is carried out just before its rise)."""
        return self.t >= self.rise_at or (self.on_edge is not None and self.t >= self.fall_at)

    def _wake_limit(self) -> int:
        """Where a halted core stops waiting: the limit, or a handed edge."""
        w = min(self.limit, self.rise_at)
        return min(w, self.fall_at) if self.on_edge is not None else w

    # --- memory helpers for the generated code ----------------------------
    def wr(self, addr, value, t):
        page = addr >> 8
        starts = self._code_pages.get(page)
        if starts is not None:
            plain = self.wk[page] == 2               # RAM that only holds compiled code
            if not plain:
                self._invalidate_page(page)          # (a device's page: the device decides what it holds)
            elif self.mem[addr] != value:
                # Only the blocks whose bytes hold this address are dropped
                # (data beside a loop in its page keeps the loop compiled);
                # a byte written with the value it has changes nothing.
                if (addr - self._run_lo) & 0xFFFF < self._run_len:
                    self.smc = True                  # into the block being run: it stops after this instruction
                self._invalidate_at(page, starts, addr)
            if plain:
                self.mem[addr] = value
                return
        self.on_write(addr, value, t)

    def _drop(self, cache: dict, start: int) -> None:
        blk = cache.pop(start, None)
        if blk is None:
            return
        cm = self.code_map
        for k in range(blk.length):
            a = (blk.lo + k) & 0xFFFF
            if 0 < cm[a] < 255:              # (a saturated count stays: the slow path, always right)
                cm[a] -= 1

    def _invalidate_at(self, page: int, starts: set, addr: int) -> None:
        for start in list(starts):
            for cache in (self._blocks, self._singles):
                blk = cache.get(start)
                if blk is not None and (addr - blk.lo) & 0xFFFF < blk.length:
                    self._drop(cache, start)
            if start not in self._blocks and start not in self._singles:
                starts.discard(start)
        if not starts:
            del self._code_pages[page]
            if self.wk[page] == 2:
                self.wk[page] = 0

    def write_memory(self, addr: int, data: bytes) -> None:
        """Host-side write (loading programs): drops compiled code it covers."""
        for i, byte in enumerate(data):
            a = (addr + i) & 0xFFFF
            if (a >> 8) in self._code_pages:
                self._invalidate_page(a >> 8)
            self.mem[a] = byte

    # --- interrupts -------------------------------------------------------
    def set_pin(self, name: str, level: bool) -> None:
        was = self.pins[name]
        self.pins[name] = bool(level)
        if name == "rst75" and level and not was:
            self.r75 = True
        if name == "trap":
            if level and not was:
                self._trap_latch = True
            elif not level:
                self._trap_latch = False

    def read_rim(self) -> int:
        ie = self.ie
        if self._ie_before_trap is not None:       # the first RIM after TRAP tells the old IE
            ie, self._ie_before_trap = self._ie_before_trap, None
        return ((self.sid & 1) << 7 | (0x40 if self.r75 else 0) | (0x20 if self.pins["rst65"] else 0)
                | (0x10 if self.pins["rst55"] else 0) | (0x08 if ie else 0) | self.masks)

    def write_sim(self, a: int) -> None:
        if a & 0x08:
            self.masks = a & 0x07
        if a & 0x10:
            self.r75 = False
        if a & 0x40:
            self.sod = a >> 7
            if self.on_sod:
                self.on_sod(self.sod)

    def _pending(self):
        """The interrupt the core would take now, by priority, or None."""
        if self._trap_latch and self.pins["trap"]:
            return "trap"
        if not self.ie:
            return None
        m = self.masks
        if self.r75 and not m & 4:
            return "rst75"
        if self.pins["rst65"] and not m & 2:
            return "rst65"
        if self.pins["rst55"] and not m & 1:
            return "rst55"
        if self.pins["intr"]:
            return "intr"
        return None

    def _take(self, which) -> None:
        if self.on_ack is not None:
            self.on_ack(which)
        self.halted = False
        if which == "trap":
            self._trap_latch = False
            self._ie_before_trap = self.ie
            self.ie = False
            self._restart(0x24)
            return
        self.ie = False
        if which == "rst75":
            self.r75 = False
            self._restart(0x3C)
        elif which == "rst65":
            self._restart(0x34)
        elif which == "rst55":
            self._restart(0x2C)
        else:
            code = bytes(self.intr_vector()) if self.intr_vector else b"\xff"   # open bus: RST 7
            op = OPS[code[0]]
            if op.family == "rst":
                self._restart(op.args[0] * 8)
            elif op.family == "call":
                self._push_pc()
                self.pc = code[1] | code[2] << 8
                self.t += op.t
            else:
                raise ValueError(f"INTA: the bus supplied {op.mnemonic}; the 8085 expects RST n or CALL")

    def _push_pc(self) -> None:
        for byte in (self.pc >> 8, self.pc & 0xFF):
            self.sp = (self.sp - 1) & 0xFFFF
            if self.wk[self.sp >> 8]:
                self.wr(self.sp, byte, self.t)
            else:
                self.mem[self.sp] = byte

    def _restart(self, vector: int) -> None:
        self._push_pc()
        self.pc = vector
        self.t += ACK_RESTART

    # --- running ----------------------------------------------------------
    def run(self, limit: int) -> None:
        """Run until T-state `limit` (which a device may lower by setting
        `self.limit` while the core runs)."""
        self.limit = limit
        if self.native and not self.breakpoints and self.on_block is None:
            self._run_native()
            return
        blocks = self._blocks
        observe = self.on_block
        while self.t < self.limit:
            if self._edge_due():
                self._edges()
            between = self._between_blocks()
            if between is not None:
                if between is _HALTED:
                    return
                if between is _SERVED:
                    if observe is not None:
                        observe()
                    if self.watch_pc >= 0:
                        self._watched()
                continue
            blk = blocks.get(self.pc)
            if blk is None:
                blk = self._compile(self.pc, MAX_BLOCK)
                blocks[self.pc] = blk
            if self.t + blk.tmax > min(self.limit, self.rise_at):
                blk = self._single(self.pc)         # (near the limit, or a handed edge: one at a time)
            if self.breakpoints:
                if self.pc in self.breakpoints and self._bp_resume != self.pc:
                    self._bp_resume = self.pc
                    if self.on_break is not None:
                        self.on_break(self.pc)
                    return                           # (short of the limit: the machine stops here)
                self._bp_resume = None
                if any(blk.lo < b < blk.lo + blk.length for b in self.breakpoints):
                    blk = self._single(self.pc)       # (a breakpoint inside: one instruction at a time)
            self._exec(blk)
            if observe is not None:
                observe()
            if self.watch_pc >= 0:
                self._watched()
        if self.on_edge is not None and self.t >= self.fall_at:
            self._edges(falls_only=True)             # (a watched fall, before the instrument reads past it)

    def _watched(self) -> None:
        """on_watch(), if this boundary is the watched one."""
        if self.pc == self.watch_pc and self.sp == self.watch_sp and self.on_watch is not None:
            self.on_watch()

    def _between_blocks(self):
        """What the core does before its next block: EI's shielded
        instruction (_SERVED), an interrupt's acknowledge (_TAKEN), HLT's
        wait to the limit (_HALTED), or nothing (None: run the block at pc)."""
        if self.ei_pending:
            self.ei_pending = False
            self._exec(self._single(self.pc))        # the instruction after EI is shielded
            self.ie = True
            return _SERVED
        which = self._pending()
        if which is not None:
            self._take(which)
            return _TAKEN
        if self.halted:
            wake = self._wake_limit()
            self.halted_t += wake - self.t
            self.t = wake                            # nothing to do until an interrupt (or a handed edge)
            return _HALTED if wake >= self.limit else _WOKE
        return None

    def _native_arrays(self):
        """The native loop's state array and views of this core's memory and
        marks (made again when a snapshot's load replaced a buffer)."""
        mmio = self.native_mmio
        io = mmio[1] if mmio is not None else None
        nat = self._nat
        if (nat is not None and nat[0] is self.mem and nat[1] is self.rk and nat[2] is self.wk
                and nat[3] is self.code_map and nat[4] is io
                and (io is None or (nat[5] is io.regs and nat[6] == (io.on_dac is None, io.observed)))
                and nat[9] is self.pending):
            return nat[7], nat[8]
        N = _N
        st = np.zeros(N.NSTATE, np.int64)
        if io is not None:
            regs = io.regs
            sio_r, sio_w = io.native_offsets()
            st[N.MMIO] = mmio[0]
        else:
            regs = np.zeros((1, 1), np.int64)
            sio_r = sio_w = np.zeros(256, np.uint8)
            st[N.MMIO] = -1
        u8 = np.uint8
        pend = self.pending
        if pend is None:                     # (a bare core: nothing pending, no physics)
            pend = np.zeros(_N.P_HEAD, np.int64)
            pend[_N.P_PHYSICS] = _N.NO_PHYSICS
        arrays = (np.frombuffer(self.mem, u8), np.frombuffer(self.rk, u8), np.frombuffer(self.wk, u8),
                  np.frombuffer(self.code_map, u8), regs, sio_r, sio_w, pend)
        self._nat = (self.mem, self.rk, self.wk, self.code_map, io, io.regs if io is not None else None,
                     None if io is None else (io.on_dac is None, io.observed), st, arrays, self.pending)
        return st, arrays

    def _run_native(self) -> None:
        """run() through the native loop, which does the reference's work
        between blocks itself (i8085_native's docstring); what it hands
        back -- an acknowledge it leaves to Python, an instruction it
        cannot run, the arm's physics due -- the reference's own code does."""
        N = _N
        BLEFT, BLO, BLEN, SHIELD, IRQ, HALTED_T, run = N.BLEFT, N.BLO, N.BLEN, N.SHIELD, N.IRQ, N.HALTED_T, N.run
        AT_LIMIT, AT_BOUNDARY, PHYSICS_DUE = N.AT_LIMIT, N.AT_BOUNDARY, N.PHYSICS_DUE
        if self.t >= self.limit:
            return
        if self._edge_due():
            self._edges()
        if (self.halted and not self.ei_pending and self._pending() is None
                and self._wake_limit() >= self.limit):
            self.halted_t += self.limit - self.t      # (the wait, without entering the loop)
            self.t = self.limit
            return
        st, arrays = self._native_arrays()
        st[BLEFT] = 0
        st[SHIELD] = 0
        st[N.ACK_PYTHON] = self.on_ack is not None
        st[N.EDGE_PYTHON] = self.on_edge is not None
        pins = self.pins
        while True:
            # (in the order of the state array's slots: i8085_native.REGS)
            st[:BLEFT] = (self.a, self.f, self.b, self.c, self.d, self.e, self.h, self.l, self.sp, self.pc,
                          self.t, self.icount, self.limit, self.ie, self.halted, self.ei_pending)
            st[IRQ] = ((self.r75 and N.IRQ_R75) | (pins["rst65"] and N.IRQ_RST65) | (pins["rst55"] and N.IRQ_RST55)
                       | (pins["intr"] and N.IRQ_INTR) | (self._trap_latch and pins["trap"] and N.IRQ_TRAP))
            st[N.MASKS] = self.masks
            st[HALTED_T] = 0
            st[N.RISE], st[N.RPERIOD], st[N.FALL], st[N.RISEN] = self.rise_at, self.rise_period, self.fall_at, 0
            st[N.WATCH_PC], st[N.WATCH_SP] = self.watch_pc, self.watch_sp
            why = run(st, *arrays)
            (self.a, self.f, self.b, self.c, self.d, self.e, self.h, self.l, self.sp, self.pc, self.t,
             self.icount, _, ie, halted, ei_pending) = st[:BLEFT].tolist()
            self.ie, self.halted, self.ei_pending = ie != 0, halted != 0, ei_pending != 0
            self.r75 = bool(st[IRQ] & N.IRQ_R75)
            self.halted_t += int(st[HALTED_T])
            self.rise_at, self.fall_at = int(st[N.RISE]), int(st[N.FALL])
            if st[N.RISEN]:
                pins["rst75"] = True
            if why == AT_LIMIT:
                if self.on_edge is not None and self.t >= self.fall_at:
                    self._edges(falls_only=True)
                return
            if why == AT_BOUNDARY:
                # An acknowledge the loop leaves to Python (TRAP, INTR, an
                # observer, a slow stack), a watched edge or return: the
                # reference's boundary, as often as it takes.
                while True:
                    if self.watch_pc >= 0:
                        self._watched()
                    if self.t >= self.limit:
                        if self.on_edge is not None and self.t >= self.fall_at:
                            self._edges(falls_only=True)
                        return
                    if self._edge_due():
                        self._edges()
                    between = self._between_blocks()
                    if between is _HALTED:
                        return
                    if between is None:
                        break
            elif why == PHYSICS_DUE:
                # The arm brought up to this instruction's start (as the
                # board's slow path does for the reference core), then on.
                self.on_physics(self.t * int(self.pending[N.P_TPC]))
            else:
                # NEEDS_PYTHON: this one instruction by the reference; the
                # native block goes on after it (no interrupt looked at in
                # between, as in the reference's block) unless it changed
                # the block's own bytes.
                lo, ln = int(st[BLO]), int(st[BLEN])
                before = self._span(lo, ln)
                self._exec(self._single(self.pc))
                st[BLEFT] -= 1
                if st[SHIELD]:
                    st[SHIELD] = 0             # (EI's shielded instruction)
                    self.ie = True
                if st[BLEFT] and self._span(lo, ln) != before:
                    st[BLEFT] = 0

    def _span(self, lo: int, n: int) -> bytes:
        end = lo + n
        if end <= 0x10000:
            return bytes(self.mem[lo:end])
        return bytes(self.mem[lo:]) + bytes(self.mem[:end - 0x10000])

    def _exec(self, blk) -> None:
        """Run a compiled block; a store into its own bytes ends it after
        that instruction (the generated code looks at `smc`)."""
        self._run_lo, self._run_len = blk.lo, blk.length
        blk.fn(self)
        self._run_len = 0

    def step(self) -> None:
        """Exactly one instruction (or one interrupt acknowledge)."""
        if self._edge_due():
            self._edges()
        if self.ei_pending:
            self.ei_pending = False
            self._exec(self._single(self.pc))
            self.ie = True
            if self.watch_pc >= 0:
                self._watched()
            return
        which = self._pending()
        if which is not None:
            self._take(which)
            return
        if not self.halted:
            self._exec(self._single(self.pc))
            if self.on_block is not None:
                self.on_block()
            if self.watch_pc >= 0:
                self._watched()

    def _single(self, pc):
        blk = self._singles.get(pc)
        if blk is None:
            blk = self._compile(pc, 1)
            self._singles[pc] = blk
        return blk

    # --- the block compiler -----------------------------------------------
    def _compile(self, pc: int, max_len: int) -> Block:
        mem = self.mem
        lines = []
        off = 0
        tmax = 0
        n = 0
        p = pc
        ended = False
        pages = set()
        offsets = {}                                 # T-states into the block -> the instruction's address
        while n < max_len:
            offsets[off] = p
            op = OPS[mem[p]]
            b1, b2 = mem[(p + 1) & 0xFFFF], mem[(p + 2) & 0xFFFF]
            for k in range(op.size):
                pages.add(((p + k) & 0xFFFF) >> 8)
            body, ended = gen(op, p, b1, b2, off)
            lines.extend(body)
            n += 1
            tmax = off + max(op.t, op.t_taken)
            off += op.t
            p = (p + op.size) & 0xFFFF
            if ended:
                break
            if any("wr(" in x for x in body):
                # A store that patched this block's bytes: the block ends after
                # this instruction, and the next instruction is fetched again.
                lines.append(f"if cpu.smc: {_SMC_EXIT} {p} {off} {n}")
        if not ended:
            lines += [f"npc = {p}", f"dt = {off}"]
        used = sorted(set(_WORD.findall("\n".join(lines))), key=_REGS.index)
        back = "; ".join(f"cpu.{r} = {r}" for r in used)
        for k, x in enumerate(lines):
            if _SMC_EXIT in x:
                npc, dt, done = x.split(_SMC_EXIT)[1].split()
                lines[k] = (f"if cpu.smc: cpu.smc = False; {back + '; ' if back else ''}cpu.pc = {npc}; "
                            f"cpu.t = t + {dt}; cpu.icount += {done}; return")
        src = ["def block(cpu):"]
        src += [f"    {r} = cpu.{r}" for r in used]
        src += ["    t = cpu.t", "    mem = cpu.mem", "    RK = cpu.rk", "    WK = cpu.wk", "    CODE = cpu.code_map",
                "    rd = cpu.on_read", "    wr = cpu.wr"]
        src += ["    " + x for x in lines]
        src += [f"    cpu.{r} = {r}" for r in used]
        src += ["    cpu.pc = npc", "    cpu.t = t + dt", f"    cpu.icount += {n}"]
        code = "\n".join(src)
        env = {"SZP": SZP, "ADDF": ADDF, "SUBF": SUBF, "INRF": INRF, "DCRF": DCRF,
               "ANDF": ANDF, "ORF": ORF, "DAA": DAA}
        exec(compile(code, f"<8085 block {pc:04X}>", "exec"), env)
        blk = Block()
        blk.fn = env["block"]
        blk.tmax = tmax
        blk.count = n
        blk.source = code
        blk.pages = pages
        blk.offsets = offsets
        blk.lo, blk.length = pc, (p - pc) & 0xFFFF
        cm = self.code_map
        for k in range(blk.length):
            a = (pc + k) & 0xFFFF
            if cm[a] < 255:
                cm[a] += 1
        for page in pages:
            self._code_pages.setdefault(page, set()).add(pc)
            if self.wk[page] == 0:
                self.wk[page] = 2                    # a write here must drop this code
        return blk

    def _invalidate_page(self, page: int) -> None:
        for start in self._code_pages.pop(page, ()):
            self._drop(self._blocks, start)
            self._drop(self._singles, start)
        if self.wk[page] == 2:
            self.wk[page] = 0


# (last: the native loop takes its tables from this module)
from . import i8085_native as _N  # noqa: E402
