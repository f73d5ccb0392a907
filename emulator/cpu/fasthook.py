"""The 8086's block hook in native code: the common block without Python.

Unicorn calls a block hook at the start of every translated block; in
Python that costs ~1.7 us, in a numba `cfunc` reached through Unicorn's C
API a few nanoseconds.  The native hook does, for a *plain* block, what
I8086._on_block does (the same rule, one table): settle the branch the
previous block ended with (taken if this block is not its fall-through),
stop at the horizon, charge the block's static clocks and instructions,
and note where it ended.  A plain block is decoded once by Python
(`_decode_block`) and entered in the table: code in the EPROM, no REP but
one alone (an iteration: the set-up once, then per CX), no 8086 form carried out by the
emulator, no OUT inside it, not ending in STI or a segment load.  For any
other block -- and whenever the Python side must see every block (an
interrupt raised, a REP set-up, a debugger's stop, stepping) -- the native
hook calls the Python hook, which runs as it always has; the state both
share (clocks, instructions, the pending branch) lives in one int64 array,
copied to and from the Python attributes where Python takes over
(I8086._sync_in / _sync_out).

The Python hook is the reference: SCARA86_REFERENCE=1 (or no numba) runs
every block through it -- and the 8085 through its Python core instead of
its native loop (i8085_native.py) -- and the tests hold both paths to the
same run.
"""
from __future__ import annotations

import ctypes
import weakref

import numpy as np

from ..native import enabled, path, pointer_to  # noqa: F401  (the native paths' switch: emulator/native.py)
from . import timing8086 as T

try:
    import numba
    from numba import carray, types
except ImportError:          # pragma: no cover - numba is a dependency; the reference path stands alone
    numba = None

# The shared array: the state (slot 0: where uc_reg_read writes), then an
# open-addressed table of block addresses, then per-block fields, then the
# blocks' operand-dependent terms.
SCRATCH, CYC, BUSY, INSNS, HOR, HORF, PFALL, PEXTRA, CUR, BSTART, PY, LASTPY, STOPREQ, NTERMS, REPACT, HELD = range(16)
VREG = 16                     # the registers read for this block's terms (8 slots)
# A REP ending a longer block: its first iteration is charged at the next
# block's start (I8086._resolve_pending's "rep-first"): the REP's address
# (-1: none pending), CX where known (-1: not known, decided by CX then),
# its per-iteration clocks and word flags (as RFLAGS); its set-up was the
# block's.
PREP, PREPCX, PRPER, PRFLAGS = range(24, 28)
SHADOW = 29                   # the hold-off the last native block left (BSHADOW's codes)
# The multiplies run in the block under way (loop_hook, I8086._on_loop): the
# clocks they added beyond their estimates, the last one's address and its
# share (a cut before an instruction takes back what it had not run).
LOOPSUM, LOOPAT, LOOPD = 32, 33, 34
HEAD = 40
CAP = 1 << 15                 # table slots (a power of two)
NB = 1 << 14                  # blocks the native side can hold (more are Python's)
NT = 1 << 16                  # operand-dependent terms, all blocks together
KEYS = HEAD
VALS = KEYS + CAP
STATIC = VALS + CAP
COUNT = STATIC + NB
SIZE = COUNT + NB
BRFALL = SIZE + NB
BREXTRA = BRFALL + NB
TSTART = BREXTRA + NB         # a block's first term, and how many
TCOUNT = TSTART + NB
NEED = TCOUNT + NB            # the registers its terms read (a mask over REGS)
RFLAGS = NEED + NB            # a REP string instruction alone: 1, +2 word from SI, +4 word to DI
RSTATIC = RFLAGS + NB         # ... its set-up (timing8086.REP_SETUP and prefixes) and per-iteration clocks
RPER = RSTATIC + NB
RFIRST = RPER + NB            # a REP ending the block: CX at it (-2: CX at the block's start), else -3
RADDR = RFIRST + NB           # ... and its address
BSHADOW = RADDR + NB          # the hold-off after the block: 0 none, 1 STI's, 2 a segment load's
TMASK = BSHADOW + NB          # a term: the registers summed (mask), a constant, a weight, a kind
TCONST = TMASK + NT
TWEIGHT = TCONST + NT
TKIND = TWEIGHT + NT
# The multiply sites (loop_hook): address, packed operands (LCODE: kind bits
# 0-3, MD_* flags, the source register in bits 5-7), the estimate charged.
NL = 1 << 10                  # sites (a power of two; more are Python's)
LKEYS = TKIND + NT
LCODE = LKEYS + NL
LEST = LCODE + NL
# Each block's instructions, for the clock at an access inside it (the
# dual-port RAM's native write: I8086.now_cycles' rule): where its list
# starts and how long it is, its lone IN/OUT's offset (-1: none), then the
# lists (linear address, clock offset in the block).
NI = 1 << 17
ISTART = LEST + NL
ICOUNT = ISTART + NB
BIOOFF = ICOUNT + NB
IADDR = BIOOFF + NB
IOFF = IADDR + NI
LENGTH = IOFF + NI
NINS = 30                     # (state slot: instructions listed so far)

