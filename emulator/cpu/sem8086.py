"""8086 semantics where Unicorn (a 386 in real mode) has others.

`special(code)` looks at one instruction's bytes when its block is
decoded and returns the handler that carries it out the 8086's way, or
None when Unicorn's result is the 8086's.  The CPU (i8086.py) hooks a
handler's address alone, so the rest of the code runs in Unicorn at full
speed; the handler reads and writes Unicorn's registers and memory and
moves IP past the instruction (or to its target), and Unicorn goes on
from there.  Every form here is checked against the real-silicon vectors
(tests/emulator/cpu/test_unicorn_semantics.py).

What the 8086 does, from the iAPX 86/88 User's Manual (opcode map, FLAGS
bits 12-15 reading 1) and the sst8086 metadata (the undocumented forms:
60h-6Fh as 70h-7Fh, C0h/C1h/C8h/C9h as C2h/C3h/CAh/CBh, 8Ch/8Eh decoding
two bits of the segment field, C6h/C7h and F6h/F7h /1 ignoring or
aliasing the reg field, FF /7 as FF /6, 0Fh as POP CS, ESC doing nothing
but reading its operand).
"""
from __future__ import annotations

from unicorn import x86_const as U

from . import timing8086

R16 = (U.UC_X86_REG_AX, U.UC_X86_REG_CX, U.UC_X86_REG_DX, U.UC_X86_REG_BX,
       U.UC_X86_REG_SP, U.UC_X86_REG_BP, U.UC_X86_REG_SI, U.UC_X86_REG_DI)
R8 = (U.UC_X86_REG_AL, U.UC_X86_REG_CL, U.UC_X86_REG_DL, U.UC_X86_REG_BL,
      U.UC_X86_REG_AH, U.UC_X86_REG_CH, U.UC_X86_REG_DH, U.UC_X86_REG_BH)
SREG = (U.UC_X86_REG_ES, U.UC_X86_REG_CS, U.UC_X86_REG_SS, U.UC_X86_REG_DS)
SEG_PREFIX = {0x26: 0, 0x2E: 1, 0x36: 2, 0x3E: 3}
OTHER_PREFIX = (0xF0, 0xF2, 0xF3)
FLAGS_ONES = 0xF002            # bits 12-15 and 1 read 1 on an 8086
FLAGS_KEPT = 0x0FD5            # CF PF AF ZF SF TF IF DF OF
OF = 1 << 11                   # the overflow flag


class Insn:
    """One instruction as the handler sees it: prefixes, opcode, ModRM."""

    def __init__(self, uc, lin: int, code: bytes):
        self.uc = uc
        self.lin = lin
        i, self.seg, self.rep = 0, None, False
        while code[i] in SEG_PREFIX or code[i] in OTHER_PREFIX:
            if code[i] in SEG_PREFIX:
                self.seg = SEG_PREFIX[code[i]]
            self.rep |= code[i] in (0xF2, 0xF3)
            i += 1
        self.op = code[i]
        self.code = code
        self.at = i + 1                  # the next byte to decode
        self.ea = None                   # a memory operand's linear address
        self.rd, self.wr = uc.reg_read, uc.reg_write     # (the I8086's own ctypes ones in `run`)

    def byte(self) -> int:
        b = self.code[self.at]
        self.at += 1
        return b

    def word(self) -> int:
        w = self.code[self.at] | self.code[self.at + 1] << 8
        self.at += 2
        return w

    def modrm(self):
        m = self.byte()
        self.mod, self.reg, self.rm = m >> 6, m >> 3 & 7, m & 7
        if self.mod == 3:
            return
        rd = self.uc.reg_read
        bx, bp, si, di = (rd(r) for r in (U.UC_X86_REG_BX, U.UC_X86_REG_BP, U.UC_X86_REG_SI, U.UC_X86_REG_DI))
        base = (bx + si, bx + di, bp + si, bp + di, si, di, bp, bx)[self.rm]
        seg = 2 if self.rm in (2, 3, 6) else 3          # BP-based: SS
        if self.mod == 0 and self.rm == 6:
            base, seg = self.word(), 3
        elif self.mod == 1:
            d = self.byte()
            base += d - 256 if d & 0x80 else d
        elif self.mod == 2:
            base += self.word()
        if self.seg is not None:
            seg = self.seg
        self.ea = ((rd(SREG[seg]) << 4) + (base & 0xFFFF)) & 0xFFFFF

    def get(self, word: bool) -> int:
        if self.mod == 3:
            return self.uc.reg_read((R16 if word else R8)[self.rm])
        return int.from_bytes(self.uc.mem_read(self.ea, 2 if word else 1), "little")

    def put(self, word: bool, value: int) -> None:
        if self.mod == 3:
            self.uc.reg_write((R16 if word else R8)[self.rm], value & (0xFFFF if word else 0xFF))
        else:
            self.uc.mem_write(self.ea, (value & (0xFFFF if word else 0xFF)).to_bytes(2 if word else 1, "little"))

    def next_ip(self) -> int:
        return (self.rd(U.UC_X86_REG_IP) + self.at) & 0xFFFF

    def go(self, ip: int) -> None:
        self.wr(U.UC_X86_REG_EIP, ip & 0xFFFF)


