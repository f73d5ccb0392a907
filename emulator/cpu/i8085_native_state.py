"""The 8085 native loop's state and memory (i8085_native.run): the layout
of its state array and of the main board's pending dual-port RAM writes
(the servo board and the core fill them), and its memory accesses: by
page kind, the servo I/O block's registers in place, the pending writes
landed at their times, the physics' steps called natively.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:          # pragma: no cover - numba is a dependency; the reference path stands alone
    numba = None

from .. import native as shared

# The state array: registers, time, the block being run.
(A, F, B, C, D, E, H, L, SP, PC, T, ICOUNT, LIMIT, IE, HALTED, EIPEND,
 BLEFT, BLO, BLEN, MMIO, IRQ, MASKS, ACK_PYTHON, HALTED_T, SHIELD,
 RISE, RPERIOD, FALL, EDGE_PYTHON, RISEN, WATCH_PC, WATCH_SP, NSTATE) = range(33)
# RISE / RPERIOD / FALL: RST 7.5's handed edges (I8085.rise_at, rise_period,
# fall_at); EDGE_PYTHON: they are watched (I8085.on_edge: Python takes each);
# RISEN: rises the loop latched itself.  WATCH_PC / WATCH_SP: a block
# boundary where pc and sp are these goes back to Python (I8085.watch_pc:
# the probe's watch for a handler's return; -1: none).
# st[IRQ]: the interrupt inputs as the core saw them at entry (the 7.5
# latch comes back cleared when the loop took it).
IRQ_R75, IRQ_RST65, IRQ_RST55, IRQ_INTR, IRQ_TRAP = 1, 2, 4, 8, 16
REGS = ("a", "f", "b", "c", "d", "e", "h", "l", "sp", "pc", "t", "icount", "limit", "ie", "halted",
        "ei_pending")

# Why the loop returned.
AT_LIMIT, AT_BOUNDARY, NEEDS_PYTHON, PHYSICS_DUE = range(4)

_jit = (lambda **kw: (lambda f: numba.njit(**kw)(f))) if numba is not None else (lambda **kw: (lambda f: f))


# A page of the dual-port RAM while the main board has writes pending in it
# (emulator/servoboard.py): before an instruction that touches it, the loop
# lands the writes due by the instruction's start (as the board's slow path
# does for the reference core, which gets the same starting T-state).  The
# pending list (`pend`): [first, end, master ticks per T-state, the RAM's
# first address, its pages, traced, the physics' slots] then (tick, offset,
# byte) triples.
PENDING_PAGE = 3
P_FIRST, P_END, P_TPC, P_BASE, P_PAGES, P_TRACED, P_PHYSICS, P_STEP_FN, P_STEP_CTX = range(9)
P_HEAD = 10
# P_PHYSICS: the master tick of the arm's next physics step (sim/bridge.py):
# before an instruction starting then or later that touches the servo I/O
# block the steps due by its start are run -- by the function at P_STEP_FN
# (int64 f(int64 *context, int64 tick): sim/stepper.py's, with its context
# at P_STEP_CTX; it answers the next step's tick, or -1 where Python must
# take a step), or else by Python: the loop returns (PHYSICS_DUE, nothing
# of the instruction done), Python brings the physics up to it, and the
# loop goes on with the instruction.
NO_PHYSICS = 1 << 62


if numba is not None:
    from numba import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _call_step(typingctx, fn, ctx, tick):
        """int64 fn(int64 *ctx, int64 tick), fn and ctx given as addresses."""
        sig = _types.int64(fn, ctx, tick)

        def codegen(cgctx, builder, sig, args):
            from llvmlite import ir
            i64 = ir.IntType(64)
            fnty = ir.FunctionType(i64, [i64.as_pointer(), i64])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            return builder.call(f, [builder.inttoptr(args[1], i64.as_pointer()), args[2]])
        return sig, codegen


@_jit(inline="always", cache=True)
def _land(pend, mem, rk, wk, t):
    """The pending writes due by T-state t into the memory; the pages
    unmarked once none is left."""
    k = pend[P_FIRST]
    end = pend[P_END]
    tick = t * pend[P_TPC]
    base = pend[P_BASE]
    while k < end and pend[P_HEAD + 3 * k] <= tick:
        mem[base + pend[P_HEAD + 3 * k + 1]] = pend[P_HEAD + 3 * k + 2]
        k += 1
    if k == end:
        pend[P_FIRST] = 0
        pend[P_END] = 0
        if pend[P_TRACED] == 0:
            page = base >> 8
            for i in range(pend[P_PAGES]):
                rk[page + i] = 0
                wk[page + i] = 0
    else:
        pend[P_FIRST] = k


@_jit(inline="always", cache=True)
def _rslow(rk, sio_r, mmio, x):
    """A read the loop cannot do itself."""
    k = rk[x >> 8]
    if k == 0 or k == PENDING_PAGE:
        return False
    return (x >> 8) != mmio or sio_r[x & 0xFF] == 0


@_jit(inline="always", cache=True)
def _wslow(wk, code, sio_w, mmio, x):
    k = wk[x >> 8]
    if k == 0 or k == PENDING_PAGE:
        return False
    if k == 2:
        return code[x] != 0
    return (x >> 8) != mmio or sio_w[x & 0xFF] == 0


@_jit(inline="always", cache=True)
def _pending_at(rk, wk, x0, x1, w0, w1):
    return ((x0 >= 0 and rk[x0 >> 8] == PENDING_PAGE) or (x1 >= 0 and rk[x1 >> 8] == PENDING_PAGE)
            or (w0 >= 0 and wk[w0 >> 8] == PENDING_PAGE) or (w1 >= 0 and wk[w1 >> 8] == PENDING_PAGE))


@_jit(inline="always", cache=True)
def _rd(mem, rk, regs, x):
    k = rk[x >> 8]
    if k == 0 or k == PENDING_PAGE:
        return np.int64(mem[x])
    return _sio_read(regs, x & 0xFF)


# The servo I/O block's registers (chips/servo_io.py: its `read` and `write`
# for the offsets `native_offsets` allows, on its `regs` array, laid out in
# emulator/native.py).
_SLOT, _DOORBELL = shared.SLOT, shared.DOORBELL_LATCH
_ENC_LO, _ENC_HI, _DAC_LO, _DAC_HI = shared.ENC_LO, shared.ENC_HI, shared.DAC_LO, shared.DAC_HI
_SWITCHES, _AMP = shared.SWITCHES, shared.AMP
_R_COUNT, _R_LATCH, _R_DAC_LOW, _R_DAC = shared.ROW_COUNT, shared.ROW_LATCH, shared.ROW_DAC_LOW, shared.ROW_DAC
_R_SWITCHES, _R_AMP, _R_DOORBELL, _AMP_BITS = shared.ROW_SWITCHES, shared.ROW_AMP, shared.ROW_DOORBELL, shared.AMP_BITS


@_jit(inline="always", cache=True)
def _sio_read(regs, off):
    if off == _DOORBELL:
        return regs[_R_DOORBELL, 0]
    axis = off // _SLOT
    reg = off % _SLOT
    if reg == _ENC_LO:
        regs[_R_LATCH, axis] = regs[_R_COUNT, axis]
        return regs[_R_LATCH, axis] & 0xFF
    if reg == _ENC_HI:
        return regs[_R_LATCH, axis] >> 8
    if reg == _SWITCHES:
        return regs[_R_SWITCHES, axis]
    return regs[_R_AMP, axis]


@_jit(inline="always", cache=True)
def _sio_write(regs, off, v):
    axis = off // _SLOT
    reg = off % _SLOT
    if reg == _DAC_LO:
        regs[_R_DAC_LOW, axis] = v
    elif reg == _DAC_HI:
        regs[_R_DAC, axis] = (v & 0x0F) << 8 | regs[_R_DAC_LOW, axis]       # (servo_io.dac_code)
    elif reg == _AMP:
        regs[_R_AMP, axis] = v & _AMP_BITS
    else:
        regs[_R_COUNT, axis] = 0          # CLEAR


@_jit(inline="always", cache=True)
def _wr(mem, wk, regs, st, x, v):
    """A store the pre-check allowed; True if it changed the bytes of the
    block being run (which then ends after this instruction)."""
    k = wk[x >> 8]
    if k != 0 and k != 2 and k != PENDING_PAGE:
        _sio_write(regs, x & 0xFF, v)
        return False
    hit = ((x - st[BLO]) & 0xFFFF) < st[BLEN] and mem[x] != v
    mem[x] = v
    return hit


@_jit(inline="always", cache=True)
def _pair(r, sp, i):
    """Register pair i (BC DE HL SP) of the register file r (indexed by the
    8085's register codes: B C D E H L - A)."""
    if i == 3:
        return sp
    return r[2 * i] << 8 | r[2 * i + 1]