# The operand-dependent costs (timing8086.clocks), as terms over the
# registers at the block's start: PARITY adds `weight` when (constant + the
# masked registers' sum) is odd (a word transfer at an odd address: EA, SP,
# DX, SI, DI); COUNT adds `weight` x the low byte of (constant + CX) (a
# shift or rotate by CL).
REGS = ("ax", "cx", "dx", "bx", "sp", "bp", "si", "di")
PARITY, COUNT_CL = 0, 1
# A multiply site's packed operands (LCODE): kind (bits 0-3), these flags,
# the source register (bits 5-7).
MD_WORD, MD_HIGH, MD_REP = 1 << 4, 1 << 8, 1 << 9

_PY_BLOCK = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint32)
_CPUS = weakref.WeakValueDictionary()     # Unicorn handle -> the I8086 whose Python hook it calls


def _to_python(uch, address, size):
    cpu = _CPUS.get(uch)
    if cpu is not None:
        cpu._native_to_python(address, size)


_TRAMPOLINE = _PY_BLOCK(_to_python)
_hook = None

# IN beside the native hook: a port whose read is *quiet* (no side effect;
# the value changes only at the device's events or by accesses to it, as
# the console's status register) keeps the value Python last read for it
# until the generation moves on -- at every emu_start (events fire between
# runs) and at every Python hook that may touch a device (OUT, interrupt
# acknowledge, the Python block hook).  The ports array: [generation,
# value per port, generation the value belongs to per port].
PGEN_NOW, PVAL, PGEN = 0, 1, 1 + 256
PORTS_LEN = PGEN + 256
_PY_IN = ctypes.CFUNCTYPE(ctypes.c_uint32, ctypes.c_void_p, ctypes.c_uint32, ctypes.c_int)


def _in_to_python(uch, port, size):
    cpu = _CPUS.get(uch)
    return cpu._in_from_native(port, size) if cpu is not None else 0xFFFF


_IN_TRAMPOLINE = _PY_IN(_in_to_python)
_in_hook = None





def terms(t, known: dict) -> list:
    """timing8086.clocks(t, regs) - t.static as [(mask, constant, weight, kind)],
    `known`: registers the block set to constants before `t`."""
    out = []

    def parity(regs, const, weight):
        mask = 0
        for r in regs:
            if r in known:
                const += known[r]
            else:
                mask |= 1 << REGS.index(r)
        out.append((mask, const, weight, PARITY))
    stack = 0 if t.stack_taken else t.stack_xfers     # (INTO's: taken is not known here)
    if t.word:
        if t.ea_xfers and t.ea_regs:
            parity(t.ea_regs, t.ea_disp, 4 * t.ea_xfers)
        if stack:
            parity(("sp",), 0, 4 * stack)
        if t.port_dx:
            parity(("dx",), 0, 4)
        if t.port_imm is not None:
            parity((), t.port_imm, 4)
    elif stack:
        parity(("sp",), 0, 4 * stack)
    if t.per_bit:
        if "cx" in known:
            out.append((0, known["cx"], t.per_bit, COUNT_CL))
        else:
            out.append((1 << REGS.index("cx"), 0, t.per_bit, COUNT_CL))
    if t.string and t.word and not t.rep:
        which = t.string[1]
        if "s" in which:
            parity(("si",), 0, 4)
        if "d" in which:
            parity(("di",), 0, 4)
    return out