# --- the stack --------------------------------------------------------------
def _push(uc, v: int) -> None:
    sp = (uc.reg_read(U.UC_X86_REG_SP) - 2) & 0xFFFF
    uc.mem_write(((uc.reg_read(U.UC_X86_REG_SS) << 4) + sp) & 0xFFFFF, (v & 0xFFFF).to_bytes(2, "little"))
    uc.reg_write(U.UC_X86_REG_SP, sp)


def _pop(uc) -> int:
    sp = uc.reg_read(U.UC_X86_REG_SP)
    v = int.from_bytes(uc.mem_read(((uc.reg_read(U.UC_X86_REG_SS) << 4) + sp) & 0xFFFFF, 2), "little")
    uc.reg_write(U.UC_X86_REG_SP, (sp + 2) & 0xFFFF)
    return v


def _flags(uc, v: int) -> None:
    uc.reg_write(U.UC_X86_REG_FLAGS, (v & FLAGS_KEPT) | FLAGS_ONES)


def _parity(v: int) -> int:
    return 0x04 if bin(v & 0xFF).count("1") % 2 == 0 else 0


def _logic_flags(uc, v: int, word: bool) -> None:
    """Flags as after a logical operation (TEST, OR): CF = OF = 0, AF 0."""
    v &= 0xFFFF if word else 0xFF
    f = uc.reg_read(U.UC_X86_REG_FLAGS) & ~0x08D5
    f |= _parity(v) | (0x40 if v == 0 else 0) | (0x80 if v >> (15 if word else 7) & 1 else 0)
    uc.reg_write(U.UC_X86_REG_FLAGS, f)


# --- the handlers: each runs the instruction at `lin` -------------------------
def _jcc(i: Insn) -> None:
    """60h-6Fh: the conditional jumps of 70h-7Fh."""
    n = i.op & 0x0F
    d = i.byte()
    f = i.uc.reg_read(U.UC_X86_REG_FLAGS)
    cf, pf, zf, sf, of = f & 1, f >> 2 & 1, f >> 6 & 1, f >> 7 & 1, f >> 11 & 1
    taken = (of, cf, zf, cf | zf, sf, pf, sf ^ of, (sf ^ of) | zf)[n >> 1] ^ (n & 1)
    nxt = i.next_ip()
    i.go(nxt + (d - 256 if d & 0x80 else d) if taken else nxt)


def _ret(i: Insn) -> None:
    """C0h/C1h: RET imm16 / RET; C8h/C9h: RETF imm16 / RETF."""
    far, imm = i.op in (0xC8, 0xC9), i.op in (0xC0, 0xC8)
    n = i.word() if imm else 0
    uc = i.uc
    ip = _pop(uc)
    if far:
        uc.reg_write(U.UC_X86_REG_CS, _pop(uc))
    uc.reg_write(U.UC_X86_REG_SP, (uc.reg_read(U.UC_X86_REG_SP) + n) & 0xFFFF)
    i.go(ip)


def _mov_sreg(i: Insn) -> None:
    """8Ch / 8Eh: two bits of the segment field (4-7 alias ES..DS; MOV CS works)."""
    i.modrm()
    seg = SREG[i.reg & 3]
    nxt = i.next_ip()
    if i.op == 0x8C:
        i.put(True, i.uc.reg_read(seg))
    else:
        i.uc.reg_write(seg, i.get(True))
    i.go(nxt)


def _mov_imm(i: Insn) -> None:
    """C6h / C7h with any reg field: MOV r/m, imm."""
    i.modrm()
    word = i.op == 0xC7
    v = i.word() if word else i.byte()
    i.put(word, v)
    i.go(i.next_ip())


def _test_imm(i: Insn) -> None:
    """F6h / F7h /1: TEST r/m, imm, as /0."""
    i.modrm()
    word = i.op == 0xF7
    a = i.get(word)
    v = i.word() if word else i.byte()
    _logic_flags(i.uc, a & v, word)
    i.go(i.next_ip())


