"""The 8086 cycle model: data-sheet clocks for every instruction.

Figures are from the Intel 8086 data sheet's instruction set summary and
the iAPX 86/88 User's Manual (1981), Table 2-21 ("Instruction timings") and
Table 2-20 (effective-address times):

    EA: disp 6; base or index 5; disp + base or index 9;
        BP+DI / BX+SI 7, BP+SI / BX+DI 8; with disp: 11 and 12;
        segment override +2; each word transfer at an odd address +4.

One instruction costs: base + EA + override + (taken-branch extra) +
(REP: 9 + n x per-iteration) + (MUL/DIV: the middle of the data sheet's
range) + (shift by CL: 4 per bit) + 4 x (word transfers at odd addresses).
The table below is built once from declarations; `decode` turns the bytes
of one instruction into a `Timing` whose static part is precomputed, and
`clocks` adds what depends on registers.  These are the clocks with the
next instruction already queued; the prefetch queue's own effects are
biu8086's (`docs/timing.md`).
"""
from __future__ import annotations

from dataclasses import dataclass

# --- declarations ----------------------------------------------------------
# Each row: opcodes, /reg (None = any), mnemonic, register-form clocks,
# memory-form clocks (EA added), word transfers at EA, stack transfers.
# "w" in the flags: the operand width follows the opcode's low bit;
# "W": always a word; "B": always a byte.  Other flags name a special
# class handled in `decode`.

ALU = ("add", "or", "adc", "sbb", "and", "sub", "xor", "cmp")