def loop_at_run(t) -> bool:
    """A multiply charged its loop as it runs, from the registers then (a
    code hook on it: loop_hook, or I8086._on_loop): MUL/IMUL with a register
    operand, AAM.  A DIV/IDIV is sem8086's and charged there; AAD's loop is
    its immediate's (static); a memory operand keeps the estimate."""
    return (t.muldiv is not None and t.muldiv[0] not in (T.DIV, T.IDIV, T.AAD)
            and (t.muldiv[2] is not None or t.muldiv[5] is not None))


def loop_code(t) -> int:
    """A multiply site's packed operands (LCODE) -- for AAM the immediate
    rides in bits 16-23."""
    kind, bits, src, high, rep, imm = t.muldiv
    code = kind | (MD_WORD if bits == 16 else 0) | (MD_HIGH if high else 0) | (MD_REP if rep else 0)
    if imm is not None:
        return code | (imm & 0xFF) << 16
    return code | REGS.index(src) << 5


if numba is not None:
    # The C functions the compiled hooks call, by name (native.external: so
    # that the hooks are cached, not compiled in every process): Unicorn's
    # register read (it writes the register into the shared array's SCRATCH
    # slot) and stop, and the trampolines back into Python.
    from unicorn import x86_const as _U
    from unicorn.unicorn_py3.unicorn import uclib as _uclib

    from ..native import external as _external

    REGID = np.array([getattr(_U, f"UC_X86_REG_{r.upper()}") for r in REGS], dtype=np.int32)
    reg_read = _external("scara86_uc_reg_read", types.int32(types.voidptr, types.int32, types.CPointer(types.int64)),
                         _uclib.uc_reg_read)
    emu_stop = _external("scara86_uc_emu_stop", types.int32(types.voidptr), _uclib.uc_emu_stop)
    block_to_python = _external("scara86_block_to_python", types.void(types.voidptr, types.uint64, types.uint32),
                                _TRAMPOLINE)
    in_to_python = _external("scara86_in_to_python", types.uint32(types.voidptr, types.uint32, types.int32),
                             _IN_TRAMPOLINE)


if numba is not None:
    @numba.njit(inline="always")
    def _slot(a, address):
        """The block at `address` in the table's open addressing: its slot,
        or -1 (not a plain block: Python's)."""
        h = (address * 2654435761) & (CAP - 1)
        while True:
            k = a[KEYS + h]
            if k == address:
                return a[VALS + h]
            if k == -1:
                return -1
            h = (h + 1) & (CAP - 1)

    @numba.njit(inline="always")
    def _terms(a, t0, n):
        """The clocks of a block's n operand-dependent terms from t0, with
        the registers they read in a[VREG:] (fasthook.terms)."""
        c = 0
        for k in range(t0, t0 + n):
            v = a[TCONST + k]
            m = a[TMASK + k]
            for r in range(8):
                if m >> r & 1:
                    v += a[VREG + r]
            if a[TKIND + k] == PARITY:
                if v & 1:
                    c += a[TWEIGHT + k]
            else:
                c += a[TWEIGHT + k] * (v & 0xFF)
        return c


if numba is not None:
    @numba.njit(inline="always", cache=True)
    def odd_words(uch, user, a, rf):
        """A REP iteration's odd-address word penalties: +4 from SI, +4 to DI
        (rf: RFLAGS' bits 1 and 2), the registers as they stand."""
        odd = 0
        if rf & 2:
            a[SCRATCH] = 0
            reg_read(uch, REGID[6], user)
            if a[SCRATCH] & 1:
                odd += 4
        if rf & 4:
            a[SCRATCH] = 0
            reg_read(uch, REGID[7], user)
            if a[SCRATCH] & 1:
                odd += 4
        return odd