def _push_rm(i: Insn) -> None:
    """FF /6 and /7: PUSH r/m16 (SP itself pushed as it is after the decrement)."""
    i.modrm()
    nxt = i.next_ip()
    if i.mod == 3 and i.rm == 4:
        _push_sp(i, nxt)
        return
    v = i.get(True)
    _push(i.uc, v)
    i.go(nxt)


def _push_sp(i: Insn, nxt=None) -> None:
    """54h: PUSH SP pushes the decremented SP on an 8086."""
    uc = i.uc
    if nxt is None:
        nxt = i.next_ip()
    sp = (uc.reg_read(U.UC_X86_REG_SP) - 2) & 0xFFFF
    uc.reg_write(U.UC_X86_REG_SP, (sp + 2) & 0xFFFF)
    _push(uc, sp)
    i.go(nxt)


def _pop_cs(i: Insn) -> None:
    """0Fh: POP CS."""
    nxt = i.next_ip()
    i.uc.reg_write(U.UC_X86_REG_CS, _pop(i.uc))
    i.go(nxt)


def _esc(i: Insn) -> None:
    """D8h-DFh with no 8087: the operand's address is computed (and read on
    the bus); nothing else happens."""
    i.modrm()
    i.go(i.next_ip())


def _popf(i: Insn) -> None:
    nxt = i.next_ip()
    _flags(i.uc, _pop(i.uc))
    i.go(nxt)


def _iret(i: Insn) -> None:
    uc, rd, wr = i.uc, i.rd, i.wr                          # (an IRET ends every ISR: the fast accessors)
    sp, ss = rd(U.UC_X86_REG_SP), rd(U.UC_X86_REG_SS)
    at = (ss << 4) + sp
    if sp <= 0xFFFA and at + 6 <= 0x100000:
        # IP, CS, FLAGS in one read (no wrap of SP or of the 1 MB)
        b = uc.mem_read(at, 6)
        ip, cs, flags = b[0] | b[1] << 8, b[2] | b[3] << 8, b[4] | b[5] << 8
        wr(U.UC_X86_REG_SP, sp + 6)
    else:
        ip, cs, flags = _pop(uc), _pop(uc), _pop(uc)
    wr(U.UC_X86_REG_CS, cs)
    wr(U.UC_X86_REG_FLAGS, (flags & FLAGS_KEPT) | FLAGS_ONES)     # (_flags)
    i.go(ip)


def _setmo(i: Insn) -> None:
    """D0h-D3h /6: SETMO (all ones; D2h/D3h, SETMOC, only when CL is not 0),
    flags as after OR with all ones."""
    i.modrm()
    word = i.op & 1
    nxt = i.next_ip()
    if i.op in (0xD2, 0xD3) and not i.uc.reg_read(U.UC_X86_REG_CL):
        i.go(nxt)
        return
    i.put(word, 0xFFFF)
    _logic_flags(i.uc, 0xFFFF, word)
    i.go(nxt)


# --- BCD: the 8086's adjustments, where the 286 and later (and so Unicorn)
# carry into AH or test the adjusted AL ------------------------------------
def _bcd_flags(uc, al: int, af: bool, cf: bool) -> None:
    f = uc.reg_read(U.UC_X86_REG_FLAGS) & ~0x00D5
    f |= _parity(al) | (0x40 if al == 0 else 0) | (0x80 if al & 0x80 else 0)
    uc.reg_write(U.UC_X86_REG_FLAGS, f | (0x10 if af else 0) | (1 if cf else 0))


def _decimal(i: Insn) -> None:
    """DAA (27h) / DAS (2Fh): the high digit is adjusted when the AL it was
    given is above 99h -- above 9Fh when AF is set -- or CF is."""
    uc = i.uc
    al = uc.reg_read(U.UC_X86_REG_AL)
    f = uc.reg_read(U.UC_X86_REG_FLAGS)
    af, cf = bool(f & 0x10), bool(f & 1)
    sign = 1 if i.op == 0x27 else -1
    new, new_af = al, False
    if (al & 0x0F) > 9 or af:
        new, new_af = (al + sign * 6) & 0xFF, True
    new_cf = al > (0x9F if af else 0x99) or cf
    if new_cf:
        new = (new + sign * 0x60) & 0xFF
    uc.reg_write(U.UC_X86_REG_AL, new)
    _bcd_flags(uc, new, new_af, new_cf)
    i.go(i.next_ip())


