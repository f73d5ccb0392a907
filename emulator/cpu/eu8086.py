"""The 8086 execution unit's programs, as the bus interface unit sees them.

`program` turns one instruction into the sequence `biu8086.BIU` runs: its
queue reads (prefixes, opcode, ModRM, displacement, immediates), its own
clocks, its bus cycles, and for a transfer of control the suspend and the
flush.  The clocks between them keep the instruction's total at the
timing model's figure (`timing8086.clocks`) when nothing waits; what the
queue and the bus add on top is the BIU's.

Each family's placement -- where in the instruction the bus cycle, the
suspend or the flush falls -- is a constant measured on testdata/sst8086
(the placement that makes the most vectors of the family exact; several
placements often tie, and the one nearest the microcode's order in
MartyPC's `cpu_808x` is kept).  The effective address's microcode is
MartyPC's `cpu_808x/modrm.rs` (github.com/dbalsom/martypc): a jump, then
the base/index clocks before the displacement's bytes are read, then the
clocks after.

A family not listed here (INT/INTO, IRET, RETF n, POP m, CMPS, REP
strings, MOV moffs, LEA, HLT, WAIT) has no program: `program` returns None
and the caller keeps the timing model's clocks.
"""
from __future__ import annotations

from scara86.emulator.cpu import timing8086 as T
from scara86.emulator.cpu.biu8086 import CLOCKS, FIRST, FLUSH, NEXT, READ, SUSPEND, WRITE, WRITE_LAST

# The EA microcode before and after the displacement's bytes, by ModRM r/m
# (MartyPC cpu_808x/modrm.rs: BX+SI 4, BX+DI 5, BP+SI 5, BP+DI 4, one
# register 2; after a disp8 3, a disp16 2), each after the one clock of
# its jump; [disp16] alone: its two bytes at once, then 1 (the vectors:
# with the jump first every [disp16] read came out 2-3 clocks long).
EA_BEFORE = (4, 5, 5, 4, 2, 2, 2, 2)
EA_AFTER = {1: 3, 2: 2}

# Transfers of control: (clocks before the suspend, clocks from it to the
# flush) for jumps; Jcc: (clocks not taken, then taken: before the suspend,
# suspend to flush).
JUMP = {0xEB: (1, 4), 0xE9: (0, 4), 0xEA: (0, 2)}
JCC = {**{op: (1, 1, 4) for op in range(0x60, 0x80)},
       0xE0: (3, 2, 3), 0xE1: (3, 2, 3), 0xE2: (1, 4, 2), 0xE3: (3, 2, 3)}