def _compile():
    @numba.cfunc(types.void(types.voidptr, types.uint64, types.uint32, types.CPointer(types.int64)),
                 nopython=True, cache=True)
    def hook(uch, address, size, user):
        a = carray(user, (LENGTH,))
        if a[PY] != 0:
            block_to_python(uch, address, size)
            return
        i = _slot(a, address)
        if i < 0 or a[SIZE + i] != size:
            block_to_python(uch, address, size)
            return
        fall = a[PFALL]
        if fall >= 0:
            if address != fall:
                a[CYC] += a[PEXTRA]
                a[BUSY] += a[PEXTRA]
            a[PFALL] = -1
        pr = a[PREP]
        if pr >= 0:
            # The first iteration of the REP that ended the last block: it ran
            # if we are back at it, if CX was known non-zero, or else if CX
            # is not 0 now (a REPE/REPNE stopped early by ZF); charged with
            # SI/DI as they stand now (I8086._resolve_pending).
            a[PREP] = -1
            a[SCRATCH] = 0
            reg_read(uch, REGID[1], user)
            cx = a[SCRATCH] & 0xFFFF
            cxk = a[PREPCX]
            did = address == pr or (cxk > 0 if cxk >= 0 else cx != 0)
            if did:
                extra = T.REP_END + a[PRPER] + odd_words(uch, user, a, a[PRFLAGS])
                a[CYC] += extra
                a[BUSY] += extra
        if a[CYC] >= a[HOR]:
            a[STOPREQ] = 1
            emu_stop(uch)
            return
        c = a[STATIC + i]
        rf = a[RFLAGS + i]
        if rf & 1:
            # One iteration of a REP string instruction (Unicorn runs one a
            # block): its set-up once, then each iteration while CX is not 0
            # (I8086._rep_block's rule).
            first = a[REPACT] != address
            if first:
                c += a[RSTATIC + i]
            a[REPACT] = address
            a[SCRATCH] = 0
            reg_read(uch, REGID[1], user)
            if a[SCRATCH] & 0xFFFF:
                c += a[RPER + i] + odd_words(uch, user, a, rf) + (T.REP_END if first else 0)
        else:
            a[REPACT] = -1
        n = a[TCOUNT + i]
        if n:
            need = a[NEED + i]
            for r in range(8):
                if need >> r & 1:
                    a[SCRATCH] = 0
                    reg_read(uch, REGID[r], user)
                    a[VREG + r] = a[SCRATCH] & 0xFFFF
            c += _terms(a, a[TSTART + i], n)
        if a[COUNT + i] > 1 and a[CYC] + c > a[HORF]:
            # It would run past the horizon: held, the CPU stops before it
            # (I8086._on_block's rule; run_until sees HELD).
            a[HELD] = 1
            a[STOPREQ] = 1
            emu_stop(uch)
            return
        first = a[RFIRST + i]
        if first != -3:
            # A REP ends this block: its first iteration waits for the next block.
            if first == -2:
                a[SCRATCH] = 0
                reg_read(uch, REGID[1], user)
                first = a[SCRATCH] & 0xFFFF
            a[PREP] = a[RADDR + i]
            a[PREPCX] = first
            a[PRPER] = a[RPER + i]
            a[PRFLAGS] = a[RFLAGS + i]
            a[REPACT] = a[RADDR + i]
        a[BSTART] = a[CYC]
        a[LOOPSUM] = 0
        a[LOOPAT] = -1
        a[CUR] = i
        a[CYC] += c
        a[BUSY] += c
        a[INSNS] += a[COUNT + i]
        a[PFALL] = a[BRFALL + i]
        a[PEXTRA] = a[BREXTRA + i]
        a[SHADOW] = a[BSHADOW + i]
        a[LASTPY] = 0
    return hook


def native_hook():
    """The compiled hook (once per process)."""
    global _hook
    if _hook is None:
        _hook = _compile()
    return _hook


def _compile_loop():
    @numba.cfunc(types.void(types.voidptr, types.uint64, types.uint32, types.CPointer(types.int64)),
                 nopython=True, cache=True)
    def hook(uch, address, size, user):
        a = carray(user, (LENGTH,))
        h = (address * 2654435761) & (NL - 1)
        while a[LKEYS + h] != address:
            if a[LKEYS + h] == -1:
                return
            h = (h + 1) & (NL - 1)
        code = a[LCODE + h]
        a[SCRATCH] = 0
        reg_read(uch, REGID[0], user)
        ax = a[SCRATCH] & 0xFFFF
        if code & 15 == T.AAM:
            src = (code >> 16) & 0xFF
        else:
            a[SCRATCH] = 0
            reg_read(uch, REGID[(code >> 5) & 7], user)
            src = a[SCRATCH] & 0xFFFF
            if code & MD_HIGH:
                src >>= 8
        if code & MD_WORD:
            clk, _ = T.muldiv_clocks(code & 15, 16, 0, ax, src, (code & MD_REP) != 0)
        else:
            clk, _ = T.muldiv_clocks(code & 15, 8, ax >> 8, ax & 0xFF, src, (code & MD_REP) != 0)
        d = clk - a[LEST + h]
        a[CYC] += d
        a[BUSY] += d
        a[LOOPSUM] += d
        a[LOOPAT] = address
        a[LOOPD] = d
    return hook