def _ascii(i: Insn) -> None:
    """AAA (37h) / AAS (3Fh): AL adjusted by 6 on its own (no carry into AH,
    as on a 286 and later), AH by one."""
    uc = i.uc
    ax = uc.reg_read(U.UC_X86_REG_AX)
    al, ah = ax & 0xFF, ax >> 8
    f = uc.reg_read(U.UC_X86_REG_FLAGS)
    sign = 1 if i.op == 0x37 else -1
    adjust = (al & 0x0F) > 9 or bool(f & 0x10)
    if adjust:
        al, ah = (al + sign * 6) & 0xFF, (ah + sign) & 0xFF
    uc.reg_write(U.UC_X86_REG_AX, ah << 8 | (al & 0x0F))
    _bcd_flags(uc, al, adjust, adjust)
    i.go(i.next_ip())


def _shift_cl(i: Insn) -> None:
    """D2h / D3h /0-/5, /7 by CL: the count is not masked to 5 bits (CL = 32
    shifts 32 times); each step as the microcode's loop does it."""
    i.modrm()
    word = i.op & 1
    width = 16 if word else 8
    mask, top = (1 << width) - 1, 1 << (width - 1)
    uc = i.uc
    n = uc.reg_read(U.UC_X86_REG_CL)
    nxt = i.next_ip()
    if n == 0:
        i.go(nxt)                             # (nothing shifts, no flag changes)
        return
    v = i.get(word)
    f = uc.reg_read(U.UC_X86_REG_FLAGS)
    cf, kind, before = f & 1, i.reg, v
    for _ in range(n):
        before = v
        if kind == 0:                         # ROL
            cf = v >> (width - 1) & 1
            v = (v << 1 | cf) & mask
        elif kind == 1:                       # ROR
            cf = v & 1
            v = v >> 1 | cf << (width - 1)
        elif kind == 2:                       # RCL
            v, cf = (v << 1 | cf) & mask, v >> (width - 1) & 1
        elif kind == 3:                       # RCR
            v, cf = v >> 1 | cf << (width - 1), v & 1
        elif kind == 4:                       # SHL
            cf = v >> (width - 1) & 1
            v = v << 1 & mask
        elif kind == 5:                       # SHR
            cf = v & 1
            v >>= 1
        else:                                 # SAR
            cf = v & 1
            v = v >> 1 | (v & top)
    i.put(word, v)
    # OF as the last step left it (the 8086 defines it for a count of 1)
    of = (v ^ before) & top != 0
    f = (f & ~(OF | 1)) | cf | (OF if of else 0)
    if kind >= 4:                             # the shifts set SF, ZF, PF (AF undefined: left)
        f = (f & ~0x00C4) | _parity(v) | (0x40 if v == 0 else 0) | (0x80 if v & top else 0)
    uc.reg_write(U.UC_X86_REG_FLAGS, f)
    i.go(nxt)


def _sub_flags(a: int, b: int, bits: int) -> int:
    """CF PF AF ZF SF OF of a - b at a width of `bits`."""
    m, top = (1 << bits) - 1, 1 << (bits - 1)
    r = (a - b) & m
    f = (1 if a < b else 0) | _parity(r) | (0x10 if (a & 0xF) < (b & 0xF) else 0)
    f |= (0x40 if r == 0 else 0) | (0x80 if r & top else 0)
    return f | (OF if (a ^ b) & (a ^ r) & top else 0)


ARITH = 0x08D5                 # CF PF AF ZF SF OF