def _rows():
    rows = []

    def row(ops, reg, mnem, r, m, ea_x=0, st_x=0, flags="w", modrm=True, extra=None):
        rows.append(dict(ops=ops, reg=reg, mnem=mnem, r=r, m=m, ea_x=ea_x, st_x=st_x,
                         flags=flags, modrm=modrm, extra=extra or {}))

    for i, name in enumerate(ALU):
        b = i * 8
        cmp = name == "cmp"
        row((b, b + 1), None, name, 3, 9 if cmp else 16, 1 if cmp else 2)      # E,G
        row((b + 2, b + 3), None, name, 3, 9, 1)                               # G,E
        row((b + 4, b + 5), None, name, 4, None, modrm=False, extra={"imm": True})
        for op in (0x80, 0x81, 0x82, 0x83):
            # CMP m,imm: 11 + EA on silicon, the least of every memory-form
            # vector of testdata/sst8086 (the data sheet: 10)
            row((op,), i, name, 4, 11 if cmp else 17, 1 if cmp else 2,
                flags="w", extra={"imm": True, "imm8": op != 0x81})
    for op, reg in ((0x06, "es"), (0x0E, "cs"), (0x16, "ss"), (0x1E, "ds")):
        row((op,), None, "push", 10, None, 0, 1, "W", modrm=False)
    for op in (0x07, 0x0F, 0x17, 0x1F):
        row((op,), None, "pop", 8, None, 0, 1, "W", modrm=False)
    for op, name in ((0x27, "daa"), (0x2F, "das")):
        row((op,), None, name, 4, None, modrm=False, flags="B")
    # AAA/AAS: 8 on silicon when they adjust, 9 when they do not (the
    # microcode jumps past the adjustment: MartyPC's bcd.rs; every vector
    # of testdata/sst8086 agrees), not the data sheet's 4.
    for op, name in ((0x37, "aaa"), (0x3F, "aas")):
        row((op,), None, name, 8, None, modrm=False, flags="B", extra={"ascii_adjust": True})
    row(tuple(range(0x40, 0x48)), None, "inc", 2, None, modrm=False, flags="W")
    row(tuple(range(0x48, 0x50)), None, "dec", 2, None, modrm=False, flags="W")
    row(tuple(range(0x50, 0x58)), None, "push", 11, None, 0, 1, "W", modrm=False)
    row(tuple(range(0x58, 0x60)), None, "pop", 8, None, 0, 1, "W", modrm=False)
    # 60-6F are aliases of 70-7F on the 8086 (metadata.json: "alias").
    row(tuple(range(0x60, 0x80)), None, "jcc", 4, None, modrm=False, flags="B",
        extra={"taken": 12, "rel8": True})
    row((0x84, 0x85), None, "test", 3, 9, 1)
    row((0x86, 0x87), None, "xchg", 4, 17, 2)
    row((0x88, 0x89), None, "mov", 2, 9, 1)
    row((0x8A, 0x8B), None, "mov", 2, 8, 1)
    row((0x8C,), None, "mov", 2, 9, 1, flags="W")
    row((0x8D,), None, "lea", 2, 2, 0, flags="W")
    row((0x8E,), None, "mov", 2, 8, 1, flags="W")
    # POP r/m with a register operand: 10 (silicon's least, every vector; the
    # data sheet gives only the memory form)
    row((0x8F,), None, "pop", 10, 17, 1, 1, flags="W")
    row((0x90,), None, "nop", 3, None, modrm=False)
    row(tuple(range(0x91, 0x98)), None, "xchg", 3, None, modrm=False, flags="W")
    row((0x98,), None, "cbw", 2, None, modrm=False)
    # CWD: 5, one more when AX is negative (the microcode's extra step to
    # fill DX; every vector of testdata/sst8086)
    row((0x99,), None, "cwd", 5, None, modrm=False, extra={"by_data": "ax_negative"})
    # CALL far 29, INT n 52: silicon's least (every vector; the data sheet: 28, 51)
    row((0x9A,), None, "call", 29, None, 0, 2, "W", modrm=False, extra={"far": True})
    row((0x9B,), None, "wait", 3, None, modrm=False)
    row((0x9C,), None, "pushf", 10, None, 0, 1, "W", modrm=False)
    row((0x9D,), None, "popf", 8, None, 0, 1, "W", modrm=False)
    row((0x9E,), None, "sahf", 4, None, modrm=False)
    # Silicon's clocks where the data sheet is off by a constant (every
    # vector of testdata/sst8086): LAHF 2 (not 4); MOV moffs,AL/AX 11 (not
    # 10); each with its word's odd-address penalty; OUT imm 11 (not 10).
    row((0x9F,), None, "lahf", 2, None, modrm=False)
    row((0xA0, 0xA1), None, "mov", 10, None, modrm=False, extra={"moffs": True})
    row((0xA2, 0xA3), None, "mov", 11, None, modrm=False, extra={"moffs": True})
    # String instructions: single clocks, then (REP) 9 + n x per-iteration.
    row((0xA4, 0xA5), None, "movs", 18, None, modrm=False, extra={"string": (17, "sd")})
    row((0xA6, 0xA7), None, "cmps", 22, None, modrm=False, extra={"string": (22, "sd")})
    row((0xA8, 0xA9), None, "test", 4, None, modrm=False, extra={"imm": True})
    row((0xAA, 0xAB), None, "stos", 11, None, modrm=False, extra={"string": (10, "d")})
    row((0xAC, 0xAD), None, "lods", 12, None, modrm=False, extra={"string": (13, "s")})
    row((0xAE, 0xAF), None, "scas", 15, None, modrm=False, extra={"string": (15, "d")})
    row(tuple(range(0xB0, 0xB8)), None, "mov", 4, None, modrm=False, flags="B", extra={"imm": True})
    row(tuple(range(0xB8, 0xC0)), None, "mov", 4, None, modrm=False, flags="W", extra={"imm": True})
    # C0/C1 alias C2/C3, C8/C9 alias CA/CB on the 8086.
    # Returns: silicon's clocks (every vector of testdata/sst8086, SP even),
    # the data sheet's figure and the queue's refill after the flush --
    # the same whatever the queue held, since it is emptied: RET +8, RET n
    # +9, RETF +8, RETF n +11, IRET +8.
    row((0xC0, 0xC2), None, "ret", 21, None, 0, 1, "W", modrm=False, extra={"imm16": True})
    row((0xC1, 0xC3), None, "ret", 16, None, 0, 1, "W", modrm=False)
    row((0xC4,), None, "les", None, 16, 2, flags="W")
    row((0xC5,), None, "lds", None, 16, 2, flags="W")
    row((0xC6, 0xC7), None, "mov", 4, 10, 1, extra={"imm": True})
    row((0xC8, 0xCA), None, "retf", 28, None, 0, 2, "W", modrm=False, extra={"imm16": True})
    row((0xC9, 0xCB), None, "retf", 26, None, 0, 2, "W", modrm=False)
    row((0xCC,), None, "int3", 52, None, 0, 3, "W", modrm=False)
    row((0xCD,), None, "int", 52, None, 0, 3, "W", modrm=False, extra={"imm8": True})
    row((0xCE,), None, "into", 4, None, 0, 3, "W", modrm=False, extra={"taken": 49, "stack_taken": True})
    row((0xCF,), None, "iret", 32, None, 0, 3, "W", modrm=False)
    for reg, name in enumerate(("rol", "ror", "rcl", "rcr", "shl", "shr", "sal", "sar")):
        row((0xD0, 0xD1), reg, name, 2, 15, 2)
        row((0xD2, 0xD3), reg, name, 8, 20, 2, extra={"per_bit": 4})
    # AAM/AAD: the data sheet's 83 and 60 are the middle; silicon's clocks
    # follow the immediate and AL/AH (`muldiv_clocks`: CORD / CORX).
    row((0xD4,), None, "aam", 83, None, modrm=False, flags="B", extra={"imm8": True, "bcdmul": 8})
    row((0xD5,), None, "aad", 60, None, modrm=False, flags="B", extra={"imm8": True, "bcdmul": 9})
    # D6: undocumented SALC (AL = CF ? FFh : 0): not in the data sheet; 4
    # with CF set, 3 with it clear (every vector of testdata/sst8086).
    row((0xD6,), None, "salc", 4, None, modrm=False, flags="B", extra={"by_data": "carry_clear"})
    row((0xD7,), None, "xlat", 11, None, modrm=False, flags="B")
    row(tuple(range(0xD8, 0xE0)), None, "esc", 2, 8, 1, flags="W")
    # LOOPNZ: as LOOPZ on silicon, 6 and 18 (the data sheet: 5 and 19)
    row((0xE0,), None, "loopnz", 6, None, modrm=False, flags="B", extra={"taken": 12, "rel8": True})
    row((0xE1,), None, "loopz", 6, None, modrm=False, flags="B", extra={"taken": 12, "rel8": True})
    row((0xE2,), None, "loop", 5, None, modrm=False, flags="B", extra={"taken": 12, "rel8": True})
    row((0xE3,), None, "jcxz", 6, None, modrm=False, flags="B", extra={"taken": 12, "rel8": True})
    row((0xE4, 0xE5), None, "in", 10, None, modrm=False, extra={"port": "imm"})
    row((0xE6, 0xE7), None, "out", 11, None, modrm=False, extra={"port": "imm"})
    row((0xE8,), None, "call", 19, None, 0, 1, "W", modrm=False, extra={"rel16": True})
    row((0xE9,), None, "jmp", 15, None, modrm=False, extra={"rel16": True})
    row((0xEA,), None, "jmp", 15, None, modrm=False, extra={"far": True})
    row((0xEB,), None, "jmp", 15, None, modrm=False, extra={"rel8": True})
    row((0xEC, 0xED), None, "in", 8, None, modrm=False, extra={"port": "dx"})
    row((0xEE, 0xEF), None, "out", 8, None, modrm=False, extra={"port": "dx"})
    row((0xF0,), None, "lock", 2, None, modrm=False)
    row((0xF1,), None, "lock", 2, None, modrm=False)
    row((0xF4,), None, "hlt", 2, None, modrm=False)
    row((0xF5,), None, "cmc", 2, None, modrm=False)
    row((0xF6, 0xF7), 0, "test", 5, 11, 1, extra={"imm": True})
    row((0xF6, 0xF7), 1, "test", 5, 11, 1, extra={"imm": True})
    # NOT/NEG m: 15 + EA, silicon's figure in most memory-form vectors (the
    # rest one more: the queue); the data sheet's 16 in none of them
    row((0xF6, 0xF7), 2, "not", 3, 15, 2)
    row((0xF6, 0xF7), 3, "neg", 3, 15, 2)
    # MUL/DIV: data-sheet ranges (byte, word), register forms: 3 + the
    # microcode's loop (`muldiv_clocks`); memory forms add EA + 5.  The
    # middle of the range stands in where the operands are not known.
    row((0xF6, 0xF7), 4, "mul", None, None, 1, extra={"muldiv": ((70, 77), (118, 133))})
    row((0xF6, 0xF7), 5, "imul", None, None, 1, extra={"muldiv": ((80, 98), (128, 154))})
    row((0xF6, 0xF7), 6, "div", None, None, 1, extra={"muldiv": ((80, 90), (144, 162))})
    row((0xF6, 0xF7), 7, "idiv", None, None, 1, extra={"muldiv": ((101, 112), (165, 184))})
    for op, name in ((0xF8, "clc"), (0xF9, "stc"), (0xFA, "cli"), (0xFB, "sti"),
                     (0xFC, "cld"), (0xFD, "std")):
        row((op,), None, name, 2, None, modrm=False)
    row((0xFE,), 0, "inc", 3, 15, 0, flags="B")
    row((0xFE,), 1, "dec", 3, 15, 0, flags="B")
    for reg in range(2, 8):   # FE /2-/7 behave as FF's on silicon, with byte operands
        row((0xFE,), reg, "fe-alias", 3, 15, 0, flags="B")
    # INC/DEC r16 through FF: 3 on silicon (every vector), one more than 40h-4Fh
    row((0xFF,), 0, "inc", 3, 15, 2, flags="W")
    row((0xFF,), 1, "dec", 3, 15, 2, flags="W")
    row((0xFF,), 2, "call", 16, 21, 1, 1, flags="W")
    row((0xFF,), 3, "call", 37, 37, 2, 2, flags="W", extra={"far": True})
    row((0xFF,), 4, "jmp", 11, 18, 1, flags="W")
    row((0xFF,), 5, "jmp", 24, 24, 2, flags="W", extra={"far": True})
    row((0xFF,), 6, "push", 11, 16, 1, 1, flags="W")
    row((0xFF,), 7, "push", 11, 16, 1, 1, flags="W")
    return rows


