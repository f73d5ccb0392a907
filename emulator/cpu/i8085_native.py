"""The 8085A core at native speed: the same instruction set, T-states and
block rule as `i8085.py` (the reference), run by a numba-compiled loop.

What it keeps exactly as the Python core does it:
- the T-states of `i8085_ops.OPS` (the one table), charged per instruction,
  the taken figure for a conditional that is taken;
- the *block rule*: the reference runs straight-line code as compiled
  blocks (up to MAX_BLOCK instructions, ended by a jump, call, return,
  restart, OUT, SIM, HLT or EI) and looks at its interrupt inputs only
  between blocks; a block that could end past the time limit is run one
  instruction at a time instead.  The native loop finds the same blocks
  (`_extent`, from the same table) and stops at the same points, so an
  interrupt is taken at the same T-state on both;
- a store into the bytes of the block being run ends the block after it;
- a memory access carries its instruction's starting T-state.

What it leaves to Python -- the loop stops *before* the instruction, with
nothing of it done, and the Python core runs that one instruction
(`I8085._run_native`): IN, OUT, RIM, SIM; a read or write of a page the
board marks slow (`rk` / `wk`) unless it is a register of the servo I/O
block that the loop may touch itself (`ServoIO.native_offsets`: the
encoder latches, switches, DAC and amplifier bytes, living in the
ServoIO's `regs` array); a write into RAM holding the reference's
compiled code.
The loop also does what the reference does between its blocks (in its
order: `I8085._between_blocks`): EI's shielded instruction (run as a block
of its own, IE set after it), the acknowledge of RST 7.5 / 6.5 / 5.5 (the
return address pushed, 12 T-states, IE off, the 7.5 latch cleared) from
the interrupt inputs Python packs into st[IRQ] / st[MASKS] at each entry
(they change only while Python runs: a device's event or an instruction
the loop left to Python), RST 7.5's rises handed to the core by the 8155
(I8085.rise_at: its blocks cut there, the latch set at the boundary), and
HLT's wait to the limit or the next handed rise.  TRAP, INTR, an
acknowledge with an observer (`on_ack`: the probe), the probe's watched
return (I8085.watch_pc) and a push onto a slow page go back to Python
(AT_BOUNDARY).  Breakpoints and instruments
(`on_block`) stay with the Python core, which runs alone whenever any of
those is set.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:          # pragma: no cover - numba is a dependency; the reference path stands alone
    numba = None

from . import i8085 as ref
from . import i8085_codegen as codegen
from .i8085_native_state import (  # noqa: F401  (the loop's layout: the core and the board take it from here too)
    _call_step, _land, _pair, _pending_at, _rd, _rslow, _wr, _wslow, A, ACK_PYTHON, AT_BOUNDARY, AT_LIMIT, B, BLEFT,
    BLEN, BLO, C, D, E, EDGE_PYTHON, EIPEND, F, FALL, H, HALTED, HALTED_T, ICOUNT, IE, IRQ, IRQ_INTR, IRQ_R75,
    IRQ_RST55, IRQ_RST65, IRQ_TRAP, L, LIMIT, MASKS, MMIO, NEEDS_PYTHON, NO_PHYSICS, NSTATE, P_BASE, P_END, P_FIRST,
    P_HEAD, P_PAGES, P_PHYSICS, P_STEP_CTX, P_STEP_FN, P_TPC, P_TRACED, PC, PENDING_PAGE, PHYSICS_DUE, REGS, RISE,
    RISEN, RPERIOD, SHIELD, SP, T, WATCH_PC, WATCH_SP)
from .i8085_ops import OPS

FAMILY_NAMES = tuple(sorted({o.family for o in OPS}))
_F = {name: i for i, name in enumerate(FAMILY_NAMES)}
FAM = np.array([_F[o.family] for o in OPS], np.int64)
SIZE = np.array([o.size for o in OPS], np.int64)
TS = np.array([o.t for o in OPS], np.int64)
TT = np.array([o.t_taken for o in OPS], np.int64)
ARG0 = np.array([o.args[0] if o.args else 0 for o in OPS], np.int64)
ARG1 = np.array([o.args[1] if len(o.args) > 1 else 0 for o in OPS], np.int64)
# Which instructions end a block: as the reference's generator says.
ENDS = np.array([1 if codegen.gen(o, 0, 0, 0, 0)[1] else 0 for o in OPS], np.int64)
MAX_BLOCK = ref.MAX_BLOCK
ACK_RESTART = ref.ACK_RESTART
NO_RISE = ref.NO_RISE
# Instructions only the Python core runs (they reach the board's ports or
# the interrupt controller's state).
PYTHON_ONLY = np.array([1 if o.family in ("in", "out", "rim", "sim") else 0 for o in OPS], np.int64)

SZP = np.frombuffer(codegen.SZP, np.uint8)
ADDF = np.frombuffer(codegen.ADDF, np.uint8)
SUBF = np.frombuffer(codegen.SUBF, np.uint8)
INRF = np.frombuffer(codegen.INRF, np.uint8)
DCRF = np.frombuffer(codegen.DCRF, np.uint8)
ANDF = np.frombuffer(codegen.ANDF, np.uint8)
ORF = np.frombuffer(codegen.ORF, np.uint8)
DAA_A = np.array([a for a, _ in codegen.DAA], np.int64)
DAA_F = np.array([f for _, f in codegen.DAA], np.int64)

(F_NOP, F_LXI, F_INX, F_DCX, F_DAD, F_STAX, F_LDAX, F_INR, F_DCR, F_MVI, F_RLC, F_RRC, F_RAL, F_RAR,
 F_SHLD, F_LHLD, F_STA, F_LDA, F_DAA, F_CMA, F_STC, F_CMC, F_HLT, F_MOV, F_ALU, F_ALUI, F_JMP,
 F_JCC, F_JK, F_CALL, F_CCC, F_RET, F_RCC, F_RST, F_RSTV, F_POP, F_PUSH, F_XTHL, F_PCHL, F_XCHG,
 F_DI, F_EI, F_SPHL, F_DSUB, F_ARHL, F_RDEL, F_LDHI, F_LDSI, F_SHLX, F_LHLX) = (
    _F[n] for n in ("nop", "lxi", "inx", "dcx", "dad", "stax", "ldax", "inr", "dcr", "mvi", "rlc", "rrc",
                    "ral", "rar", "shld", "lhld", "sta", "lda", "daa", "cma", "stc", "cmc", "hlt", "mov",
                    "alu", "alui", "jmp", "jcc", "jk", "call", "ccc", "ret", "rcc", "rst", "rstv", "pop",
                    "push", "xthl", "pchl", "xchg", "di", "ei", "sphl", "dsub", "arhl", "rdel", "ldhi",
                    "ldsi", "shlx", "lhlx"))
assert set(FAMILY_NAMES) - set(_F) == set()

_jit = (lambda **kw: (lambda f: numba.njit(**kw)(f))) if numba is not None else (lambda **kw: (lambda f: f))


@_jit(inline="always", cache=True)
def _cond(k, f):
    """The condition of Jcc/Ccc/Rcc number k (NZ Z NC C PO PE P M)."""
    if k == 0:
        return (f & 0x40) == 0
    if k == 1:
        return (f & 0x40) != 0
    if k == 2:
        return (f & 0x01) == 0
    if k == 3:
        return (f & 0x01) != 0
    if k == 4:
        return (f & 0x04) == 0
    if k == 5:
        return (f & 0x04) != 0
    if k == 6:
        return (f & 0x80) == 0
    return (f & 0x80) != 0


@_jit(cache=True)
def extent(mem, pc, limit_t):
    """(instructions, bytes) of the reference's block at pc, run from time
    limit_t T-states before the limit: one instruction when the whole
    block might not end in time (the reference's single step)."""
    off = 0
    tmax = 0
    n = 0
    p = pc
    while n < MAX_BLOCK:
        op = mem[p]
        tmax = off + max(TS[op], TT[op])
        off += TS[op]
        p = (p + SIZE[op]) & 0xFFFF
        n += 1
        if ENDS[op]:
            break
    if tmax > limit_t:
        return 1, SIZE[mem[pc]]
    return n, (p - pc) & 0xFFFF


@_jit(cache=True)
def run(st, mem, rk, wk, code, regs, sio_r, sio_w, pend):
    """Run from st's state until the limit (at a block boundary; HALTED:
    waited out to it), a block boundary whose acknowledge Python must do
    (AT_BOUNDARY), or an instruction that needs Python (pc at it, nothing
    of it done)."""
    r = np.zeros(8, np.int64)
    r[0], r[1], r[2], r[3], r[4], r[5], r[7] = st[B], st[C], st[D], st[E], st[H], st[L], st[A]
    f = st[F]
    sp = st[SP]
    pc = st[PC]
    t = st[T]
    ic = st[ICOUNT]
    limit = st[LIMIT]
    mmio = st[MMIO]
    why = AT_LIMIT
    while True:
        if st[BLEFT] == 0:
            if pc == st[WATCH_PC] and sp == st[WATCH_SP]:
                why = AT_BOUNDARY
                break
            if t >= limit:
                why = AT_LIMIT
                break
            if t >= st[RISE] or (st[EDGE_PYTHON] != 0 and t >= st[FALL] and st[FALL] < st[RISE]):
                # The handed timer's edges (I8085._edges): the fall just
                # before its rise, the rise latched -- or Python's, watched.
                if st[EDGE_PYTHON] != 0:
                    why = AT_BOUNDARY
                    break
                while t >= st[RISE]:
                    if st[FALL] < st[RISE]:
                        st[FALL] = st[FALL] + st[RPERIOD] if st[RPERIOD] != 0 else NO_RISE
                        continue
                    st[RISE] = st[RISE] + st[RPERIOD] if st[RPERIOD] != 0 else NO_RISE
                    st[IRQ] |= IRQ_R75
                    st[RISEN] += 1
            if st[EIPEND] != 0:
                # EI's shielded instruction: a block of its own, IE set after it.
                st[EIPEND] = 0
                st[SHIELD] = 1
                st[BLEFT] = 1
                st[BLO] = pc
                st[BLEN] = SIZE[mem[pc]]
            else:
                irq = st[IRQ]
                vector = -1
                if irq & IRQ_TRAP:
                    why = AT_BOUNDARY
                    break
                if st[IE] != 0:
                    m = st[MASKS]
                    if irq & IRQ_R75 and not m & 4:
                        vector = 0x3C
                    elif irq & IRQ_RST65 and not m & 2:
                        vector = 0x34
                    elif irq & IRQ_RST55 and not m & 1:
                        vector = 0x2C
                    elif irq & IRQ_INTR:
                        why = AT_BOUNDARY
                        break
                if vector >= 0:
                    # The acknowledge (I8085._take / _restart): the return
                    # address pushed, then 12 T-states.
                    w0 = (sp - 1) & 0xFFFF
                    w1 = (sp - 2) & 0xFFFF
                    if (st[ACK_PYTHON] != 0 or (w0 >> 8) == mmio or (w1 >> 8) == mmio
                            or _wslow(wk, code, sio_w, mmio, w0) or _wslow(wk, code, sio_w, mmio, w1)):
                        why = AT_BOUNDARY
                        break
                    if pend[P_END] != 0 and _pending_at(rk, wk, -1, -1, w0, w1):
                        _land(pend, mem, rk, wk, t)
                    mem[w0] = pc >> 8
                    mem[w1] = pc & 0xFF
                    sp = w1
                    pc = vector
                    t += ACK_RESTART
                    st[HALTED] = 0
                    st[IE] = 0
                    if vector == 0x3C:
                        st[IRQ] = irq & ~IRQ_R75
                    continue
                if st[HALTED] != 0:
                    wake = min(limit, st[RISE])
                    if st[EDGE_PYTHON] != 0:
                        wake = min(wake, st[FALL])
                    st[HALTED_T] += wake - t
                    t = wake                   # nothing to do until an interrupt (or a handed edge)
                    if wake >= limit:
                        why = AT_LIMIT
                        break
                    continue
                n, ln = extent(mem, pc, min(limit, st[RISE]) - t)
                st[BLEFT] = n
                st[BLO] = pc
                st[BLEN] = ln
        op = mem[pc]
        if PYTHON_ONLY[op]:
            why = NEEDS_PYTHON
            break
        fam = FAM[op]
        arg0 = ARG0[op]
        arg1 = ARG1[op]
        nxt = (pc + SIZE[op]) & 0xFFFF
        b1 = np.int64(mem[(pc + 1) & 0xFFFF])
        imm = np.int64(mem[(pc + 2) & 0xFFFF]) << 8 | b1
        dt = TS[op]
        npc = nxt
        hit = False
        hl = r[4] << 8 | r[5]
        # --- where it reads (x0, x1) and writes (w0, w1): all checked
        # before anything is done, so that Python can run it whole --------
        x0 = -1
        x1 = -1
        w0 = -1
        w1 = -1
        if fam == F_MOV:
            if arg1 == 6:
                x0 = hl
            elif arg0 == 6:
                w0 = hl
        elif fam == F_ALU:
            if arg1 == 6:
                x0 = hl
        elif fam == F_INR or fam == F_DCR:
            if arg0 == 6:
                x0 = hl
                w0 = hl
        elif fam == F_MVI:
            if arg0 == 6:
                w0 = hl
        elif fam == F_STAX:
            w0 = _pair(r, sp, arg0)
        elif fam == F_LDAX:
            x0 = _pair(r, sp, arg0)
        elif fam == F_STA:
            w0 = imm
        elif fam == F_LDA:
            x0 = imm
        elif fam == F_SHLD or fam == F_SHLX:
            w0 = imm if fam == F_SHLD else _pair(r, sp, 1)
            w1 = (w0 + 1) & 0xFFFF
        elif fam == F_LHLD or fam == F_LHLX:
            x0 = imm if fam == F_LHLD else _pair(r, sp, 1)
            x1 = (x0 + 1) & 0xFFFF
        elif fam == F_PUSH or fam == F_CALL or fam == F_RST or fam == F_CCC or fam == F_RSTV:
            if (fam == F_PUSH or fam == F_CALL or fam == F_RST or (fam == F_CCC and _cond(arg0, f))
                    or (fam == F_RSTV and (f & 0x02) != 0)):
                w0 = (sp - 1) & 0xFFFF
                w1 = (sp - 2) & 0xFFFF
        elif fam == F_POP or fam == F_RET or fam == F_RCC or fam == F_XTHL:
            if fam != F_RCC or _cond(arg0, f):
                x0 = sp
                x1 = (sp + 1) & 0xFFFF
            if fam == F_XTHL:
                w0 = x0
                w1 = x1
        if pend[P_END] != 0 and _pending_at(rk, wk, x0, x1, w0, w1):
            _land(pend, mem, rk, wk, t)
        if t * pend[P_TPC] >= pend[P_PHYSICS] and ((x0 >> 8) == mmio or (x1 >> 8) == mmio
                                                   or (w0 >> 8) == mmio or (w1 >> 8) == mmio):
            nxt_step = -1
            if pend[P_STEP_FN] != 0:
                nxt_step = _call_step(pend[P_STEP_FN], pend[P_STEP_CTX], t * pend[P_TPC])
            if nxt_step < 0:
                why = PHYSICS_DUE
                break
            pend[P_PHYSICS] = nxt_step
        if ((x0 >= 0 and _rslow(rk, sio_r, mmio, x0)) or (x1 >= 0 and _rslow(rk, sio_r, mmio, x1))
                or (w0 >= 0 and _wslow(wk, code, sio_w, mmio, w0))
                or (w1 >= 0 and _wslow(wk, code, sio_w, mmio, w1))):
            why = NEEDS_PYTHON
            break
        # --- what it does (as the reference's generator for its family) ---
        if fam == F_MOV:
            v = _rd(mem, rk, regs, x0) if arg1 == 6 else r[arg1]
            if arg0 == 6:
                hit = _wr(mem, wk, regs, st, w0, v)
            else:
                r[arg0] = v
        elif fam == F_ALU or fam == F_ALUI:
            a = r[7]
            if fam == F_ALUI:
                v = b1
            else:
                v = _rd(mem, rk, regs, x0) if arg1 == 6 else r[arg1]
            if arg0 == 0:
                f = np.int64(ADDF[a << 8 | v])
                a = (a + v) & 0xFF
            elif arg0 == 1:
                cy = f & 1
                f = np.int64(ADDF[cy << 16 | a << 8 | v])
                a = (a + v + cy) & 0xFF
            elif arg0 == 2:
                f = np.int64(SUBF[a << 8 | v])
                a = (a - v) & 0xFF
            elif arg0 == 3:
                cy = f & 1
                f = np.int64(SUBF[cy << 16 | a << 8 | v])
                a = (a - v - cy) & 0xFF
            elif arg0 == 4:
                a &= v
                f = np.int64(ANDF[a])
            elif arg0 == 5:
                a ^= v
                f = np.int64(ORF[a])
            elif arg0 == 6:
                a |= v
                f = np.int64(ORF[a])
            else:
                f = np.int64(SUBF[a << 8 | v])
            r[7] = a
        elif fam == F_NOP:
            pass
        elif fam == F_LXI or fam == F_INX or fam == F_DCX or fam == F_LDHI or fam == F_LDSI:
            i = arg0
            if fam == F_LXI:
                w = imm
            elif fam == F_INX:
                w = _pair(r, sp, i) + 1
                f = (f & 0xDF) | (0x20 if w > 0xFFFF else 0)
                w &= 0xFFFF
            elif fam == F_DCX:
                w = _pair(r, sp, i) - 1
                f = (f & 0xDF) | (0x20 if w < 0 else 0)
                w &= 0xFFFF
            else:
                w = ((hl if fam == F_LDHI else sp) + b1) & 0xFFFF
                i = 1
            if i == 3:
                sp = w
            else:
                r[2 * i] = w >> 8
                r[2 * i + 1] = w & 0xFF
        elif fam == F_DAD:
            w = hl + _pair(r, sp, arg0)
            f = (f & 0xFE) | (w >> 16)
            r[4] = (w >> 8) & 0xFF
            r[5] = w & 0xFF
        elif fam == F_STAX or fam == F_STA:
            hit = _wr(mem, wk, regs, st, w0, r[7])
        elif fam == F_LDAX or fam == F_LDA:
            r[7] = _rd(mem, rk, regs, x0)
        elif fam == F_INR or fam == F_DCR:
            v = _rd(mem, rk, regs, x0) if arg0 == 6 else r[arg0]
            if fam == F_INR:
                f = (f & 1) | np.int64(INRF[v])
                v = (v + 1) & 0xFF
            else:
                f = (f & 1) | np.int64(DCRF[v])
                v = (v - 1) & 0xFF
            if arg0 == 6:
                hit = _wr(mem, wk, regs, st, w0, v)
            else:
                r[arg0] = v
        elif fam == F_MVI:
            if arg0 == 6:
                hit = _wr(mem, wk, regs, st, w0, b1)
            else:
                r[arg0] = b1
        elif fam == F_RLC or fam == F_RRC or fam == F_RAL or fam == F_RAR:
            a = r[7]
            if fam == F_RLC:
                f = (f & 0xFE) | (a >> 7)
                a = ((a << 1) | (a >> 7)) & 0xFF
            elif fam == F_RRC:
                f = (f & 0xFE) | (a & 1)
                a = ((a >> 1) | (a << 7)) & 0xFF
            elif fam == F_RAL:
                w = (a << 1) | (f & 1)
                f = (f & 0xFE) | (w >> 8)
                a = w & 0xFF
            else:
                w = (a >> 1) | ((f & 1) << 7)
                f = (f & 0xFE) | (a & 1)
                a = w
            r[7] = a
        elif fam == F_SHLD or fam == F_SHLX:
            hit = _wr(mem, wk, regs, st, w0, r[5])
            hit |= _wr(mem, wk, regs, st, w1, r[4])
        elif fam == F_LHLD or fam == F_LHLX:
            lo = _rd(mem, rk, regs, x0)
            r[4] = _rd(mem, rk, regs, x1)
            r[5] = lo
        elif fam == F_DAA:
            key = (f & 0x11) << 8 | r[7]
            r[7] = DAA_A[key]
            f = DAA_F[key]
        elif fam == F_CMA:
            r[7] ^= 0xFF
        elif fam == F_STC:
            f |= 1
        elif fam == F_CMC:
            f ^= 1
        elif fam == F_HLT:
            st[HALTED] = 1
        elif fam == F_JMP:
            npc = imm
        elif fam == F_JCC or fam == F_JK:
            if fam == F_JCC:
                cond = _cond(arg0, f)
            else:
                cond = ((f & 0x20) != 0) == (arg0 != 0)
            if cond:
                npc = imm
                dt = TT[op]
        elif fam == F_CALL or fam == F_RST or fam == F_CCC or fam == F_RSTV:
            if w0 >= 0:
                hit = _wr(mem, wk, regs, st, w0, nxt >> 8)
                hit |= _wr(mem, wk, regs, st, w1, nxt & 0xFF)
                sp = w1
                if fam == F_CALL or fam == F_CCC:
                    npc = imm
                elif fam == F_RST:
                    npc = arg0 * 8
                else:
                    npc = 0x40
                if fam == F_CCC or fam == F_RSTV:
                    dt = TT[op]
        elif fam == F_RET or fam == F_RCC or fam == F_POP:
            if x0 >= 0:
                lo = _rd(mem, rk, regs, x0)
                hi = _rd(mem, rk, regs, x1)
                sp = (sp + 2) & 0xFFFF
                if fam == F_POP:
                    if arg0 == 3:
                        r[7] = hi
                        f = lo & 0xF7
                    else:
                        r[2 * arg0] = hi
                        r[2 * arg0 + 1] = lo
                else:
                    npc = hi << 8 | lo
                    if fam == F_RCC:
                        dt = TT[op]
        elif fam == F_PUSH:
            if arg0 == 3:
                hi = r[7]
                lo = f
            else:
                hi = r[2 * arg0]
                lo = r[2 * arg0 + 1]
            hit = _wr(mem, wk, regs, st, w0, hi)
            hit |= _wr(mem, wk, regs, st, w1, lo)
            sp = w1
        elif fam == F_XTHL:
            lo = _rd(mem, rk, regs, x0)
            hi = _rd(mem, rk, regs, x1)
            hit = _wr(mem, wk, regs, st, w0, r[5])
            hit |= _wr(mem, wk, regs, st, w1, r[4])
            r[4] = hi
            r[5] = lo
        elif fam == F_PCHL:
            npc = hl
        elif fam == F_XCHG:
            r[2], r[4] = r[4], r[2]
            r[3], r[5] = r[5], r[3]
        elif fam == F_DI:
            st[IE] = 0
        elif fam == F_EI:
            st[EIPEND] = 1
        elif fam == F_SPHL:
            sp = hl
        elif fam == F_DSUB:
            bc = _pair(r, sp, 0)
            w = hl - bc
            res = w & 0xFFFF
            fl = ((res >> 8) & 0x80 | (0x40 if res == 0 else 0) | (np.int64(SZP[res & 0xFF]) & 0x04)
                  | (1 if w < 0 else 0))
            if (hl & 0xFFF) < (bc & 0xFFF):
                fl |= 0x10
            if (hl ^ bc) & (hl ^ res) & 0x8000:
                fl |= 0x02
            if ((fl & 0x80) != 0) != ((fl & 0x02) != 0):
                fl |= 0x20
            f = fl
            r[4] = res >> 8
            r[5] = res & 0xFF
        elif fam == F_ARHL:
            f = (f & 0xFE) | (r[5] & 1)
            w = (hl >> 1) | (hl & 0x8000)
            r[4] = w >> 8
            r[5] = w & 0xFF
        elif fam == F_RDEL:
            w = _pair(r, sp, 1)
            res = ((w << 1) | (f & 1)) & 0xFFFF
            f = (f & 0xFC) | (w >> 15) | (0x02 if (w ^ res) & 0x8000 else 0)
            r[2] = res >> 8
            r[3] = res & 0xFF
        pc = npc
        t += dt
        ic += 1
        st[BLEFT] -= 1
        if hit:
            st[BLEFT] = 0             # it patched its own block: fetched again from here
        if st[SHIELD] != 0:
            st[SHIELD] = 0
            st[IE] = 1
    st[A], st[B], st[C], st[D], st[E], st[H], st[L] = r[7], r[0], r[1], r[2], r[3], r[4], r[5]
    st[F] = f
    st[SP] = sp
    st[PC] = pc
    st[T] = t
    st[ICOUNT] = ic
    return why


def available() -> bool:
    return numba is not None