CALL_NEAR = (0, 4, 3)       # clocks to the suspend, to the flush, to the push
RET = (0, 0, 1)             # clocks to the pop, to the suspend, to the flush
RET_IMM = (0, 4)            # RET n: clocks to the pop; after the immediate, to the flush
RETF = (0, 4, 1)            # to the first pop, between the pops, to the flush
PUSH = 3                    # clocks before the push
POP = (0, 0)                # before the pop, after it
# A memory operand that is read (and, for a read-modify-write, written back
# as part of the clocks after): the read this many clocks after the EA;
# the instruction's total is then its timing model's.
READ_AFTER_EA = 0
READ_TAIL = 6               # the read's own clocks as the total counts them (4 + the EU's 2)
LOAD_TO_IMMEDIATE = 2       # an immediate is read this many clocks after the memory operand (EALOAD: 1e2, RTN)
# Indirect JMP / CALL through FF, by a memory operand or not: (clocks to
# the suspend, suspend to the flush) after the operand (a register, or the
# EA and its read); CALL: then to the push.
JUMP_INDIRECT = {False: (1, 1), True: (3, 0)}
CALL_INDIRECT = {False: (1, 4, 3), True: (2, 0, 1)}
# CALL far (9A): clocks before the suspend, suspend to pushing CS, then to
# the flush, then to IP's push.
CALL_FAR = (1, 2, 0, 0)
# Through memory (FF /3; LDS/LES): the EA, the offset's read this many
# clocks after, the segment's this many after that; then CALL far: to the
# suspend, to pushing CS, to the flush (IP's push 3 after).  JMP far
# (FF /5) suspends before its reads, as MartyPC's microcode has it: after
# the EA, clocks to the suspend, to the offset's read, to the segment's,
# to the flush.
FAR_READS = {3: (3, 4), None: (4, 0)}
JUMP_FAR_MEMORY = (3, 1, 0, 2)
CALL_FAR_MEMORY = (0, 2, 1)
LOAD_POINTER_AFTER = 2      # LDS/LES: clocks after the segment's read
PUSH_MEMORY = (0, 5)        # FF /6: the operand's read after the EA, then the push
# POP m / POP r through 8F: clocks before the pop (after the EA), then to
# the write (memory) or the end (register).
POP_MEMORY = (3, 3)
POP_REGISTER = (1, 1)
PUSH_REGISTER = 4           # FF /6 with a register: clocks before the push
# A memory operand only written (MOV m,r / m,imm / m,sreg): the EA, its
# immediate, then the write, these many clocks of the total counted from it.
DONE_TO_IMMEDIATE = 2       # MOV m,imm: its immediate read this many clocks after the EA (EADONE: 1e3, RTN)
WRITE_OPS = {0x88: 5, 0x89: 5, 0xC6: 5, 0xC7: 5, 0x8C: 6}
# IN / OUT: IN's (clocks before its read, after it); OUT's clocks before its
# closing write (every vector of these exact with them).
IN = {0xE4: (1, 0), 0xE5: (1, 0), 0xEC: (0, 0), 0xED: (0, 0)}
OUT = {0xE6: 2, 0xE7: 2, 0xEE: 1, 0xEF: 1}
# Strings without REP: (clocks before the bus cycle, clocks counted after
# it beyond its 4): LODS, SCAS read; STOS's write is followed by two
# clocks.  XLAT reads like LODS.
LODS = (1, 2)
SCAS = (3, 2)
STOS = (1, 2)               # STOS: clocks before its write, after it (MartyPC: 11e, the jump to RNI)
XLAT = (3, 2)

# INT n / INT3 / INTO (its overflow taken): MartyPC's interrupt.rs order --
# the opcode's own clocks, then the vector's two reads with clocks before and
# between, SUSP, FLAGS pushed, CS pushed, the flush, IP pushed last: the
# clocks before each of those steps.
INT_ENTRY = {0xCD: 5, 0xCC: 4, 0xCE: 5}
INTERRUPT = (3, 1, 2, 4, 3, 3)
PUSH_OPS = frozenset(range(0x50, 0x58)) | {0x06, 0x0E, 0x16, 0x1E, 0x9C}
POP_OPS = frozenset(range(0x58, 0x60)) | {0x07, 0x0F, 0x17, 0x1F, 0x9D}
# Memory operands read, with ModRM: plain reads and read-modify-writes.
_ALU_READ = {b + d for b in range(0, 0x40, 8) for d in (2, 3)} | {0x38, 0x39}
_ALU_RMW = {b + d for b in range(0, 0x38, 8) for d in (0, 1)}
READ_OPS = frozenset(_ALU_READ | {0x84, 0x85, 0x8A, 0x8B, 0x8E} | set(range(0xD8, 0xE0)))
RMW_OPS = frozenset(_ALU_RMW | {0x86, 0x87, 0xD0, 0xD1, 0xD2, 0xD3})
GROUP_READS = {(op, reg) for op in (0x80, 0x81, 0x82, 0x83) for reg in range(8)} | \
    {(op, reg) for op in (0xF6, 0xF7) for reg in range(8)} | \
    {(op, reg) for op in (0xFE, 0xFF) for reg in (0, 1)}
# Of those, the read-modify-writes (ADD .. XOR, NOT, NEG, INC, DEC): their
# write closes the instruction, this many clocks of the total from its start.
GROUP_WRITES = {(op, reg) for op in (0x80, 0x81, 0x82, 0x83) for reg in range(7)} | \
    {(op, reg) for op in (0xF6, 0xF7) for reg in (2, 3)} | {(op, reg) for op in (0xFE, 0xFF) for reg in (0, 1)}