_loop_hook = None


def loop_hook():
    """The compiled multiply hook (once per process)."""
    global _loop_hook
    if _loop_hook is None:
        _loop_hook = _compile_loop()
    return _loop_hook


def _compile_in():
    @numba.cfunc(types.uint32(types.voidptr, types.uint32, types.int32, types.CPointer(types.int64)),
                 nopython=True, cache=True)
    def hook(uch, port, size, user):
        p = carray(user, (PORTS_LEN,))
        if size == 1 and port < 256 and p[PGEN + port] == p[PGEN_NOW]:
            return p[PVAL + port]
        return in_to_python(uch, port, size)
    return hook


def native_in_hook():
    """The compiled IN hook (once per process)."""
    global _in_hook
    if _in_hook is None:
        _in_hook = _compile_in()
    return _in_hook


def rep_word_flags(t) -> int:
    """RFLAGS' bits for a REP string instruction's timing `t`: 2 a word from
    SI, 4 a word to DI (each +4 clocks at an odd address)."""
    which = t.string[1]
    return (2 if t.word and "s" in which else 0) | (4 if t.word and "d" in which else 0)


class Table:
    """One CPU's shared array and its plain blocks."""

    def __init__(self):
        self.a = np.zeros(LENGTH, dtype=np.int64)
        self.a[KEYS:KEYS + CAP] = -1
        self.a[PFALL] = -1
        self.a[CUR] = -1
        self.a[LASTPY] = 1
        self.a[REPACT] = -1
        self.a[PREP] = -1
        self.a[LKEYS:LKEYS + NL] = -1
        self.a[LOOPAT] = -1
        self.nloops = 0
        self.blocks = []          # index -> the _Block
        self.rep_timing = {}      # a REP's address -> its timing (for a rep-first handed to Python)
        self.ports = np.zeros(PORTS_LEN, dtype=np.int64)
        self.ports[PGEN_NOW] = 1

    def forget(self, lo: int, hi: int) -> None:
        """The blocks overlapping linear lo..hi-1 no longer native (their
        bytes changed): their keys become tombstones (-2), which a look-up
        passes over, so the hook hands them to Python to decode again."""
        a = self.a
        for h in range(CAP):
            addr = int(a[KEYS + h])
            if addr >= 0 and addr < hi and addr + int(a[SIZE + int(a[VALS + h])]) > lo:
                a[KEYS + h] = -2

    def add(self, addr: int, blk, branch, shadow: int = 0) -> None:
        """Enter a plain block (its Unicorn address, its _Block, the hold-off
        it leaves: BSHADOW's code)."""
        a = self.a
        h = (addr * 2654435761) & (CAP - 1)
        while a[KEYS + h] not in (-1, addr):      # (past tombstones too: forget's -2)
            h = (h + 1) & (CAP - 1)
        if a[KEYS + h] == addr:
            i = int(a[VALS + h])
            self.blocks[i] = blk
        else:
            if len(self.blocks) >= NB or len(self.blocks) * 2 >= CAP:
                return                            # (full: the rest stay Python's)
            i = len(self.blocks)
            self.blocks.append(blk)
            a[VALS + h] = i
            a[KEYS + h] = addr
        ts = [term for _, t, known in blk.dyn for term in terms(t, known)]
        if ts and (a[NTERMS] + len(ts) > NT):
            return                                # (no room for its terms: Python's)
        a[STATIC + i] = blk.static
        a[COUNT + i] = blk.count
        a[SIZE + i] = blk.size
        a[BRFALL + i], a[BREXTRA + i] = branch if branch is not None else (-1, 0)
        a[TSTART + i], a[TCOUNT + i] = a[NTERMS], len(ts)
        a[RFLAGS + i] = a[RSTATIC + i] = a[RPER + i] = 0
        a[RFIRST + i], a[RADDR + i] = -3, -1
        a[BSHADOW + i] = shadow
        a[BIOOFF + i] = -1 if blk.io_offset is None else blk.io_offset
        a[ISTART + i], a[ICOUNT + i] = a[NINS], 0
        if a[NINS] + len(blk.addrs) <= NI:
            for k, lin in enumerate(blk.addrs):
                a[IADDR + a[NINS] + k], a[IOFF + a[NINS] + k] = lin, blk.offsets[lin]
            a[ICOUNT + i] = len(blk.addrs)
            a[NINS] += len(blk.addrs)
        if blk.rep is not None:
            rep_addr, t = blk.rep
            flags = rep_word_flags(t)
            a[RSTATIC + i], a[RPER + i] = t.static, t.string[0]
            if blk.rep_at_start:                  # a REP alone in its block: one iteration a block
                a[RFLAGS + i] = 1 | flags
            else:                                 # a REP ending the block (blk.rep_first)
                cx_known = blk.rep_first[0]
                a[RFIRST + i] = -2 if cx_known == "start" else (-1 if cx_known is None else cx_known)
                a[RADDR + i] = rep_addr
                a[RFLAGS + i] = flags             # (bit 0 clear: no iteration in this block)
                self.rep_timing[rep_addr] = t
        need = 0
        for mask, const, weight, kind in ts:
            k = a[NTERMS]
            a[TMASK + k], a[TCONST + k], a[TWEIGHT + k], a[TKIND + k] = mask, const, weight, kind
            a[NTERMS] += 1
            need |= mask
        a[NEED + i] = need

    def add_loop(self, uc, lin: int, t) -> bool:
        """A multiply site charged by the native loop hook (False: the table
        is full, Python's hook takes it)."""
        if self.nloops * 2 >= NL:
            return False
        a = self.a
        h = (lin * 2654435761) & (NL - 1)
        while a[LKEYS + h] != -1:
            h = (h + 1) & (NL - 1)
        a[LKEYS + h], a[LCODE + h], a[LEST + h] = lin, loop_code(t), t.muldiv_est
        self.nloops += 1
        from unicorn import UC_HOOK_CODE
        from unicorn.unicorn_py3.unicorn import uclib
        handle = ctypes.c_size_t()
        err = uclib.uc_hook_add(uc._uch, ctypes.byref(handle), UC_HOOK_CODE,
                                ctypes.c_void_p(loop_hook().address), ctypes.c_void_p(a.ctypes.data),
                                ctypes.c_uint64(lin), ctypes.c_uint64(lin))
        if err:
            raise RuntimeError(f"uc_hook_add of the native multiply hook failed ({err})")
        return True

    def register(self, uc, cpu) -> None:
        loop_hook()                  # (compiled now, with the block hook: not in the first run's time)
        from unicorn import UC_HOOK_BLOCK
        from unicorn.unicorn_py3.unicorn import uclib
        handle = ctypes.c_size_t()
        err = uclib.uc_hook_add(uc._uch, ctypes.byref(handle), UC_HOOK_BLOCK,
                                ctypes.c_void_p(native_hook().address), ctypes.c_void_p(self.a.ctypes.data),
                                ctypes.c_uint64(1), ctypes.c_uint64(0))
        if err:
            raise RuntimeError(f"uc_hook_add of the native block hook failed ({err})")
        from unicorn import UC_HOOK_INSN
        from unicorn.x86_const import UC_X86_INS_IN
        err = uclib.uc_hook_add(uc._uch, ctypes.byref(handle), UC_HOOK_INSN,
                                ctypes.c_void_p(native_in_hook().address), ctypes.c_void_p(self.ports.ctypes.data),
                                ctypes.c_uint64(1), ctypes.c_uint64(0), ctypes.c_int(UC_X86_INS_IN))
        if err:
            raise RuntimeError(f"uc_hook_add of the native IN hook failed ({err})")
        _CPUS[ctypes.cast(uc._uch, ctypes.c_void_p).value] = cpu
