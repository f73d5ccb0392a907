"""The 8086 main CPU: Unicorn executes, this module keeps 8086 time.

Unicorn's x86 core in 16-bit mode behaves like a 386 in real mode, so the
8086-specific parts live here:
- clocks: a block hook charges every translated block its data-sheet clocks
  (`timing8086`), resolving taken branches and REP iterations when the next
  block starts, and odd-address word penalties from the registers at the
  block's start (an address register written earlier in the same block is
  assumed even; see docs/timing.md);
- interrupts: INTR (and NMI) are taken at the first instruction boundary at
  or after they rise, not after STI or a segment-register load (see
  "Interrupts at the instruction boundary" below); the acknowledge pushes
  FLAGS, CS, IP and loads the vector from the table in RAM, as the 8086
  does.  Software INT n (and INTO, INT 3, divide error, the single-step
  trap) are vectored the same way from Unicorn's interrupt hook;
- HLT: Unicorn returns; the CPU then waits for INTR without spinning;
- the instruction boundary: Unicorn runs whole translated blocks, so a block
  that would run past the clock's horizon (the next event, which may raise
  INTR) waits until the events up to there have fired ("held": the CPU
  stops before it, a little behind the clock).  With INTR or NMI raised,
  `_interrupt_point` follows IF, STI and segment loads through the block to
  the boundary where it is taken, and a code hook on that instruction stops
  Unicorn there (`_cut` takes back the rest of the block's clocks).  An OUT
  that raises INTR itself is followed by a code hook that ends the block;
- memory: the board's regions are mapped onto host buffers, the EPROM is
  read-only (a write is reported and dropped), 1 MB wraps like an 8086's 20
  address lines, and an access where nothing is mapped is reported.
"""
from __future__ import annotations

import ctypes

import capstone
import numpy as np
from capstone import x86_const as X
from unicorn import (UC_ARCH_X86, UC_HOOK_BLOCK, UC_HOOK_CODE, UC_HOOK_INSN, UC_HOOK_INTR,
                     UC_HOOK_MEM_UNMAPPED, UC_HOOK_MEM_WRITE_PROT, UC_MEM_FETCH_UNMAPPED,
                     UC_MEM_READ_UNMAPPED, UC_MEM_WRITE_UNMAPPED, UC_MODE_16,
                     UC_PROT_ALL, UC_PROT_EXEC, UC_PROT_READ, Uc, UcError)
from unicorn import x86_const as U

from ..wiring import Lines
from . import biu8086, eu8086, fasthook, isa8086, sem8086, timing8086
from .fasthook import (BSTART, BUSY, CUR, CYC, HEAD, HELD, HOR, HORF, INSNS, LASTPY, LOOPAT, LOOPD, LOOPSUM,
                       PEXTRA, PFALL, PGEN, PGEN_NOW, PREP, PREPCX, PRFLAGS, PRPER, PVAL, PY, REPACT, SHADOW, STOPREQ,
                       VREG)

try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None

# Interrupt response via INTR: 61 clocks (two INTA cycles, three pushes,
# two vector reads).  Source: iAPX 86/88 User's Manual, interrupt timing.
INTR_CLOCKS = 61
# NMI and the single-step trap: 50 clocks (no INTA cycles).  Source: The
# 8086 Family User's Manual (Intel 9800722-03, 1979), instruction timing,
# "INT: NMI / single step".
NMI_CLOCKS = TRAP_CLOCKS = 50
FLAG_IF, FLAG_TF = 0x0200, 0x0100

# Per-instruction marks kept for the interrupt boundary (_Block.marks):
# STI sets IF and holds INTR off for one more instruction; CLI clears IF; a
# load of a segment register (MOV sreg / POP sreg) holds off every
# interrupt for one instruction; OUT can raise INTR (an unmasked request at
# the 8259A).  Source: 8086 data sheet (Intel 231455), "Interrupts".
MARK_STI, MARK_CLI, MARK_SEG, MARK_OUT = "S", "C", "G", "O"
_SHADOW_CODES = {MARK_STI: 1, MARK_SEG: 2}      # the native hook's codes for a block's hold-off (fasthook.BSHADOW)
_SHADOWS = ("", MARK_STI, MARK_SEG)


def _mark(raw: bytes) -> str:
    op = raw[0]
    while op in (0x26, 0x2E, 0x36, 0x3E, 0xF0, 0xF2, 0xF3) and len(raw) > 1:
        raw = raw[1:]
        op = raw[0]
    if op == 0xFB:
        return MARK_STI
    if op == 0xFA:
        return MARK_CLI
    if op in (0x07, 0x0F, 0x17, 0x1F, 0x8E):
        return MARK_SEG
    if op in (0xE6, 0xE7, 0xEE, 0xEF):
        return MARK_OUT
    return "."

_REGS = {"ax": U.UC_X86_REG_AX, "bx": U.UC_X86_REG_BX, "cx": U.UC_X86_REG_CX,
         "dx": U.UC_X86_REG_DX, "sp": U.UC_X86_REG_SP, "bp": U.UC_X86_REG_BP,
         "si": U.UC_X86_REG_SI, "di": U.UC_X86_REG_DI}

# Capstone register name -> the 16-bit register it is part of.
_FAMILY = {}
for _fam, _names in (("ax", "al ah ax eax"), ("bx", "bl bh bx ebx"), ("cx", "cl ch cx ecx"),
                     ("dx", "dl dh dx edx"), ("sp", "sp esp"), ("bp", "bp ebp"),
                     ("si", "si esi"), ("di", "di edi")):
    for _n in _names.split():
        _FAMILY[_n] = _fam


TCG_BUFFER = 8 << 20           # bytes of Unicorn's translated code (see I8086.__init__)


class CPUHalt(Exception):
    """The CPU cannot go on (an instruction the 8086 does not have, ...)."""


class _Block:
    __slots__ = ("size", "count", "static", "dyn", "need", "branch", "rep", "rep_at_start",
                 "rep_first", "code", "offsets", "io_offset", "rehook", "first",
                 "addrs", "each", "marks")

    def __init__(self):
        self.dyn = []        # (index, timing, consts) evaluated with registers at block start
        self.addrs = []      # each instruction's address (as Unicorn runs it)
        self.each = []       # each instruction's static clocks
        self.marks = ""      # each instruction's MARK_* (or "."): the interrupt boundary's rules
        self.need = ()       # registers to read from Unicorn for `dyn`
        self.branch = None   # (fall-through address, taken extra) of the last instruction
        self.rep = None      # (address, timing) of a REP string instruction ending the block
        self.rep_at_start = False
        self.rep_first = None  # (timing, cx known at the REP or None, consts)
        self.offsets = {}      # linear address -> static clocks before that instruction
        self.io_offset = None  # the offset of the block's only IN/OUT, if it has one
        self.rehook = False    # a handler was just hooked: translate the block again
        self.first = None      # the sem8086 handler of the block's first instruction, run by the block hook


class _Insn:
    """An instruction of a block, as Capstone decodes its bytes (`_insn_info`:
    each distinct instruction decoded once per CPU), at its address."""
    __slots__ = ("address", "bytes", "size", "id", "written", "_cs")

    def __init__(self, address, raw, info, cs):
        self.address, self.bytes = address, raw
        self.id, self.size, self.written = info
        self._cs = cs

    def _text(self):
        ins = next(self._cs.disasm(self.bytes, self.address, 1), None)
        return (ins.mnemonic, ins.op_str) if ins is not None else (self.bytes.hex(), "")

    mnemonic = property(lambda self: self._text()[0])       # (for a fault's text: decoded where it stands)
    op_str = property(lambda self: self._text()[1])


class _Raw:
    """An instruction Capstone does not decode as the 8086 does (the block's
    special one, last): its address and 8086 bytes."""
    id = 0
    reg_name = None
    written = ()

    def __init__(self, address, raw, as386=None):
        self.address, self.bytes, self.size = address, raw, len(raw)
        # (how a 386 reads it, for the fault's text)
        self.mnemonic, self.op_str = (as386.mnemonic, as386.op_str) if as386 is not None else (raw.hex(), "")


def _never(port: int) -> bool:
    """(a bus without `quiet`: no port may be answered again unasked)"""
    return False