def _divide(i: Insn) -> None:
    """F6h / F7h /6 DIV and /7 IDIV.  The 8086's microcode first subtracts
    the divisor from the dividend's high half (of the magnitudes, for IDIV):
    no borrow is a divide error, and the flags it pushes are that
    subtraction's (all 42 trapping DIV vectors of sst8086 bear this out).
    IDIV's quotient must lie within -127..127 (-32767..32767): -128 is an
    error on the 8086, not on a 386; that error comes after the division,
    and then the flags are those of its loop's last subtraction (the
    partial remainder less the divisor) with CF clear -- inferred from the
    sst8086 vectors (all 29 such IDIV traps), not from a listing of the
    microcode.  A REP prefix on IDIV gives the quotient the other sign (the
    microcode keeps its sign in the flag the prefix sets; a vector shows it).
    The trap pushes the next instruction's address, as the 8086's does."""
    i.modrm()
    word, signed = i.op == 0xF7, i.reg == 7
    bits = 16 if word else 8
    m = (1 << bits) - 1
    uc = i.uc
    d = i.get(word)
    if word:
        hi, lo = uc.reg_read(U.UC_X86_REG_DX), uc.reg_read(U.UC_X86_REG_AX)
    else:
        ax = uc.reg_read(U.UC_X86_REG_AX)
        hi, lo = ax >> 8, ax & 0xFF
    nxt = i.next_ip()
    n = hi << bits | lo
    if signed:
        n_neg, d_neg = n >> (2 * bits - 1) & 1, d >> (bits - 1) & 1
        mag = (-n) & ((1 << 2 * bits) - 1) if n_neg else n
        dv = (-d) & m if d_neg else d
    else:
        n_neg = d_neg = 0
        mag, dv = n, d
    error = (mag >> bits) >= dv
    # Its block was charged the loop's estimate; the loop's clocks are the
    # operands' (timing8086.muldiv_clocks), up to the error where there is one.
    t = timing8086.decode(i.code)
    i.cpu.charge(timing8086.muldiv_clocks(i.reg, bits, hi, lo, d, bool(i.rep))[0] - t.muldiv_est)
    flags = uc.reg_read(U.UC_X86_REG_FLAGS)
    if error:
        flags = (flags & ~ARITH) | _sub_flags(mag >> bits, dv, bits)
    else:
        q, r = divmod(mag, dv)
        if signed and q > (1 << (bits - 1)) - 1:
            error = True
            partial = r + dv if q & 1 else r      # (before the last step's subtraction)
            flags = (flags & ~ARITH) | (_sub_flags(partial & m, dv, bits) & ~1)
        else:
            if (n_neg != d_neg) != (signed and i.rep):
                q = -q                        # (a REP prefix turns IDIV's quotient's sign: the microcode's flag)
            if n_neg:
                r = -r
            q, r = q & m, r & m
            if word:
                uc.reg_write(U.UC_X86_REG_AX, q)
                uc.reg_write(U.UC_X86_REG_DX, r)
            else:
                uc.reg_write(U.UC_X86_REG_AX, r << 8 | q)
            i.go(nxt)
            return
    uc.reg_write(U.UC_X86_REG_FLAGS, flags)
    i.cpu.divide_error(nxt)


def special(code: bytes, cl=None):
    """The handler for an instruction whose 8086 behaviour Unicorn does not
    have, or None.  `cl`: CL where the block's decode knows it (a MOV CL,
    imm before the instruction): a shift by a CL below 32 is the 386's too."""
    i = 0
    while i < len(code) - 1 and (code[i] in SEG_PREFIX or code[i] in OTHER_PREFIX):
        i += 1
    op = code[i]
    reg = code[i + 1] >> 3 & 7 if i + 1 < len(code) else 0
    rm_sp = i + 1 < len(code) and code[i + 1] == 0xF4           # mod 3, rm SP (with reg 6: PUSH SP)
    if 0x60 <= op <= 0x6F:
        return _jcc
    if op in (0x27, 0x2F):
        return _decimal
    if op in (0x37, 0x3F):
        return _ascii
    if op in (0xC0, 0xC1, 0xC8, 0xC9):
        return _ret
    if op in (0x8C, 0x8E) and (reg >= 4 or (op == 0x8E and reg == 1)):
        return _mov_sreg
    if op in (0xC6, 0xC7) and reg:
        return _mov_imm
    if op in (0xF6, 0xF7) and reg == 1:
        return _test_imm
    if op == 0xFF and (reg == 7 or (reg == 6 and rm_sp)):
        return _push_rm
    if op == 0x54:
        return _push_sp
    if op == 0x0F:
        return _pop_cs
    if 0xD8 <= op <= 0xDF:
        return _esc
    if op == 0x9D:
        return _popf
    if op == 0xCF:
        return _iret
    if op in (0xD0, 0xD1, 0xD2, 0xD3) and reg == 6:
        return _setmo
    if op in (0xD2, 0xD3) and not (cl is not None and cl < 32):
        return _shift_cl
    if op in (0xF6, 0xF7) and reg >= 6:
        return _divide
    return None


def code_at(uc, lin: int, n: int = 8) -> bytes:
    """n bytes of code from linear `lin`, wrapping at 1 MB as the 8086's 20 address lines do."""
    if lin + n <= 0x100000:
        return bytes(uc.mem_read(lin, n))
    return b"".join(bytes(uc.mem_read((lin + k) & 0xFFFFF, 1)) for k in range(n))


def run(handler, cpu, lin: int) -> None:
    """Carry out the instruction at linear `lin` with `handler` (`cpu`: the
    I8086, for what only it does: a divide error's trap)."""
    i = Insn(cpu.uc, lin, code_at(cpu.uc, lin))
    i.cpu = cpu
    i.rd, i.wr = cpu._rd, cpu._wr
    handler(i)