RMW_WRITE = 5
# Register-only instructions are the timing model's clocks as queue reads
# and work -- except these, whose work is bus cycles.
NOT_PLAIN = frozenset({0xA0, 0xA1, 0xA2, 0xA3, 0xD7, 0x8D, 0xC4, 0xC5, 0xF4, 0x9B,
                       0xCC, 0xCD, 0xCE, 0xCF, 0xC8, 0xCA} | set(range(0xD8, 0xE0)))


def has_modrm(op: int) -> bool:
    row = T.PLAIN.get(op)
    return op in T.GROUP_OPS or (row is not None and row["modrm"])


def _clocks(n: int) -> list:
    return [(CLOCKS, n)] if n > 0 else []


def _ea(modrm: int) -> tuple[list, int]:
    """The EA microcode's operations and its clocks."""
    mod, rm = modrm >> 6, modrm & 7
    if mod == 0 and rm == 6:
        return [(NEXT, None), (NEXT, None), (CLOCKS, 1)], 3
    ops = [(CLOCKS, 1 + EA_BEFORE[rm])] + [(NEXT, None)] * mod
    after = EA_AFTER.get(mod, 0)
    ops += _clocks(after)
    return ops, 1 + EA_BEFORE[rm] + mod + after


def program(code: bytes, t: T.Timing, total: int, *, taken: bool = False,
            target_odd: bool = False, sp_odd: bool = False, odd_word: bool = False, odd_port: bool = False):
    """The EU program of one instruction (`code`, decoded as `t`) whose
    timing-model clocks are `total`; None where its family has none.
    `taken`: a conditional transfer goes; `target_odd`: the transfer's
    target's parity; `sp_odd` / `odd_word` / `odd_port`: the stack / memory
    / port word is at an odd address (two bus cycles)."""
    if not t.known:
        return None
    n = t.prefixes
    ops = []
    for _ in range(n):
        ops += [(CLOCKS, 1), (FIRST, None)]
    head = 2 * n + 1                       # the clocks so far, the opcode's read included
    op = code[n]
    if not has_modrm(op):
        # An instruction without a ModRM spends a clock after its first byte
        # before it reads its operand (MartyPC's execute_instruction: "if the
        # last queue operation was a first byte, cycle").
        ops.append((CLOCKS, 1))
        head += 1
    length = t.length - n
    stack = 2 if sp_odd else 1
    word_cycles = 2 if odd_word else 1     # (a memory or string word at an odd address)
    rest = [(NEXT, None)] * (length - 1)
    got = _fixed_program(op, t, total, head, ops, rest, stack, word_cycles, taken, target_odd, odd_port)
    if got is not _OTHER:
        return got
    return _modrm_program(code, op, t, total, head, n, length, ops, rest, stack, word_cycles, target_odd)


_OTHER = object()      # (_fixed_program: not one of its instructions)