class I8086(Lines):
    PART = "8086"
    INPUTS = {"intr": "set_intr", "nmi": "set_nmi"}
    # False: interrupts at the first block boundary after they rise (the
    # model before the instruction boundary; benchmarks/interrupt_boundary.py
    # runs both to show what the exact one costs).
    exact_boundary = True
    # False: each instruction costs its timing-model clocks alone, as if the
    # next one were always queued (the data sheet's picture); True: blocks
    # run through the bus interface unit (`_queue_costs`).  The clock
    # accounting's tests use False to keep their sums the data sheet's.
    prefetch_queue = True
    # Decoded blocks are a cache; the memory map and its buffers are the
    # board's (emulator/snapshot.py saves the buffers through their owners).
    # The code hooks live in this Unicorn instance alone: a loaded machine
    # hooks its addresses again as it decodes its blocks.
    SNAPSHOT_SKIP = ("_blocks", "_insn_info", "regions", "buffers", "_keep", "_special", "_code_hooks", "_after_out",
                     "_loops", "_split_hook", "breakpoints", "break_pending", "on_break", "_resume_at", "_bp_tail",
                     "_native",
                     "_code_cb", "_py_error", "_small", "_small_native", "_on_mmio", "_dpram_peer")

    def __init__(self, clock, domain, regions, buffers, bus, name="i8086"):
        """`regions`: the board's memory map; `buffers`: region name ->
        bytearray that backs it (the EPROM included)."""
        self.name = name
        self.clock = clock
        self.tpc = domain.ticks
        self.bus = bus
        self.regions = regions
        self.buffers = buffers
        self.on_fault = None           # callback(kind, where, detail)
        self.intr_source = None        # what answers the INTA cycles: acknowledge() -> vector
        self.intr = False              # the INTR pin's level
        # Instruments (emulator/probe.py); None costs nothing on the hot path.
        self.on_ack = None             # callback(vector): INTR acknowledged, before the pushes
        self.on_mmio = None            # callback(direction, linear, size, value): a dual-port RAM access
        self._dpram_peer = None        # the servo board, for the order of the boards' accesses (dpram_peer)
        self.cycles = 0                # 8086 clocks since power-on (the CPU's own time)
        self.busy_cycles = 0           # of which spent executing
        self.instructions = 0
        self.halted = False
        self.paused = False            # pause(): held until resume()
        self.stopped = None            # CPUHalt reason, once the CPU cannot go on
        self._blocks = {}
        self._special = {}             # linear address -> sem8086 handler, hooked there alone
        self._code_hooks = {}          # linear address -> its Unicorn code hook (_on_code)
        self._after_out = set()        # addresses just after a mid-block OUT
        self._loops = {}               # multiply sites -> "native" or "python" (their hook: _on_loop)
        # The block under way's multiplies: their clocks beyond the estimates,
        # the last one's address and share (fasthook.LOOPSUM's).
        self._loop_sum, self._loop_at, self._loop_d = 0, None, 0
        self._split = None             # (address, index): stop the block before that instruction
        self._bp_tail = None           # a breakpoint's split: (address, count, last, clocks, branch) of the rest
        self._split_hook = None        # a code hook added for the split alone
        # The interrupt boundary: when INTR / NMI rose (master ticks), whether
        # the last instruction run holds interrupts off (STI, a segment load).
        self._intr_since = 0
        self.nmi = False               # an NMI's rising edge, latched until taken
        self._nmi_level = False
        self._nmi_since = 0
        self._shadow = ""              # "" or the MARK_* of the instruction just run
        self._in_io = False            # inside an OUT's bus cycle
        self._io_raised = False        # an OUT just raised INTR or NMI
        self._held = False             # run_until stopped before a block that crosses the horizon
        # A debugger (emulator/debugger.py): block-start addresses to stop
        # before, and a stop asked for by a watchpoint or an interrupt (taken
        # at the next block start).  `on_break(address)` is told.
        self.breakpoints = set()
        self.break_pending = None
        self.on_break = None
        self._resume_at = None         # the breakpoint just stopped at: not again on resuming
        self._blk_regs = {}
        self._stepping = None          # step(): the instruction's linear address
        self._pending = None           # branch or REP awaiting the next block's address
        self._rep_active = None
        self._void_pages = []
        # Code in the EPROM cannot change: its blocks are never re-checked.
        self._rom_base = min((r.base for r in regions if r.kind == "rom"), default=1 << 20)
        self._cs = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_16)
        self._cs.detail = True
        self._insn_info = {}           # instruction bytes -> (Capstone id, size, registers written) or None
        self._build()
        self.reset()

    # --- construction ---------------------------------------------------
    def _build(self) -> None:
        uc = self.uc = Uc(UC_ARCH_X86, UC_MODE_16)
        # Unicorn's translated code fills a buffer of 1 GB by default and
        # never reuses it: every block translated again (a split for an
        # interrupt, a hook added) takes new room, so a long run's memory
        # grows without end (~0.14 MB per emulated second in a motion
        # loop).  Bounded, the buffer is flushed whole when full and the
        # blocks are translated again as they are entered: the same blocks,
        # so the same run.
        uc.ctl_set_tcg_buffer_size(TCG_BUFFER)
        self._keep = []
        if _uclib is not None:
            handle, cell = uc._uch, ctypes.c_uint64()
            ref, read = ctypes.byref(cell), _uclib.uc_reg_read

            def fast(regid):
                # (16-bit registers only: Unicorn writes their two bytes, and
                # the cell's other six stay the zeros they started as)
                read(handle, regid, ref)
                return cell.value
            self._rd = fast
            wcell = ctypes.c_uint64()
            wref, write = ctypes.byref(wcell), _uclib.uc_reg_write

            def fast_write(regid, value):
                wcell.value = value
                write(handle, regid, wref)
            self._wr = fast_write
            # CS and IP in one call (the run's resumption, an access's time).
            ids = (ctypes.c_int * 2)(U.UC_X86_REG_CS, U.UC_X86_REG_IP)
            vals = (ctypes.c_uint64 * 2)()
            ptrs = (ctypes.c_void_p * 2)(ctypes.addressof(vals), ctypes.addressof(vals) + 8)
            batch = _uclib.uc_reg_read_batch

            def cs_ip():
                vals[0] = vals[1] = 0
                batch(handle, ids, ptrs, 2)
                return vals[0], vals[1] & 0xFFFF
            self._cs_ip = cs_ip
        else:
            self._rd, self._wr = uc.reg_read, uc.reg_write
            self._cs_ip = lambda: (uc.reg_read(U.UC_X86_REG_CS), uc.reg_read(U.UC_X86_REG_IP) & 0xFFFF)
        for r in self.regions:
            buf = self.buffers[r.name]
            if r.size % 0x1000:
                self._map_small(r, buf)
                continue
            if r.kind == "rom":
                # Unicorn-owned, read-only: a write is reported by the hook and
                # not applied (on host-pointer memory Unicorn would apply it).
                uc.mem_map(r.base, r.size, UC_PROT_READ | UC_PROT_EXEC)
                uc.mem_write(r.base, bytes(buf))
                continue
            cbuf = (ctypes.c_ubyte * r.size).from_buffer(buf)
            self._keep.append(cbuf)
            uc.mem_map_ptr(r.base, r.size, UC_PROT_ALL, ctypes.addressof(cbuf))
            if r.base == 0:
                # A20 wrap: FFFF:0010 and up is 00000 on an 8086's 20 address lines.
                uc.mem_map_ptr(0x100000, r.size, UC_PROT_ALL, ctypes.addressof(cbuf))
        self._native = fasthook.Table() if fasthook.enabled() else None
        if self._native is None:
            uc.hook_add(UC_HOOK_BLOCK, self._on_block)
            uc.hook_add(UC_HOOK_INTR, self._on_interrupt)
            uc.hook_add(UC_HOOK_INSN, self._on_in, None, 1, 0, U.UC_X86_INS_IN)
            uc.hook_add(UC_HOOK_INSN, self._on_out, None, 1, 0, U.UC_X86_INS_OUT)
        else:
            # The native hook does the plain blocks; every Python hook sees the
            # shared state copied in, and copies it back out.
            self._native.register(uc, self)          # (the block hook and the IN hook)
            uc.hook_add(UC_HOOK_INTR, self._synced(self._on_interrupt))
            uc.hook_add(UC_HOOK_INSN, self._synced(self._on_out), None, 1, 0, U.UC_X86_INS_OUT)
        self._py_error = None
        self._code_cb = self._on_code if self._native is None else self._synced(self._on_code)
        uc.hook_add(UC_HOOK_MEM_WRITE_PROT, self._on_rom_write)
        uc.hook_add(UC_HOOK_MEM_UNMAPPED, self._on_unmapped)

    def _map_small(self, r, buf) -> None:
        """A region smaller than Unicorn's 4 KB page (the 2 KB dual-port RAM):
        mapped as MMIO over its page, so the rest of the page stays unmapped
        and is reported like any other hole in the map."""
        page = r.base & ~0xFFF
        lo, hi = r.base - page, r.base - page + r.size

        def read(uc, off, size, _):
            if lo <= off and off + size <= hi:
                peer = self.dpram_peer
                if peer is not None:
                    value = int.from_bytes(peer.main_read(self.now_cycles() * self.tpc, off - lo, size), "little")
                else:
                    value = int.from_bytes(buf[off - lo: off - lo + size], "little")
                if self.on_mmio is not None:
                    self.on_mmio("r", page + off, size, value)
                return value
            self._mmio_hole(off, size, 0, False)
            return (1 << (8 * size)) - 1

        def write(uc, off, size, value, _):
            if lo <= off and off + size <= hi:
                if self.on_mmio is not None:
                    self.on_mmio("w", page + off, size, value)
                peer = self.dpram_peer
                if peer is not None:
                    peer.main_write(self.now_cycles() * self.tpc, off - lo, value.to_bytes(size, "little"))
                else:
                    buf[off - lo: off - lo + size] = value.to_bytes(size, "little")
            else:
                self._mmio_hole(off, size, value, True)

        self._keep.append((read, write))
        self._small = (page, r, buf, read, write)
        self._small_native = False
        if fasthook.enabled():
            self._map_small_native()
        else:
            self.uc.mmio_map(page, 0x1000, read, None, write, None)

    def _map_small_native(self) -> None:
        """The small region's page with the native callbacks (fasthook.native_mmio)."""
        from unicorn.unicorn_py3.unicorn import uclib
        page, r, buf, _, _ = self._small
        lo = r.base - page
        rd, wr = fasthook.native_mmio(lo, lo + r.size)
        cbuf = (ctypes.c_ubyte * r.size).from_buffer(buf)
        self._keep.append(cbuf)
        err = uclib.uc_mmio_map(self.uc._uch, ctypes.c_uint64(page), ctypes.c_size_t(0x1000),
                                ctypes.c_void_p(rd.address), ctypes.c_void_p(ctypes.addressof(cbuf)),
                                ctypes.c_void_p(wr.address), ctypes.c_void_p(ctypes.addressof(cbuf)))
        if err:
            raise RuntimeError(f"uc_mmio_map of the native dual-port RAM callbacks failed ({err})")
        self._small_native = True

    @property
    def on_mmio(self):
        return self._on_mmio

    @on_mmio.setter
    def on_mmio(self, callback) -> None:
        """callback(direction, linear, size, value) at every access of the
        small region (the probe's tap): its page goes back to the Python
        callbacks, which call it."""
        self._on_mmio = callback
        if callback is not None:
            self._python_mmio()

    @property
    def dpram_peer(self):
        return self._dpram_peer

    @dpram_peer.setter
    def dpram_peer(self, peer) -> None:
        """The other board of the dual-port RAM (emulator.servoboard.ServoBoard:
        `main_read` / `main_write` with the access's master tick, its
        `pending` list): every access of the small region goes to it --
        through the Python callbacks, or with the native hook the native
        ones that put a write on its list themselves (fasthook.peer_mmio)."""
        self._dpram_peer = peer
        if peer is None:
            return
        if self._native is None or self.on_mmio is not None:
            self._python_mmio()
            return
        from unicorn.unicorn_py3.unicorn import uclib
        page, r, _, _, _ = self._small
        lo = r.base - page
        from .i8085_native import P_HEAD
        rd, wr = fasthook.peer_mmio()
        pend = peer.pending
        ctx = np.array([self._native.a.ctypes.data, pend.ctypes.data, (len(pend) - P_HEAD) // 3,
                        lo, lo + r.size, self.tpc], dtype=np.int64)
        self._keep.append((ctx, pend))
        self.uc.mem_unmap(page, 0x1000)
        err = uclib.uc_mmio_map(self.uc._uch, ctypes.c_uint64(page), ctypes.c_size_t(0x1000),
                                ctypes.c_void_p(rd.address), ctypes.c_void_p(ctx.ctypes.data),
                                ctypes.c_void_p(wr.address), ctypes.c_void_p(ctx.ctypes.data))
        if err:
            raise RuntimeError(f"uc_mmio_map of the dual-port RAM's peer callbacks failed ({err})")
        self.uc.ctl_remove_cache(0, 0x110000)
        self._small_native = True

    def _python_mmio(self) -> None:
        if getattr(self, "_small_native", False):
            page, _, _, read, write = self._small
            self.uc.mem_unmap(page, 0x1000)
            self.uc.mmio_map(page, 0x1000, read, None, write, None)
            self.uc.ctl_remove_cache(0, 0x110000)
            self._small_native = False

    def _mmio_hole(self, offset: int, size: int, value: int, write: bool) -> None:
        """An access of the small region's page outside the region (from the
        Python callbacks or the native ones): reported as a hole of the map."""
        page = self._small[0]
        what = f"write of {size} byte(s)" if write else f"read of {size} byte(s)"
        self._fault_at("unmapped-memory", page + offset, f"{what}; nothing is mapped here")

    def _fault_at(self, kind, where, detail) -> None:
        if self.on_fault:
            self.on_fault(kind, where, detail)

    def reset(self) -> None:
        """RESET: CS = FFFFh, IP = 0, flags clear, the other segments 0."""
        uc = self.uc
        for r in _REGS.values():
            uc.reg_write(r, 0)
        for r in (U.UC_X86_REG_DS, U.UC_X86_REG_ES, U.UC_X86_REG_SS):
            uc.reg_write(r, 0)
        uc.reg_write(U.UC_X86_REG_CS, 0xFFFF)
        uc.reg_write(U.UC_X86_REG_EIP, 0)
        uc.reg_write(U.UC_X86_REG_FLAGS, sem8086.FLAGS_ONES)      # (bits 12-15 read 1 on an 8086)
        self.halted = False
        self._pending = None
        self._rep_active = None
        self._running = False
        self._blk = None

    # --- snapshots (emulator/snapshot.py) -------------------------------
    # The registers a snapshot holds, by name, with their widths (real mode:
    # a segment's base is its selector x 16, made again as it is written).
    SNAPSHOT_REGS = {"eax": 32, "ebx": 32, "ecx": 32, "edx": 32, "esi": 32, "edi": 32, "ebp": 32, "esp": 32,
                     "eip": 32, "eflags": 32, "cs": 16, "ds": 16, "es": 16, "ss": 16, "fs": 16, "gs": 16}

    def snapshot_extra(self) -> dict:
        return {r: self.uc.reg_read(getattr(U, f"UC_X86_REG_{r.upper()}")) for r in self.SNAPSHOT_REGS}

    def snapshot_check(self, regs) -> None:
        if not isinstance(regs, dict) or sorted(regs) != sorted(self.SNAPSHOT_REGS):
            raise ValueError(f"the 8086's registers are not {', '.join(self.SNAPSHOT_REGS)}")
        for r, bits in self.SNAPSHOT_REGS.items():
            if type(regs[r]) is not int or not 0 <= regs[r] < 1 << bits:
                raise ValueError(f"the 8086's {r} is {regs[r]!r}, not a {bits}-bit value")

    def restore_extra(self, regs: dict) -> None:
        for r in ("cs", "ds", "es", "ss", "fs", "gs"):            # (the segments first, then EIP)
            self.uc.reg_write(getattr(U, f"UC_X86_REG_{r.upper()}"), regs[r])
        for r, v in regs.items():
            if self.SNAPSHOT_REGS[r] == 32:
                self.uc.reg_write(getattr(U, f"UC_X86_REG_{r.upper()}"), v)

    # --- the native block hook's shared state (emulator/cpu/fasthook.py) ----
    def _sync_in(self) -> None:
        """The shared array into the Python attributes (Python takes over)."""
        a = self._native.a
        head = a[:HEAD].tolist()                    # (the state's slots at once: one conversion)
        self.cycles, self.busy_cycles, self.instructions = head[CYC], head[BUSY], head[INSNS]
        self._rep_active = head[REPACT] if head[REPACT] >= 0 else None
        loop_at = head[LOOPAT]                      # (the native multiply hook adds to them in any block)
        self._loop_sum, self._loop_d, self._loop_at = head[LOOPSUM], head[LOOPD], None if loop_at < 0 else loop_at
        if not head[LASTPY]:
            # The native hook ran the last block: the hold-off it left (STI's,
            # a segment load's), and it is the block now running -- with the
            # registers its operand-dependent costs were taken from (a cut
            # after a mid-block OUT recounts them: I8086._starts).
            self._shadow = _SHADOWS[head[SHADOW]]
            if head[CUR] >= 0:
                blk = self._blk = self._native.blocks[head[CUR]]
                self._blk_start = head[BSTART]
                if blk.need:
                    self._blk_regs = {r: head[VREG + fasthook.REGS.index(r)] for r in blk.need}
            a[LASTPY] = 1
        if head[PFALL] >= 0:
            self._pending = ("branch", head[PFALL], head[PEXTRA])
            a[PFALL] = -1
        if head[PREP] >= 0:
            rep = head[PREP]
            cx_known = head[PREPCX]
            self._pending = ("rep-first", rep, self._native.rep_timing[rep], (None if cx_known < 0 else cx_known, None))
            a[PREP] = -1
        if head[STOPREQ]:
            a[STOPREQ] = 0
            self._stop_requested = True
        if head[HELD]:
            a[HELD] = 0
            self._held = True

    def _sync_out(self) -> None:
        """The Python attributes into the shared array (the native hook goes on)."""
        a = self._native.a
        hz, tpc = self.clock.horizon, self.tpc
        # (CYC BUSY INSNS HOR HORF: next to each other; the horizon in clocks
        # rounded up -- stop at a block start there -- and down: a block that
        # would end past it is held)
        a[CYC:HORF + 1] = (self.cycles, self.busy_cycles, self.instructions, -(-hz // tpc), hz // tpc)
        loop_at, rep = self._loop_at, self._rep_active
        a[LOOPSUM:LOOPD + 1] = (self._loop_sum, -1 if loop_at is None else loop_at, self._loop_d)
        a[REPACT] = -1 if rep is None else rep
        p = self._pending
        if p is not None:
            if p[0] == "branch":
                a[PFALL], a[PEXTRA] = p[1], p[2]
                self._pending = p = None
            elif p[0] == "rep-first":
                # (the native hook settles it at the next block: fasthook.PREP)
                _, rep, t, (cx_known, _) = p
                self._native.rep_timing[rep] = t
                a[PREP], a[PREPCX] = rep, -1 if cx_known is None else cx_known
                a[PRPER], a[PRFLAGS] = t.string[0], fasthook.rep_word_flags(t)
                self._pending = p = None
        a[PY] = 1 if (p is not None or self._stepping is not None or not self.exact_boundary
                      or self.intr or self.nmi or self._split is not None or self.breakpoints
                      or self._bp_tail is not None
                      or self.break_pending or self._io_raised or self.paused) else 0

    def _horizon_out(self, a) -> None:
        """The clock's horizon into the shared array, in clocks rounded up
        (HOR: stop at a block start there) and down (HORF: a block that
        would end past it is held)."""
        hz, tpc = self.clock.horizon, self.tpc
        a[HOR:HORF + 1] = (-(-hz // tpc), hz // tpc)

    def _synced(self, hook):
        """A Python hook that sees (and leaves) the shared state in the attributes
        (and may touch a device: the IN hook's quiet values are dropped)."""
        def synced(*args):
            self._native.ports[PGEN_NOW] += 1
            self._sync_in()
            try:
                return hook(*args)
            finally:
                self._sync_out()
        return synced

    def _native_to_python(self, address: int, size: int) -> None:
        """The native hook hands this block to the Python one."""
        try:
            self._native.ports[PGEN_NOW] += 1
            self._sync_in()
            self._on_block(self.uc, address, size, None)
            self._sync_out()
        except BaseException as e:              # (ctypes would print it and go on: stop, raise after)
            self._py_error = e
            self._stop_requested = True
            self.uc.emu_stop()

    # --- registers --------------------------------------------------------
    def patch(self, addr: int, data: bytes) -> None:
        """Bytes written into the memory the 8086 sees from outside it (a
        debugger), the EPROM included: its buffer and Unicorn's copy, and
        every decoded block over them made again when next run."""
        end = addr + len(data)
        for r in self.regions:
            if r.base <= addr and end <= r.base + r.size:
                break
        else:
            raise ValueError(f"{addr:05X}h..{end - 1:05X}h is not inside one memory region")
        self.buffers[r.name][addr - r.base:end - r.base] = data
        if r.kind == "rom":                       # (Unicorn's own copy; the others map their buffers)
            self.uc.mem_write(addr, bytes(data))
        for a in [a for a, b in self._blocks.items() if a < end and a + b.size > addr]:
            del self._blocks[a]
        if self._native is not None:
            self._native.forget(addr, end)
        self.uc.ctl_remove_cache(addr, end)

    def reg(self, name: str) -> int:
        return self.uc.reg_read(getattr(U, f"UC_X86_REG_{name.upper()}"))

    def set_reg(self, name: str, value: int) -> None:
        # IP is written as all of EIP: the 386 inside Unicorn keeps EIP's high
        # half, and a stale one would put the next fetch above 64 KB.
        if name.lower() == "ip":
            self.uc.reg_write(U.UC_X86_REG_EIP, value & 0xFFFF)
            return
        self.uc.reg_write(getattr(U, f"UC_X86_REG_{name.upper()}"), value)

    @property
    def cs_ip(self):
        return self._cs_ip()

    @property
    def time(self) -> int:
        """The CPU's own time in master ticks."""
        return self.cycles * self.tpc

    # --- running ----------------------------------------------------------
    def pause(self) -> None:
        """Stop after the instruction being executed, and stay (run_until
        returns at once) until resume(): --strict at a fault, a debugger."""
        self.paused = True
        if self._running:
            self._stop_requested = True
            self.uc.emu_stop()

    def resume(self) -> None:
        self.paused = False

    def run_until(self, horizon: int) -> None:
        """Run until the CPU's time reaches the clock's horizon (the horizon
        may move closer while running, when a device schedules an event)."""
        if self.paused:
            return
        if self.stopped:
            self._idle_to(horizon)
            return
        self._held = False
        if self.halted and not (self.intr or self.nmi):
            self._idle_to(self.clock.horizon)      # (the loop below would do just this: HLT, nothing to take)
            return
        while self.time < self.clock.horizon:
            if self._take_interrupt():
                self.halted = False
            if self.halted:
                self._idle_to(self.clock.horizon)
                return
            cs, ip = self.cs_ip
            self._stop_requested = False
            self._running = True
            native = self._native
            if native is not None:
                native.ports[PGEN_NOW] += 1          # (events have fired since the last run)
                self._sync_out()
            try:
                # Unicorn takes the linear address and derives IP from CS.
                self.uc.emu_start((cs << 4) + ip, 0x7FFFFFFF)   # `until` never reached: hooks stop it
            except UcError as e:
                if native is not None:
                    self._sync_in()
                cs, ip = self.cs_ip
                self._halt_cpu(f"Unicorn stopped at {cs:04X}:{ip:04X}: {e}")
                return
            if native is not None:
                self._sync_in()
                if self._py_error is not None:
                    e, self._py_error = self._py_error, None
                    raise e
            self._running = False
            self._blk = None
            if self._split is not None:
                self._end_split()
            self._unmap_voids()
            if self.stopped or self.paused or self._held:
                return
            if not self._stop_requested:
                if self._last_was_hlt():
                    self.halted = True
                    self._resolve_pending(self._linear_ip())
                else:
                    cs, ip = self.cs_ip
                    self._halt_cpu(f"execution stopped unexpectedly at {cs:04X}:{ip:04X}")
                    return

    def step(self) -> None:
        """Execute exactly one instruction (tests and debuggers; slow).

        A REP string instruction runs with Unicorn's count=1 (each REP
        iteration counts as one).  Any other runs until the next
        instruction's address is reached (a jump to itself: its second
        start): a store into the code just ahead of it makes Unicorn drop
        the translation and start the instruction again, which count=1 would
        stop before (it would not run at all), and its block is charged once."""
        cs, ip = self.cs_ip
        start = (cs << 4) + ip
        raw = sem8086.code_at(self.uc, start & 0xFFFFF)
        t = timing8086.decode(raw)
        saved = self.clock.horizon
        self.clock.horizon = 1 << 62
        if sem8086.special(raw) is not None:
            # An instruction the CPU carries out itself: the block hook's work,
            # for a block of this one instruction, without Unicorn.
            try:
                self._on_block(self.uc, start, t.length, None)
            finally:
                self.clock.horizon = saved
            self._resolve_pending(self._linear_ip())
            return
        # A block translated before the step's hook was added has no call to
        # it and would run to its end (a "step" from a function's entry
        # landing at the call ending its block): translated again, hooked.
        # (Again after, so that a run that goes on runs uninstrumented code.)
        self.uc.ctl_remove_cache(start, start + t.length)
        if not t.rep:
            self._stepping, self._step_charged, self._step_len = start, False, t.length
            seen = [0]

            def stop_after(uc, address, size, _):
                # The next instruction (a jump to itself: its second start).
                # A branch's target block may be an old translation without
                # this hook: the block hook stops there (_on_block).
                seen[0] += 1
                if address != start or (t.branch and seen[0] > 1):
                    uc.emu_stop()
            hook = self.uc.hook_add(UC_HOOK_CODE, stop_after)
            try:
                self._emu_synced(start)
            except UcError as e:
                self._halt_cpu(f"Unicorn stopped at {cs:04X}:{ip:04X}: {e}")
            finally:
                self.uc.hook_del(hook)
                self.uc.ctl_remove_cache(start, start + t.length)
                self._stepping = None
                self.clock.horizon = saved
            self._resolve_pending(self._linear_ip())
            return
        try:
            for _ in range(0x10002 if t.rep else 1):
                try:
                    self._emu_synced((cs << 4) + ip, count=1)
                except UcError as e:
                    self._halt_cpu(f"Unicorn stopped at {cs:04X}:{ip:04X}: {e}")
                    break
                # Unicorn counts each REP iteration (and the final CX = 0
                # check) as an instruction: go on until IP leaves the REP.
                if self.cs_ip != (cs, ip) or self.stopped:
                    break
        finally:
            self.clock.horizon = saved
        self._resolve_pending(self._linear_ip())

    def _emu_synced(self, start: int, count: int = 0) -> None:
        """Unicorn from `start` with the native hook's shared state handed
        out and taken back (as run() does): a branch left pending by the
        Python hook is then settled by this step, not charged to the next."""
        native = self._native
        if native is not None:
            native.ports[PGEN_NOW] += 1
            self._sync_out()
        try:
            self.uc.emu_start(start, 0x7FFFFFFF, count=count)
        finally:
            if native is not None:
                self._sync_in()
        if native is not None and self._py_error is not None:
            e, self._py_error = self._py_error, None
            raise e

    def _idle_to(self, horizon: int) -> None:
        target = -(-horizon // self.tpc)
        if target > self.cycles:
            self.cycles = target

    def _halt_cpu(self, reason: str) -> None:
        self.stopped = CPUHalt(reason)
        if self.on_fault:
            self.on_fault("cpu-stopped", self._linear_ip(), reason)

    def _linear_ip(self) -> int:
        cs, ip = self.cs_ip
        return (cs << 4) + ip

    def _last_was_hlt(self) -> bool:
        lin = self._linear_ip() - 1
        try:
            return self.uc.mem_read(lin & 0xFFFFF, 1)[0] == 0xF4
        except UcError:
            return False

    # --- interrupts -------------------------------------------------------
    def set_intr(self, level: bool) -> None:
        level = bool(level)
        if level and not self.intr:
            self._intr_since = self.clock.now
            if self._in_io:
                self._io_raised = True
            if self._native is not None:
                self._native.a[PY] = 1             # (the next block goes to the Python hook)
        self.intr = level

    def set_nmi(self, level: bool) -> None:
        """NMI is edge-triggered: a rising edge is latched until taken."""
        level = bool(level)
        if level and not self._nmi_level:
            self.nmi = True
            self._nmi_since = self.clock.now
            if self._in_io:
                self._io_raised = True
            if self._native is not None:
                self._native.a[PY] = 1
        self._nmi_level = level

    def _due(self, flags: int, shadow: str, at: int):
        """The interrupt taken at a boundary at master tick `at`, with these
        FLAGS and after an instruction marked `shadow`: "nmi", "intr" or None."""
        if shadow == MARK_SEG:
            return None
        if self.nmi and at >= self._nmi_since:
            return "nmi"
        if self.intr and self.intr_source is not None and flags & FLAG_IF and shadow != MARK_STI \
                and at >= self._intr_since:
            return "intr"
        return None

    def _take_interrupt(self) -> bool:
        if not (self.nmi or self.intr):
            return False
        kind = self._due(self._rd(U.UC_X86_REG_FLAGS), self._shadow, self.time)
        if kind is None:
            return False
        self._resolve_pending(self._linear_ip())
        if kind == "nmi":
            self.nmi = False
            vector, clocks = 2, NMI_CLOCKS
        else:
            vector, clocks = self.intr_source.acknowledge(), INTR_CLOCKS
        if self.on_ack is not None:
            self.on_ack(vector)
        self._vector(vector, self._return_ip())
        self.cycles += clocks
        self.busy_cycles += clocks
        return True

    def _return_ip(self) -> int:
        """The IP an interrupt pushes.  Inside a REP string instruction the
        8086 pushes the address of its last prefix, so with two or more
        (REP and a segment override, LOCK) the rest are lost when it
        resumes: the 8086/8088's known flaw (Intel, The 8086 Family User's
        Manual, string instructions: "... interrupted ... will not resume
        properly" with multiple prefixes), kept as silicon has it."""
        ip = self._rd(U.UC_X86_REG_IP)
        lin = self._linear_ip() & 0xFFFFF
        if self._rep_active is None or self._rep_active & 0xFFFFF != lin:
            return ip
        code = sem8086.code_at(self.uc, lin)
        n = 0
        while n < len(code) and code[n] in (0x26, 0x2E, 0x36, 0x3E, 0xF0, 0xF2, 0xF3):
            n += 1
        return (ip + max(n - 1, 0)) & 0xFFFF

    def _interrupt_point(self, blk) -> int:
        """The index of the instruction in `blk` before which a raised INTR
        or NMI is taken (0: before the block; blk.count: not in it).  IF
        and the hold-off after STI or a segment load are followed through
        the block: the data sheet's rule, boundary by boundary."""
        flags = self._rd(U.UC_X86_REG_FLAGS)
        shadow = self._shadow
        starts = self._starts(blk)
        base, tpc = self.cycles * self.tpc, self.tpc
        for j, m in enumerate(blk.marks):
            if self._due(flags, shadow, base + starts[j] * tpc):
                return j
            if m == MARK_STI:
                flags |= FLAG_IF
            elif m == MARK_CLI:
                flags &= ~FLAG_IF
            shadow = m
        return blk.count

    def _starts(self, blk) -> list:
        """Each instruction's start in clocks from the block's start (and the
        block's end), with the operand-dependent costs of this execution."""
        extra = [0] * (blk.count + 1)
        regs = self._blk_regs
        for k, t, consts in blk.dyn:
            extra[k] += timing8086.clocks(t, {**regs, **consts} if consts else regs) - t.static
        out, at = [], 0
        for k, each in enumerate(blk.each):
            out.append(at)
            at += each + extra[k]
        out.append(at)
        return out

    def _cut(self, j: int) -> None:
        """The running block stops before its instruction `j`: take back the
        clocks and instructions charged for the rest of it."""
        blk = self._blk
        # (with the multiplies' clocks run before `j`: one at `j` itself has
        # not run, though its hook may have charged it)
        loops = self._loop_sum - (self._loop_d if self._loop_at == blk.addrs[j] else 0)
        end = self._blk_start + self._starts(blk)[j] + loops
        self.busy_cycles -= self.cycles - end
        self.cycles = end
        self.instructions -= blk.count - j
        self._pending = None
        self._rep_active = None
        if j:
            self._shadow = blk.marks[j - 1]

    def _begin_split(self, blk, j: int) -> bool:
        """Make Unicorn stop before instruction `j` of `blk`.  True if the
        block must be translated again first (a code hook was added there
        for this alone)."""
        target = blk.addrs[j]
        self._split = (target, j)
        if target in self._code_hooks:
            return False
        self._split_hook = self.uc.hook_add(UC_HOOK_CODE, self._code_cb, None, target, target)
        self.uc.ctl_remove_cache(target, target + 1)
        return True

    def _end_split(self) -> None:
        target, _ = self._split
        self._split = None
        if self._split_hook is not None:
            self.uc.hook_del(self._split_hook)
            self._split_hook = None
            self.uc.ctl_remove_cache(target, target + 1)

    def _vector(self, n: int, return_ip: int) -> None:
        """Push FLAGS, CS, IP; clear IF and TF; CS:IP from the table at 4n."""
        uc, rd, wr = self.uc, self._rd, self._wr
        flags = (rd(U.UC_X86_REG_FLAGS) & 0x0FD5) | 0xF002   # 8086: bits 12-15 read 1
        cs = rd(U.UC_X86_REG_CS)
        ss = rd(U.UC_X86_REG_SS)
        sp = rd(U.UC_X86_REG_SP)
        base = ss << 4
        if sp >= 6 and base + sp <= 0x100000:
            # (the three words at once: IP, CS, FLAGS upward from the new SP)
            sp -= 6
            uc.mem_write(base + sp, return_ip.to_bytes(2, "little") + cs.to_bytes(2, "little")
                         + flags.to_bytes(2, "little"))
        else:
            for v in (flags, cs, return_ip):
                sp = (sp - 2) & 0xFFFF
                uc.mem_write((base + sp) & 0xFFFFF, v.to_bytes(2, "little"))
        wr(U.UC_X86_REG_SP, sp)
        wr(U.UC_X86_REG_FLAGS, flags & ~(FLAG_IF | FLAG_TF))
        self._shadow = ""
        ivt = uc.mem_read(n * 4, 4)
        wr(U.UC_X86_REG_CS, ivt[2] | ivt[3] << 8)
        wr(U.UC_X86_REG_EIP, ivt[0] | ivt[1] << 8)

    def _on_interrupt(self, uc, intno, _):
        cs = self._rd(U.UC_X86_REG_CS)
        ip = self._rd(U.UC_X86_REG_IP)
        lin = (cs << 4) + ip

        def byte(a):
            return uc.mem_read(a & 0xFFFFF, 1)[0]
        software = (ip >= 2 and byte(lin - 2) == 0xCD and byte(lin - 1) == intno) or \
                   (intno == 3 and byte(lin - 1) == 0xCC) or (intno == 4 and byte(lin - 1) == 0xCE)
        if software:
            self._vector(intno, ip)
            return
        if intno == 1 and uc.reg_read(U.UC_X86_REG_FLAGS) & FLAG_TF:
            # The single-step trap, after the instruction (IP: the next one).
            self.cycles += TRAP_CLOCKS
            self.busy_cycles += TRAP_CLOCKS
            self._vector(1, ip)
            return
        if intno == 0:
            # Divide error (AAM 0; DIV and IDIV are sem8086's): the next instruction's address.
            code = bytes(uc.mem_read(lin & 0xFFFFF, 8))
            self.divide_error((ip + timing8086.decode(code).length) & 0xFFFF)
            return
        self._halt_cpu(f"{cs:04X}:{ip:04X}: exception {intno} (an instruction the 8086 "
                       "does not have; see `scara86 lint`)")
        uc.emu_stop()

    # --- the clock: one hook per translated block -------------------------
    def _on_block(self, uc, addr, size, _):
        stepping = self._stepping
        if stepping is not None and addr != stepping:
            self._stop_requested = True          # (step(): the next instruction's block)
            uc.emu_stop()
            return
        if self._pending is not None:
            self._resolve_pending(addr)
        if self.cycles * self.tpc >= self.clock.horizon:
            self._stop_requested = True
            uc.emu_stop()
            return
        if (self.breakpoints or self.break_pending) and stepping is None and self._debug_stop(uc, addr):
            return
        if stepping is not None:
            size = min(size, self._step_len)     # (step(): the one instruction's clocks)
        blk = self._blocks.get(addr)
        if blk is None or blk.size != size or (addr < self._rom_base and blk.code != uc.mem_read(addr, size)):
            blk = self._decode_block(addr, size)
            if blk.rehook:
                # An 8086 form Unicorn lacks (or the instruction after a
                # mid-block OUT) is hooked now: this translation has no call
                # to it, so the block is translated again -- and is plain now.
                blk.rehook = False
                self._enter_native(addr, blk)
                uc.ctl_remove_cache(addr, addr + size)
                uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                return
        if self._io_raised:
            self._io_raised = False
        c = blk.static
        if blk.dyn:
            rd = self._rd
            self._blk_regs = regs = {r: rd(_REGS[r]) for r in blk.need}
            for _, t, consts in blk.dyn:
                c += timing8086.clocks(t, {**regs, **consts} if consts else regs) - t.static
        if stepping is not None:
            if self._step_charged:
                return                           # (the instruction started again: charged once)
            self._step_charged = True
        elif self._split is None and self.exact_boundary:
            # Interrupts at the instruction boundary: with one raised, the
            # block runs up to the instruction before which it is taken; a
            # block that would run past the horizon (an event that may raise
            # one) waits until the events up to there have fired.
            if self.nmi or self.intr:
                j = self._interrupt_point(blk)
                if j == 0:
                    self._stop_requested = True
                    uc.emu_stop()
                    return
                if j < blk.count and self._begin_split(blk, j):
                    uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                    return
            elif blk.count > 1 and (self.cycles + c) * self.tpc > self.clock.horizon:
                self._held = self._stop_requested = True
                uc.emu_stop()
                return
        if self.breakpoints and stepping is None and self._split is None and blk.count > 1:
            # A breakpoint inside the block (gdb's `break f` past f's
            # prologue, `b FB315h`): the block ends before it, so that the
            # next block starts there and stops (_debug_stop).
            # The rest of the block, run as a block of its own when the stop
            # is over, is charged what it costs here (its own translation
            # would start its prefetch queue afresh): the run is the run
            # that never stopped.
            j = next((k for k in range(1, blk.count) if blk.addrs[k] & 0xFFFFF in self.breakpoints), None)
            if j is not None:
                starts = self._starts(blk)
                self._bp_tail = (blk.addrs[j], blk.count - j, blk.addrs[-1], c - starts[j], blk.branch)
                if self._begin_split(blk, j):
                    uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                    return
        tail = self._bp_tail
        if tail is not None and self._split is None:
            self._bp_tail = None
            if tail[0] == addr and tail[1] == blk.count and tail[2] == blk.addrs[-1]:
                c, tail_branch = tail[3], tail[4]
            else:
                tail_branch = blk.branch
        else:
            tail_branch = blk.branch
        self._blk_start = self.cycles
        self._blk = blk
        self._loop_sum, self._loop_at, self._loop_d = 0, None, 0
        if blk.rep is not None:
            c += self._rep_block(addr, blk)
        else:
            self._rep_active = None
        if tail_branch is not None:
            self._pending = ("branch",) + tail_branch
        self.cycles += c
        self.busy_cycles += c
        self.instructions += blk.count
        if blk.marks:
            self._shadow = blk.marks[-1]
        if blk.first is not None:
            self._run_special(blk.first, addr)               # (it writes IP: Unicorn leaves this translation)

    def request_break(self, reason: str) -> None:
        """A debugger's stop at the next block start (from any hook: with the
        native block hook on, the next block goes to the Python one)."""
        self.break_pending = reason
        if self._native is not None:
            self._native.a[PY] = 1

    def _debug_stop(self, uc, addr) -> bool:
        """Stop before this block for the debugger: a breakpoint here (once:
        resuming runs it), or a stop asked for since the last block."""
        lin = addr & 0xFFFFF
        if self._resume_at == lin:
            self._resume_at = None
            return False
        if lin not in self.breakpoints and not self.break_pending:
            return False
        self._resume_at = lin
        reason, self.break_pending = self.break_pending or "breakpoint", None
        self._held = self._stop_requested = True     # (run_until returns with the CPU where it stands)
        uc.emu_stop()
        if self.on_break is not None:
            self.on_break(reason, lin)
        return True

    def _rep_block(self, addr, blk) -> int:
        """REP string iterations: Unicorn runs one iteration per block."""
        rep_addr, t = blk.rep
        uc = self.uc
        c = 0
        if blk.rep_at_start:
            first = self._rep_active != rep_addr
            if first:
                c += t.static                           # a REP's set-up, once
            self._rep_active = rep_addr
            rd = self._rd
            regs = {r: rd(_REGS[r]) for r in ("cx", "si", "di")}
            if regs["cx"]:
                c += timing8086.rep_iteration(t, regs, first)
            return c
        self._rep_active = rep_addr
        cx_known, fall = blk.rep_first
        if cx_known == "start":
            cx_known = uc.reg_read(U.UC_X86_REG_CX)
        self._pending = ("rep-first", rep_addr, t, (cx_known, fall))
        return 0

    def _resolve_pending(self, next_addr: int) -> None:
        p, self._pending = self._pending, None
        if p is None:
            return
        if p[0] == "branch":
            _, fall, extra = p
            if next_addr != fall:
                self.cycles += extra
                self.busy_cycles += extra
            return
        _, rep_addr, t, (cx_known, fall) = p
        rd = self._rd
        regs = {r: rd(_REGS[r]) for r in ("cx", "si", "di")}
        if next_addr == rep_addr:
            did = True
        elif cx_known is not None:
            did = cx_known > 0
        else:
            did = regs["cx"] != 0                       # stopped early by ZF: it did run
        if did:
            extra = timing8086.rep_iteration(t, regs, True)
            self.cycles += extra
            self.busy_cycles += extra

    def _hook_loop(self, lin: int, t) -> bool:
        """A multiply at `lin` charged its loop as it runs (fasthook.loop_at_run):
        the native hook where the code is EPROM and its table has room, else
        Python's (_on_loop, which reads the bytes again: code in RAM may
        change).  True if the address was not hooked yet."""
        if lin in self._loops:
            return False
        if self._native is not None and lin >= self._rom_base and self._native.add_loop(self.uc, lin, t):
            self._loops[lin] = "native"
            self.uc.ctl_remove_cache(lin, lin + 1)
            return True
        self._loops[lin] = "python"
        self._hook_code(lin, "loop")
        return True

    def _on_loop(self, addr: int) -> None:
        """A multiply's loop from the registers as it starts, less the
        estimate its block was charged (the native loop hook's rule)."""
        t = timing8086.decode(sem8086.code_at(self.uc, addr & 0xFFFFF))
        if not fasthook.loop_at_run(t):
            return
        rd = self._rd
        regs = {"ax": rd(U.UC_X86_REG_AX)}
        if t.muldiv[2] is not None:
            regs[t.muldiv[2]] = rd(_REGS[t.muldiv[2]])
        kind, bits, _, _, rep, _ = t.muldiv
        extra = timing8086.muldiv_clocks(kind, bits, *timing8086.muldiv_operands(t, regs), rep)[0] - t.muldiv_est
        self.charge(extra)
        self._loop_sum += extra
        self._loop_at, self._loop_d = addr, extra

    def _hook_code(self, lin: int, role: str) -> bool:
        """A code hook at `lin` for `role` ("special", "after_out" or
        "loop"); True if the address had none (translations holding it are
        dropped)."""
        if role == "after_out":
            if lin in self._after_out:
                return False
            self._after_out.add(lin)
        if lin in self._code_hooks:
            return False
        self._code_hooks[lin] = self.uc.hook_add(UC_HOOK_CODE, self._code_cb, None, lin, lin)
        self.uc.ctl_remove_cache(lin, lin + 1)
        return True

    def _on_code(self, uc, addr, size, _):
        """The code hooks at single addresses: a split's stop, the
        instruction after an OUT, a multiply (its loop), an instruction
        Unicorn would run as a 386."""
        split = self._split
        if split is not None and addr == split[0]:
            self._cut(split[1])
            self._stop_requested = True
            uc.emu_stop()
            return
        if self._io_raised and addr in self._after_out:
            # The OUT just run raised INTR or NMI: the block's time ends here,
            # and Unicorn leaves this translation for a new block from here
            # (whose block hook takes the interrupt at its boundary).
            self._io_raised = False
            blk = self._blk
            if blk is not None and addr in blk.offsets:
                self._cut(blk.addrs.index(addr))
                uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                return
        if self._loops.get(addr) == "python":
            self._on_loop(addr)
        if addr in self._special:
            # (the bytes here again: code in RAM may have changed since the hook)
            handler = sem8086.special(sem8086.code_at(uc, addr & 0xFFFFF))
            if handler is not None:
                self._run_special(handler, addr)

    def _run_special(self, handler, addr: int) -> None:
        """Carry out a sem8086 instruction; with TF set at its start, the
        single-step trap follows it (Unicorn, which raises the trap for the
        instructions it runs, never sees this one).  So the POPF that clears
        TF is followed by a trap, and the one that sets it is not (Intel:
        the trap is decided by TF as the instruction starts)."""
        tf = self._rd(U.UC_X86_REG_FLAGS) & FLAG_TF
        sem8086.run(handler, self, addr & 0xFFFFF)
        if tf and not self.stopped:
            self.cycles += TRAP_CLOCKS
            self.busy_cycles += TRAP_CLOCKS
            self._vector(1, self._rd(U.UC_X86_REG_IP))

    def divide_error(self, return_ip: int) -> None:
        """Type 0: pushed with the address of the next instruction, as the 8086 does
        (its trap's clocks after the microcode's: timing8086.divide_error_clocks)."""
        self.charge(timing8086.divide_error_clocks(self._rd(U.UC_X86_REG_SP)))
        self._vector(0, return_ip)

    def charge(self, clocks: int) -> None:
        """Clocks an instruction costs beyond what its block was charged,
        known as it runs (a multiply's or divide's loop, a divide error's trap)."""
        self.cycles += clocks
        self.busy_cycles += clocks

    def _find_special(self, addr, size):
        """((offset, handler, bytes) of the block's first instruction that
        Unicorn would run differently from an 8086, or None; the timings of
        the instructions before it, by offset).  Up to there the 386 and
        the 8086 decode alike, so the 8086's lengths walk the block."""
        try:
            window = sem8086.code_at(self.uc, addr & 0xFFFFF, size + 8)    # (the block and what may follow it)
        except UcError:
            window = None
        off, cl = 0, None
        timings = {}
        while off < size:
            raw = window[off:off + 8] if window is not None else sem8086.code_at(self.uc, (addr + off) & 0xFFFFF)
            handler = sem8086.special(raw, cl)
            if handler is not None:
                return (off, handler, raw), timings
            # CL just set from a constant (bcc's MOV CL,#n before a shift): a
            # shift by it that stays below 32 is the 386's too, and unhooked.
            cl = raw[1] if raw[0] == 0xB1 else raw[1] if raw[0] == 0xB9 and not raw[2] else None
            t = timings[off] = timing8086.decode(raw)
            off += max(t.length, 1)
        return None, timings

    def _decode_block(self, addr, size) -> _Block:
        code = bytes(self.uc.mem_read(addr, size))
        blk = _Block()
        blk.size = size
        blk.code = code
        special, walked = self._find_special(addr, size)
        insns = self._insns(addr, code, special[0] if special else size, walked)
        if special is not None:
            # The block's time ends with the special instruction: it moves IP
            # itself, and Unicorn goes on from there in a new block.
            off, handler, raw = special
            lin = addr + off                   # (as Unicorn runs it: above 1 MB in the A20 alias)
            insns.append(_Raw(lin, raw[:timing8086.decode(raw).length], next(self._cs.disasm(raw, lin, 1), None)))
            if off == 0:
                # The block hook runs it before Unicorn does (no code hook, no
                # translation again: code made of such forms -- erased EPROM,
                # FF FF -- runs at block-hook speed).
                blk.first = handler
            elif self._special.get(lin) is not handler:
                self._special[lin] = handler
                self._hook_code(lin, "special")
                blk.rehook = True
        blk.count = len(insns)
        timings = []
        for ins in insns:
            t = walked.get(ins.address - addr)
            timings.append(t if t is not None and t.length == ins.size else timing8086.decode(bytes(ins.bytes)))
        costs, taken_extra = self._queue_costs(insns, timings)
        static = 0
        marks = []
        need = set()
        written = set()
        consts = {}
        for k, ins in enumerate(insns):
            t = timings[k]
            last = k == len(insns) - 1
            lacks = isa8086.lacks(bytes(ins.bytes))
            if lacks:
                # Said before the block runs (--strict stops here); it then runs
                # as an 8086 runs those bytes (sem8086), not as its author meant.
                self._fault_at("not-8086", ins.address & 0xFFFFF,
                               f"{ins.mnemonic} {ins.op_str}".strip() + f": {lacks}; run as the 8086 does")
            blk.offsets[ins.address] = static
            blk.addrs.append(ins.address)
            marks.append(_mark(bytes(ins.bytes)))
            before = static
            if t.string and t.rep and last:
                fall = ins.address + ins.size
                if k == 0:
                    blk.rep_at_start = True             # (its set-up is charged on first entry only)
                else:
                    static += t.static
                    if "cx" not in written:
                        blk.rep_first = ("start", fall)     # CX at the block's start is CX at the REP
                    else:
                        blk.rep_first = (consts.get("cx"), fall)
                blk.rep = (ins.address, t)
            else:
                static += costs[k]
                inputs = self._dynamic_inputs(t)
                if inputs:
                    known = {r: consts[r] for r in inputs if r in consts}
                    if t.per_bit and "cl" in consts:
                        known["cx"] = consts["cl"]
                    if all(r not in written or r in known for r in inputs):
                        blk.dyn.append((k, t, known))
                        need.update(r for r in inputs if r not in known)
            blk.each.append(static - before)
            if fasthook.loop_at_run(t) and self._hook_loop(ins.address, t):
                blk.rehook = True               # (this translation has no call to the hook yet)
            if last and t.branch:
                blk.branch = (ins.address + ins.size, taken_extra)
            # Track what the block has changed, and constants loaded by MOV r, imm.
            w = ins.written if type(ins) is not capstone.CsInsn else self._written(ins)
            for fam in w:
                if fam == "sp" and self._keeps_sp_parity(ins, t):
                    continue
                written.add(fam)
                consts.pop(fam, None)
                if fam == "cx":
                    consts.pop("cl", None)
            op = t.opcode
            if 0xB8 <= op <= 0xBF and t.length == len(ins.bytes):
                consts[("ax", "cx", "dx", "bx", "sp", "bp", "si", "di")[op - 0xB8]] = \
                    int.from_bytes(ins.bytes[-2:], "little")
            elif op == 0xB1:
                consts["cl"] = ins.bytes[-1]       # MOV CL, imm8: enough for a shift count
        io = [ins.address for ins in insns if ins.id in (X.X86_INS_IN, X.X86_INS_OUT)]
        if len(io) == 1:
            blk.io_offset = blk.offsets[io[0]]
        blk.marks = "".join(marks)
        for k, m in enumerate(blk.marks[:-1]):
            # An OUT that raises INTR ends the block's time there: the next
            # instruction's code hook cuts the block (_on_code).
            if m == MARK_OUT and self._hook_code(blk.addrs[k + 1], "after_out"):
                blk.rehook = True
        if not insns:
            static = 2
            blk.count = 0
        blk.static = static
        blk.need = tuple(sorted(need))
        self._blocks[addr] = blk
        self._enter_native(addr, blk)
        return blk

    def _insns(self, addr, code, stop, walked) -> list:
        """The block's instructions before offset `stop`, at the 8086's
        lengths (the walk's), each as Capstone decodes its bytes -- or, if
        Capstone reads any of them otherwise (another length, nothing),
        Capstone's own decode of the stretch, as it stands."""
        cache = self._insn_info
        out = []
        off = 0
        while off < stop:
            t = walked[off]
            end = off + max(t.length, 1)
            raw = code[off:end]
            info = cache.get(raw, False)
            if info is False:
                ins = next(self._cs.disasm(raw, 0, 1), None)
                info = cache[raw] = None if ins is None else (ins.id, ins.size, self._written(ins))
            if info is None or info[1] != t.length or end > len(code):
                return list(self._cs.disasm(code[:stop], addr))
            out.append(_Insn(addr + off, raw, info, self._cs))
            off = end
        return out

    @staticmethod
    def _written(ins) -> tuple:
        """The registers (as their 16-bit families, in Capstone's order) a
        Capstone instruction writes."""
        try:
            _, w = ins.regs_access()
        except (capstone.CsError, AttributeError):
            return ()
        return tuple(f for f in (_FAMILY.get(ins.reg_name(r)) for r in w) if f)

    def _queue_costs(self, insns, timings):
        """Each instruction's static clocks with the prefetch queue: the
        block runs through the bus interface unit (biu8086) from the state
        a jump to its start leaves (a block begins at a jump's target; one
        entered by falling through is taken as the same), with what its
        operands decide at their static guess (even addresses; a branch not
        taken).  The block's last conditional transfer: its extra when
        taken, from the same unit.  Instructions without an EU program
        (eu8086) cost their timing-model clocks and move the unit on as
        plain work.  `timings`: the instructions decoded.  Returns (costs,
        the taken branch's extra or None)."""
        if not self.prefetch_queue:
            return [t.static for t in timings], (timings[-1].taken_extra if timings else None)
        costs, taken_extra = [], None
        if not insns:
            return costs, taken_extra
        biu = biu8086.BIU.flushed(bool(insns[0].address & 1))
        for k, (ins, t) in enumerate(zip(insns, timings)):
            raw = bytes(ins.bytes)
            target = eu8086.direct_target(raw, t, ins.address)
            odd = bool(target & 1) if target is not None else False
            prog = eu8086.program(raw, t, t.static, target_odd=odd)
            taken_cost = None
            if k == len(insns) - 1 and t.branch:
                taken = eu8086.program(raw, t, t.static + t.taken_extra, taken=True, target_odd=odd)
                if prog is not None and taken is not None:
                    taken_cost = biu.copy().execute(taken)
                else:
                    taken_extra = t.taken_extra
            if prog is None:
                biu.execute(eu8086.stand_in(raw, t, t.static))
                costs.append(t.static)
            else:
                costs.append(biu.execute(prog))
                if taken_cost is not None:
                    taken_extra = taken_cost - costs[-1]
        return costs, taken_extra

    def _enter_native(self, addr, blk) -> None:
        """A plain block into the native hook's table (with the hold-off it leaves)."""
        if self._native is not None and self._plain(addr, blk):
            self._native.add(addr, blk, blk.branch, _SHADOW_CODES.get(blk.marks[-1], 0))

    def _plain(self, addr, blk) -> bool:
        """A block the native hook can charge as it is (fasthook.py)."""
        return (addr >= self._rom_base and blk.count > 0
                and (blk.rep is None or blk.rep_at_start or blk.rep_first is not None)
                and blk.first is None and not blk.rehook and blk.addrs[-1] not in self._special)

    @staticmethod
    def _keeps_sp_parity(ins, t) -> bool:
        """Stack operations move SP by whole words, and so do ADD/SUB SP with
        an even immediate (bcc's argument pops): SP's parity, all the word
        penalty needs, survives them."""
        b = bytes(ins.bytes)
        if t.stack_xfers:
            # ... except where SP is also the destination (POP SP, POP r/m = SP).
            return t.opcode != 0x5C and not (t.opcode == 0x8F and b[-1] == 0xC4)
        if t.opcode in (0x81, 0x83) and len(b) >= 3 and b[1] in (0xC4, 0xEC):
            return (b[2] & 1) == 0
        return False

    @staticmethod
    def _dynamic_inputs(t) -> tuple:
        regs = []
        if t.word and t.ea_xfers and t.ea_regs:
            regs.extend(t.ea_regs)
        if t.stack_xfers:
            regs.append("sp")
        if t.per_bit:
            regs.append("cx")
        if t.port_dx and t.word:
            regs.append("dx")
        if t.string and t.word:
            regs.extend(r for r, k in (("si", "s"), ("di", "d")) if k in t.string[1])
        return tuple(regs)

    # --- I/O and memory faults --------------------------------------------
    def now_cycles(self) -> int:
        """The clock at the start of the instruction being executed (inside a
        hook), or the CPU's time between runs."""
        native = self._native
        if native is not None and self._running and not native.a[LASTPY]:
            a = native.a
            blk = native.blocks[a[CUR]] if a[CUR] >= 0 else None
            if blk is None:
                return int(a[CYC])
            if blk.io_offset is not None:
                return int(a[BSTART]) + blk.io_offset + int(a[LOOPSUM])
            off = blk.offsets.get(self._linear_ip())
            return int(a[CYC]) if off is None else int(a[BSTART]) + off + int(a[LOOPSUM])
        blk = getattr(self, "_blk", None)
        if blk is None or not self._running:
            return self.cycles
        if blk.io_offset is not None:
            return self._blk_start + blk.io_offset + self._loop_sum
        off = blk.offsets.get(self._linear_ip())
        return self.cycles if off is None else self._blk_start + off + self._loop_sum

    def block_start(self) -> int:
        """The clock at the start of the block being run (inside a hook)."""
        native = self._native
        if native is not None and not native.a[LASTPY]:
            return int(native.a[BSTART])
        return self._blk_start

    def _sync_clock(self) -> None:
        self.clock.now = self.now_cycles() * self.tpc

    def _on_in(self, uc, port, size, _):
        self._sync_clock()
        v = self.bus.read(port)
        if size == 2:
            v |= self.bus.read((port + 1) & 0xFFFF) << 8
        return v

    def _in_from_native(self, port: int, size: int) -> int:
        """IN beside the native hook (its IN hook answers a quiet port it
        holds a value for; this is every other), without copying the shared
        state: a read changes nothing the block hook keeps but the horizon
        (a device that scheduled an event sooner), and a raised INTR/NMI or
        a debugger's stop hand the next block to Python themselves
        (set_intr, request_break).  A quiet port's value is kept for the
        IN hook (fasthook.PVAL); any other read may change a device."""
        try:
            v = self._on_in(self.uc, port, size, None)
            self._horizon_out(self._native.a)
            p = self._native.ports
            if size == 1 and getattr(self.bus, "quiet", _never)(port):
                p[PVAL + port] = v
                p[PGEN + port] = p[PGEN_NOW]
            else:
                p[PGEN_NOW] += 1
            return v
        except BaseException as e:              # (ctypes would print it and go on: stop, raise after)
            self._py_error = e
            self._stop_requested = True
            self.uc.emu_stop()
            return 0xFFFF

    def _on_out(self, uc, port, size, value, _):
        self._sync_clock()
        self._in_io = True
        try:
            self.bus.write(port, value & 0xFF)
            if size == 2:
                self.bus.write((port + 1) & 0xFFFF, (value >> 8) & 0xFF)
        finally:
            self._in_io = False

    def _on_rom_write(self, uc, access, address, size, value, _):
        if self.on_fault:
            self.on_fault("rom-write", address & 0xFFFFF, f"write of {value:0{size * 2}X}h dropped: EPROM")
        return True                                 # the write is skipped, execution goes on

    def _on_unmapped(self, uc, access, address, size, value, _):
        address &= 0xFFFFFFFF
        kind = {UC_MEM_READ_UNMAPPED: "read", UC_MEM_WRITE_UNMAPPED: "write",
                UC_MEM_FETCH_UNMAPPED: "fetch"}.get(access, "access")
        if access == UC_MEM_FETCH_UNMAPPED or address >= 0x110000:
            self._halt_cpu(f"instruction fetch from unmapped address {address:05X}h")
            return False
        if self.on_fault:
            self.on_fault("unmapped-memory", address, f"{kind} of {size} byte(s); nothing is mapped here")
        # Open bus: map a page of FFh for the retried access; it is dropped
        # when the CPU next stops (within a quantum), so later accesses are
        # reported again.
        page = address & ~0xFFF
        uc.mem_map(page, 0x1000)
        uc.mem_write(page, b"\xff" * 0x1000)
        self._void_pages.append(page)
        return True

    def _unmap_voids(self) -> None:
        for page in self._void_pages:
            self.uc.mem_unmap(page, 0x1000)
        self._void_pages.clear()