def _build():
    plain, grouped = {}, {}
    for r in _rows():
        for op in r["ops"]:
            if r["reg"] is None:
                plain[op] = r
            else:
                grouped[(op, r["reg"])] = r
    return plain, grouped


PLAIN, GROUPED = _build()
GROUP_OPS = frozenset(op for op, _ in GROUPED)
SEG_PREFIX = {0x26: "es", 0x2E: "cs", 0x36: "ss", 0x3E: "ds"}
REP_PREFIX = {0xF2: "repnz", 0xF3: "repz"}

# ModRM r/m field -> (registers, EA clocks without displacement, with disp).
_RM = {
    0: (("bx", "si"), 7, 11), 1: (("bx", "di"), 8, 12),
    2: (("bp", "si"), 8, 12), 3: (("bp", "di"), 7, 11),
    4: (("si",), 5, 9), 5: (("di",), 5, 9),
    6: (("bp",), 5, 9), 7: (("bx",), 5, 9),
}


@dataclass
class Timing:
    """One decoded instruction: static clocks plus what `clocks` adds."""
    length: int
    mnemonic: str
    static: int                      # clocks that do not depend on registers
    opcode: int = 0
    word: bool = False
    taken_extra: int = 0             # added when a branch is taken
    branch: bool = False
    ea_regs: tuple = ()              # registers whose sum (+ disp) is the address
    ea_disp: int = 0
    ea_xfers: int = 0                # word transfers at the effective address
    stack_xfers: int = 0             # word transfers at SS:SP
    stack_taken: bool = False        # ... only when the branch is taken (INTO)
    per_bit: int = 0                 # shift/rotate by CL
    rep: str | None = None           # "repz" / "repnz" on a string instruction
    string: tuple | None = None      # (per-iteration clocks, "s"/"d"/"sd")
    port_dx: bool = False
    port_imm: int | None = None
    muldiv: tuple | None = None      # (kind, bits, source register, its high byte, REP, immediate)
    ascii_adjust: bool = False       # AAA/AAS: one more clock when no adjustment is made
    by_data: str | None = None       # CWD "ax_negative": +1; SALC "carry_clear": -1
    muldiv_est: int = 0              # the loop's clocks charged in `static` while the operands are unknown
    known: bool = True               # False: not an 8086 instruction we know
    memory: bool = False             # a ModRM memory operand (whether or not it is transferred)
    prefixes: int = 0                # prefix bytes before the opcode

    @property
    def dynamic(self) -> bool:
        return bool(self.ea_xfers and self.word and self.ea_regs) or bool(
            self.stack_xfers) or bool(self.per_bit) or bool(self.string) or self.port_dx