def _fixed_program(op, t, total, head, ops, rest, stack, word_cycles, taken, target_odd, odd_port):
    """The programs of the instructions without a ModRM byte that move IP,
    the stack or a port, the plain string ones and XLAT; _OTHER for the rest."""
    if op in JUMP:
        a, b = JUMP[op]
        return ops + rest + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(FLUSH, target_odd), (CLOCKS, 1)]
    if op in JCC:
        a, b, d = JCC[op]
        ops += rest + _clocks(a)
        if taken:
            ops += _clocks(b) + [(SUSPEND, None)] + _clocks(d) + [(FLUSH, target_odd), (CLOCKS, 1)]
        return ops
    if op == 0xE8:
        a, b, d = CALL_NEAR
        return ops + rest + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(FLUSH, target_odd)] + _clocks(d) + \
            [(WRITE_LAST, stack)]
    if op in (0xC3, 0xC1):
        a, b, d = RET
        return ops + _clocks(a) + [(READ, stack)] + _clocks(b) + [(SUSPEND, None)] + _clocks(d) + [(FLUSH, target_odd)]
    if op in (0xC2, 0xC0):
        a, b = RET_IMM
        return ops + _clocks(a) + [(READ, stack)] + rest + _clocks(b) + [(FLUSH, target_odd)]
    if op in (0xCB, 0xC9):
        a, b, c = RETF
        return ops + _clocks(a) + [(READ, stack)] + _clocks(b) + [(READ, stack)] + _clocks(c) + \
            [(FLUSH, target_odd)]
    if op == 0x9A:
        a, b, d, e = CALL_FAR
        return ops + rest + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(READ, stack)] + _clocks(d) + \
            [(FLUSH, target_odd)] + _clocks(e) + [(WRITE_LAST, stack)]
    if op in INT_ENTRY and (op != 0xCE or taken):
        a, b, c, d, e, f = INTERRUPT
        return ops + rest + _clocks(INT_ENTRY[op] + a) + [(READ, 1)] + _clocks(b) + [(READ, 1), (SUSPEND, None)] + \
            _clocks(c) + [(WRITE, stack)] + _clocks(d) + [(WRITE, stack)] + _clocks(e) + [(FLUSH, target_odd)] + \
            _clocks(f) + [(WRITE_LAST, stack)]
    if op in IN or op in OUT:
        cycles = 2 if odd_port else 1
        if op in OUT:
            return ops + rest + _clocks(OUT[op]) + [(WRITE_LAST, cycles)]
        a, b = IN[op]
        return ops + rest + _clocks(a) + [(READ, cycles)] + _clocks(b)
    if op in PUSH_OPS:
        return ops + _clocks(PUSH) + [(WRITE_LAST, stack)]
    if op in POP_OPS:
        a, b = POP
        return ops + _clocks(a) + [(READ, stack)] + _clocks(b)
    if t.string and not t.rep and op in (0xAC, 0xAD, 0xAE, 0xAF, 0xAA, 0xAB):
        if op in (0xAA, 0xAB):
            a, b = STOS
            return ops + _clocks(a) + [(WRITE, word_cycles)] + _clocks(b)
        a, b = LODS if op in (0xAC, 0xAD) else SCAS
        tail = total - head - a - 4 * word_cycles - b
        return None if tail < 0 else ops + _clocks(a) + [(READ, word_cycles)] + _clocks(tail)
    if op == 0xD7:
        a, b = XLAT
        tail = total - head - a - 4 - b
        return None if tail < 0 else ops + _clocks(a) + [(READ, 1)] + _clocks(tail)
    return _OTHER


