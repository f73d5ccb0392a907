"""The 8085 core's code generator: each opcode of `i8085_ops.OPS` as a few
lines of Python source, by instruction family, with the flag tables they
use (the core, i8085.py, compiles a run of them into one function: a
basic block; the native loop, i8085_native.py, takes the same tables).
"""
from __future__ import annotations

import re


from .i8085_ops import OPS

S_, Z_, K_, AC_, P_, V_, CY_ = 0x80, 0x40, 0x20, 0x10, 0x04, 0x02, 0x01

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