def _imm_len(row, word, op):
    x = row["extra"]
    if x.get("imm8") or op in (0x6A,):
        return 1
    if x.get("imm16"):
        return 2
    if x.get("imm"):
        return 2 if word else 1
    if x.get("rel8"):
        return 1
    if x.get("rel16"):
        return 2
    if x.get("moffs"):
        return 2
    if x.get("far") and not row["modrm"]:
        return 4
    if x.get("port") == "imm":
        return 1
    return 0


# A REP string instruction on silicon (every REP vector of testdata/sst8086,
# exact): the set-up's 9 (2 more for each other prefix) when CX is 0; with
# iterations, 2 more when it ends with CX 0, 1 when a REPZ/REPNZ stops on
# its flag first -- its end, charged with the first iteration here.
REP_SETUP = 9
REP_END = 2

# --- multiply and divide: muldiv8086.py (the microcode's loops) ------------
from .muldiv8086 import (  # noqa: E402,F401  (the multiply and divide figures, through this module too)
    AAD, AAM, DIV, DIVIDE_TRAP, IDIV, IMUL, MUL, MULDIV_FIXED, MULDIV_MEM, _REG16, muldiv_clocks)


def _prefixes(code: bytes) -> tuple:
    """(bytes of prefix, the segment override, the REP prefix, LOCK's clocks)."""
    i = 0
    seg = None
    rep = None
    prefix_clocks = 0
    while i < len(code) and (code[i] in SEG_PREFIX or code[i] in REP_PREFIX or code[i] == 0xF0):
        b = code[i]
        if b in SEG_PREFIX:
            seg = SEG_PREFIX[b]
        elif b in REP_PREFIX:
            rep = REP_PREFIX[b]
        else:
            prefix_clocks += 2          # LOCK
        i += 1
    return i, seg, rep, prefix_clocks