def _modrm_program(code, op, t, total, head, n, length, ops, rest, stack, word_cycles, target_odd):
    """The programs of the instructions with a ModRM byte (and the plain rest)."""
    modrm = code[n + 1] if t.length > n + 1 else None
    memory = t.memory
    reg = (modrm >> 3) & 7 if modrm is not None else None
    operand = []
    if memory:
        ea_ops, ea_clocks = _ea(modrm)
        operand = [(NEXT, None)] + ea_ops
        imm = length - 2 - sum(1 for k, _ in ea_ops if k == NEXT)      # (after ModRM and displacement)
    if memory and (op == 0xFF and reg in (3, 5, 6, 7) or op in (0xC4, 0xC5)):
        if op == 0xFF and reg >= 6:
            s_, a = PUSH_MEMORY
            return ops + operand + _clocks(s_) + [(READ, word_cycles)] + _clocks(a) + [(WRITE_LAST, stack)]
        if op == 0xFF and reg == 5:
            a, b, g, c = JUMP_FAR_MEMORY
            return ops + operand + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(READ, word_cycles)] + \
                _clocks(g) + [(READ, word_cycles)] + _clocks(c) + [(FLUSH, target_odd), (CLOCKS, 1)]
        s_, g = FAR_READS[reg if op == 0xFF else None]
        ops += operand + _clocks(s_) + [(READ, word_cycles)] + _clocks(g) + [(READ, word_cycles)]
        if op in (0xC4, 0xC5):
            return ops + _clocks(LOAD_POINTER_AFTER)
        a, b, d = CALL_FAR_MEMORY
        return ops + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(READ, stack)] + _clocks(d) + \
            [(FLUSH, target_odd)] + _clocks(3) + [(WRITE_LAST, stack)]
    if op == 0xFF and reg in (2, 4):
        if memory:
            operand += _clocks(READ_AFTER_EA) + [(READ, word_cycles)]
        else:
            operand = [(NEXT, None)]
        if reg == 4:
            a, b = JUMP_INDIRECT[memory]
            return ops + operand + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(FLUSH, target_odd), (CLOCKS, 1)]
        a, b, d = CALL_INDIRECT[memory]
        return ops + operand + _clocks(a) + [(SUSPEND, None)] + _clocks(b) + [(FLUSH, target_odd)] + \
            _clocks(d) + [(WRITE_LAST, stack)]
    if op == 0xFF and reg >= 6:
        return ops + rest + _clocks(PUSH_REGISTER) + [(WRITE_LAST, stack)]
    if op == 0x8F:
        if memory:
            a, b = POP_MEMORY
            return ops + operand + _clocks(a) + [(READ, stack)] + _clocks(b) + [(WRITE_LAST, word_cycles)]
        a, b = POP_REGISTER
        return ops + rest + _clocks(a) + [(READ, stack)] + _clocks(b)
    if memory and op in WRITE_OPS:
        x = total - head - 1 - ea_clocks - imm - WRITE_OPS[op] - 4 * (word_cycles - 1)
        if x < 0:
            return None
        k = min(DONE_TO_IMMEDIATE, x) if imm else 0
        return ops + operand + _clocks(k) + [(NEXT, None)] * imm + _clocks(x - k) + [(WRITE_LAST, word_cycles)]
    if memory and (op in READ_OPS or op in RMW_OPS or (op, reg) in GROUP_READS):
        direct = modrm >> 6 == 0 and modrm & 7 == 6        # ([disp16]: one clock more of the total after the read)
        tail = total - head - 1 - ea_clocks - READ_AFTER_EA - READ_TAIL - direct - 4 * (word_cycles - 1) - imm
        if tail < 0:
            return None
        k = min(LOAD_TO_IMMEDIATE, tail) if imm else 0
        ops += operand + _clocks(READ_AFTER_EA) + [(READ, word_cycles)] + _clocks(k) + [(NEXT, None)] * imm
        tail -= k
        if op in RMW_OPS or (op, reg) in GROUP_WRITES:
            x = tail - RMW_WRITE - 4 * (word_cycles - 1)
            if x >= 0:
                return ops + _clocks(x) + [(WRITE_LAST, word_cycles)]
        return ops + _clocks(tail)
    if memory or t.ea_xfers or t.stack_xfers or t.branch or t.string or t.port_dx \
            or t.port_imm is not None or op in NOT_PLAIN:
        return None
    if op in (0xFE, 0xFF) and modrm is not None and (modrm >> 3) & 7 >= 2:
        return None                            # (indirect transfers)
    work = total - head - (length - 1)
    if work < 0:
        return None
    return ops + rest + _clocks(work)


def stand_in(code: bytes, t: T.Timing, total: int) -> list:
    """A program that only reads the instruction's bytes and spends its
    clocks: what moves the BIU on across an instruction without a program
    of its own (its bus cycles are not the BIU's to see)."""
    n = t.prefixes
    ops = []
    for _ in range(min(n, max(t.length - 1, 0))):
        ops += [(CLOCKS, 1), (FIRST, None)]
    reads = max(t.length - n - 1, 0)
    return ops + [(NEXT, None)] * reads + _clocks(total - 2 * n - 1 - reads)


def direct_target(code: bytes, t: T.Timing, address: int):
    """The IP a direct transfer goes to (rel8, rel16, far), or None."""
    n = t.prefixes
    op = code[n] if n < len(code) else None
    end = address + t.length
    if op in JCC or op == 0xEB:
        d = code[n + 1]
        return (end + (d - 256 if d & 0x80 else d)) & 0xFFFF
    if op in (0xE8, 0xE9):
        return (end + int.from_bytes(code[n + 1:n + 3], "little")) & 0xFFFF
    if op in (0xEA, 0x9A):
        return int.from_bytes(code[n + 1:n + 3], "little")
    return None
