"""The 8085A instruction set, declared once: mnemonic, size, T-states.

T-states are the Intel 8085AH data sheet's (instruction set summary,
order no. 231718), `a/b` = condition false / true.  The undocumented
opcodes (08 DSUB, 10 ARHL, 18 RDEL, 28 LDHI, 38 LDSI, CB RSTV, D9 SHLX,
DD JNK, ED LHLX, FD JK) carry the timings of Dehnhardt & Sorensen,
"Unspecified 8085 op codes enhance programming", Electronics, 18 Jan 1979,
as MAME's i8085 core also uses them.  `i8085.py` turns each declaration into
Python code; `tests/emulator/cpu/test_i8085_timing.py` checks the table
against shared/testdata/i8085/timing.md.
"""
from __future__ import annotations

from dataclasses import dataclass

R = ("B", "C", "D", "E", "H", "L", "M", "A")
RP = ("B", "D", "H", "SP")
RP_PUSH = ("B", "D", "H", "PSW")
COND = ("NZ", "Z", "NC", "C", "PO", "PE", "P", "M")
ALU = ("ADD", "ADC", "SUB", "SBB", "ANA", "XRA", "ORA", "CMP")
ALU_IMM = ("ADI", "ACI", "SUI", "SBI", "ANI", "XRI", "ORI", "CPI")


@dataclass(frozen=True)
class Op:
    code: int
    mnemonic: str        # with operands, e.g. "MOV A,M", "JNZ a16"
    family: str          # what `i8085.py` generates code for
    size: int
    t: int               # T-states (condition false, for conditionals)
    t_taken: int = 0     # T-states when a condition holds (0: not conditional)
    args: tuple = ()
    documented: bool = True


def _table():
    ops = {}

    def op(code, mn, fam, size, t, t_taken=0, args=(), documented=True):
        assert code not in ops, hex(code)
        ops[code] = Op(code, mn, fam, size, t, t_taken, args, documented)

    op(0x00, "NOP", "nop", 1, 4)
    for i, rp in enumerate(RP):
        op(0x01 | i << 4, f"LXI {rp},d16", "lxi", 3, 10, args=(i,))
        op(0x03 | i << 4, f"INX {rp}", "inx", 1, 6, args=(i,))
        op(0x09 | i << 4, f"DAD {rp}", "dad", 1, 10, args=(i,))
        op(0x0B | i << 4, f"DCX {rp}", "dcx", 1, 6, args=(i,))
    op(0x02, "STAX B", "stax", 1, 7, args=(0,))
    op(0x12, "STAX D", "stax", 1, 7, args=(1,))
    op(0x0A, "LDAX B", "ldax", 1, 7, args=(0,))
    op(0x1A, "LDAX D", "ldax", 1, 7, args=(1,))
    for i, r in enumerate(R):
        m = r == "M"
        op(0x04 | i << 3, f"INR {r}", "inr", 1, 10 if m else 4, args=(i,))
        op(0x05 | i << 3, f"DCR {r}", "dcr", 1, 10 if m else 4, args=(i,))
        op(0x06 | i << 3, f"MVI {r},d8", "mvi", 2, 10 if m else 7, args=(i,))
    for code, mn in ((0x07, "RLC"), (0x0F, "RRC"), (0x17, "RAL"), (0x1F, "RAR")):
        op(code, mn, mn.lower(), 1, 4)
    op(0x22, "SHLD a16", "shld", 3, 16)
    op(0x2A, "LHLD a16", "lhld", 3, 16)
    op(0x32, "STA a16", "sta", 3, 13)
    op(0x3A, "LDA a16", "lda", 3, 13)
    op(0x27, "DAA", "daa", 1, 4)
    op(0x2F, "CMA", "cma", 1, 4)
    op(0x37, "STC", "stc", 1, 4)
    op(0x3F, "CMC", "cmc", 1, 4)
    op(0x20, "RIM", "rim", 1, 4)
    op(0x30, "SIM", "sim", 1, 4)
    for d in range(8):
        for s in range(8):
            code = 0x40 | d << 3 | s
            if code == 0x76:
                op(code, "HLT", "hlt", 1, 5)
            else:
                op(code, f"MOV {R[d]},{R[s]}", "mov", 1, 7 if "M" in (R[d], R[s]) else 4, args=(d, s))
    for k, name in enumerate(ALU):
        for s in range(8):
            op(0x80 | k << 3 | s, f"{name} {R[s]}", "alu", 1, 7 if R[s] == "M" else 4, args=(k, s))
        op(0xC6 | k << 3, f"{ALU_IMM[k]} d8", "alui", 2, 7, args=(k,))
    for k, cc in enumerate(COND):
        op(0xC0 | k << 3, f"R{cc}", "rcc", 1, 6, 12, args=(k,))
        op(0xC2 | k << 3, f"J{cc} a16", "jcc", 3, 7, 10, args=(k,))
        op(0xC4 | k << 3, f"C{cc} a16", "ccc", 3, 9, 18, args=(k,))
        op(0xC7 | k << 3, f"RST {k}", "rst", 1, 12, args=(k,))
    for i, rp in enumerate(RP_PUSH):
        op(0xC1 | i << 4, f"POP {rp}", "pop", 1, 10, args=(i,))
        op(0xC5 | i << 4, f"PUSH {rp}", "push", 1, 12, args=(i,))
    op(0xC3, "JMP a16", "jmp", 3, 10)
    op(0xC9, "RET", "ret", 1, 10)
    op(0xCD, "CALL a16", "call", 3, 18)
    op(0xD3, "OUT p8", "out", 2, 10)
    op(0xDB, "IN p8", "in", 2, 10)
    op(0xE3, "XTHL", "xthl", 1, 16)
    op(0xE9, "PCHL", "pchl", 1, 6)
    op(0xEB, "XCHG", "xchg", 1, 4)
    op(0xF3, "DI", "di", 1, 4)
    op(0xF9, "SPHL", "sphl", 1, 6)
    op(0xFB, "EI", "ei", 1, 4)
    # The undocumented ten.
    op(0x08, "DSUB", "dsub", 1, 10, documented=False)
    op(0x10, "ARHL", "arhl", 1, 7, documented=False)
    op(0x18, "RDEL", "rdel", 1, 10, documented=False)
    op(0x28, "LDHI d8", "ldhi", 2, 10, documented=False)
    op(0x38, "LDSI d8", "ldsi", 2, 10, documented=False)
    op(0xCB, "RSTV", "rstv", 1, 6, 12, documented=False)
    op(0xD9, "SHLX", "shlx", 1, 10, documented=False)
    op(0xDD, "JNK a16", "jk", 3, 7, 10, args=(False,), documented=False)
    op(0xED, "LHLX", "lhlx", 1, 10, documented=False)
    op(0xFD, "JK a16", "jk", 3, 7, 10, args=(True,), documented=False)
    assert len(ops) == 256, len(ops)
    return tuple(ops[i] for i in range(256))


OPS = _table()
BY_MNEMONIC = {}
for _o in OPS:
    BY_MNEMONIC.setdefault(_o.mnemonic.split()[0], []).append(_o)