def _effective_address(code: bytes, i: int, mod: int, rm: int, t: Timing) -> tuple:
    """A memory operand's ModR/M at code[i:]: its registers and displacement
    into `t`; (the index after it, the EA clocks: Table 2-20)."""
    if mod == 0 and rm == 6:
        t.ea_disp = int.from_bytes(code[i:i + 2], "little")
        return i + 2, 6
    regs, ea_plain, ea_disp = _RM[rm]
    t.ea_regs = regs
    if mod == 0:
        return i, ea_plain
    if mod == 1:
        d = code[i] if i < len(code) else 0
        t.ea_disp = d - 256 if d & 0x80 else d
        return i + 1, ea_disp
    t.ea_disp = int.from_bytes(code[i:i + 2], "little")
    return i + 2, ea_disp


def decode(code: bytes) -> Timing:
    """Decode one 8086 instruction (8086 semantics, aliases included)."""
    i, seg, rep, prefix_clocks = _prefixes(code)
    if i >= len(code):
        return Timing(length=max(1, i), mnemonic="(prefix)", static=2 * i, known=False)
    prefixes = i
    op = code[i]
    i += 1
    row = PLAIN.get(op)
    modrm = None
    if row is None or op in GROUP_OPS:
        if i >= len(code):
            return Timing(length=i, mnemonic="(truncated)", static=2, known=False)
        modrm = code[i]
        row = GROUPED.get((op, (modrm >> 3) & 7), row)
    if row is None:
        return Timing(length=i, mnemonic=f"(db {op:02X}h)", static=2, known=False)
    flags = row["flags"]
    word = (op & 1) == 1 if flags == "w" else flags == "W"
    if op in (0x83,):
        word = True
    t = Timing(length=0, mnemonic=row["mnem"], static=0, opcode=op, word=word)
    x = row["extra"]
    mem = False
    ea = 0
    if row["modrm"]:
        if modrm is None:
            modrm = code[i] if i < len(code) else 0
        i += 1
        mod, rm = modrm >> 6, modrm & 7
        if mod == 3:
            clocks = row["r"]
        else:
            mem = True
            i, ea = _effective_address(code, i, mod, rm, t)
            clocks = row["m"]
        if "muldiv" in x:
            lo, hi = x["muldiv"][1 if word else 0]
            t.muldiv_est = (lo + hi) // 2 - MULDIV_FIXED
            clocks = MULDIV_FIXED + t.muldiv_est + (MULDIV_MEM if mem else 0)
            src = None if mem else (_REG16[modrm & 7] if word else _REG16[modrm & 3])
            t.muldiv = ((modrm >> 3) & 7, 16 if word else 8, src, not word and bool(modrm & 4),
                        rep is not None, None)
        if clocks is None:                     # LES/LDS with a register operand
            clocks = row["m"]
        if mem:
            clocks += ea
            t.ea_xfers = row["ea_x"]
        if op in (0xC4, 0xC5) and not mem:
            clocks = 16                         # undefined on silicon; charged as the memory form
    else:
        clocks = row["r"]
    if seg:
        clocks += 2
    t.stack_xfers = row["st_x"]
    # Immediates, relative targets, far pointers and port numbers.
    if not (row["modrm"] and x.get("far")):
        i += _imm_len(row, word, op)
    if "taken" in x:
        t.branch = True
        t.taken_extra = x["taken"]
        t.stack_taken = bool(x.get("stack_taken"))
    if "per_bit" in x:
        t.per_bit = x["per_bit"]
    if "string" in x:
        t.string = x["string"]
        if rep:
            # REP: the set-up (9, and 2 for every other prefix), then each
            # iteration (`rep_iteration`, added by `clocks`)
            t.rep = rep
            clocks = REP_SETUP + 2 * (prefixes - 1)
            prefix_clocks = 0
    if x.get("port") == "dx":
        t.port_dx = True
    elif x.get("port") == "imm":
        t.port_imm = code[i - 1] if i - 1 < len(code) else 0
    if x.get("moffs"):
        t.ea_disp = int.from_bytes(code[i - 2:i], "little")
        t.ea_xfers = 1
    if t.word and t.ea_xfers and not t.ea_regs and t.ea_disp & 1:
        clocks += 4 * t.ea_xfers               # a fixed odd address: its penalty is static
    t.memory = mem
    t.prefixes = prefixes
    t.ascii_adjust = bool(x.get("ascii_adjust"))
    t.by_data = x.get("by_data")
    if "bcdmul" in x:
        imm = code[i - 1] if i - 1 < len(code) else 0
        # (the estimate: the data sheet's figure, less the fixed part)
        t.muldiv = (x["bcdmul"], 8, None, False, False, imm)
        if x["bcdmul"] == AAD:
            # AAD's loop adds once per 1 bit of its immediate: known here
            t.muldiv_est = muldiv_clocks(AAD, 8, 0, 0, imm, False)[0]
            clocks = MULDIV_FIXED + t.muldiv_est
        else:
            t.muldiv_est = clocks - MULDIV_FIXED
    t.static = clocks + prefix_clocks + (2 if rep and not t.string else 0)
    t.length = i
    return t


def muldiv_operands(t: Timing, regs, operand: int | None = None):
    """(hi, lo, src) for `muldiv_clocks` from 16-bit `regs` at the start
    of `t`, or None where the operand is in memory and not given."""
    kind, bits, src, high, _, imm = t.muldiv
    if imm is not None:
        v = imm
    elif src is not None:
        v = regs[src] >> 8 if high else regs[src]
    elif operand is None:
        return None
    else:
        v = operand
    ax = regs["ax"]
    if bits == 16:
        return (regs["dx"] if kind in (DIV, IDIV) else 0), ax, v
    return ax >> 8, ax & 0xFF, v


def divide_error_clocks(sp: int) -> int:
    """The divide error's trap after the microcode gave up: the INT 0
    sequence (three pushes, each 4 more at an odd SP) -- silicon less the
    microcode's clocks, over every trapping vector of testdata/sst8086."""
    return DIVIDE_TRAP + (12 if sp & 1 else 0)


def rep_iteration(t: Timing, regs, first: bool) -> int:
    """One iteration of a REP string instruction, SI/DI as `regs` has them
    (they keep their parity: each iteration moves them by the width); the
    first carries the REP's end (REP_END)."""
    per, which = t.string
    c = per + (REP_END if first else 0)
    if t.word:
        if "s" in which and regs["si"] & 1:
            c += 4
        if "d" in which and regs["di"] & 1:
            c += 4
    return c


def clocks(t: Timing, regs, taken: bool = False, reps: int | None = None,
           operand: int | None = None, flag_stop: bool = False) -> int:
    """Total clocks of `t` given register values `regs` (a mapping of 16-bit
    register names) at its start, whether a branch was taken, and for REP
    string instructions the number of iterations executed (`flag_stop`: a
    REPZ/REPNZ ended by its flag, CX not 0); `operand`: a
    multiply's or divide's memory operand, where known; `regs["flags"]`,
    where given (the whole register file), settles AAA/AAS (else: as
    adjusting), CWD by AX's sign and SALC by CF (else: 5 and 4).  A divide
    error's trap is not included (`divide_error_clocks`)."""
    c = t.static
    if t.ascii_adjust and "flags" in regs:
        if not ((regs["ax"] & 0x0F) > 9 or regs["flags"] & 0x10):
            c += 1
    if t.by_data and "flags" in regs:
        if t.by_data == "ax_negative" and regs["ax"] & 0x8000:
            c += 1
        elif t.by_data == "carry_clear" and not regs["flags"] & 1:
            c -= 1
    if t.muldiv is not None:
        ops = muldiv_operands(t, regs, operand)
        if ops is not None:
            kind, bits, _, _, rep, _ = t.muldiv
            c += muldiv_clocks(kind, bits, ops[0], ops[1], ops[2], rep)[0] - t.muldiv_est
    if taken and t.branch:
        c += t.taken_extra
    stack = t.stack_xfers if taken or not t.stack_taken else 0
    if t.word:
        if t.ea_xfers and t.ea_regs:
            addr = t.ea_disp + sum(regs[r] for r in t.ea_regs)
            if addr & 1:
                c += 4 * t.ea_xfers
        if stack and regs["sp"] & 1:
            c += 4 * stack
        if t.port_dx and regs["dx"] & 1:
            c += 4
        if t.port_imm is not None and t.port_imm & 1:
            c += 4
    elif stack and regs["sp"] & 1:
        c += 4 * stack
    if t.per_bit:
        c += t.per_bit * (regs["cx"] & 0xFF)
    if t.string:
        if t.rep:
            n = 1 if reps is None else reps
            if n:
                c += rep_iteration(t, regs, True) + (n - 1) * rep_iteration(t, regs, False)
                if flag_stop:
                    c -= 1
        else:
            c += rep_iteration(t, regs, False) - t.string[0]     # (the odd words only)
    return c
