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
from unicorn import (UC_ARCH_X86, UC_HOOK_BLOCK, UC_HOOK_INSN, UC_HOOK_INTR,
                     UC_HOOK_MEM_UNMAPPED, UC_HOOK_MEM_WRITE_PROT, UC_MODE_16,
                     UC_PROT_ALL, UC_PROT_EXEC, UC_PROT_READ, Uc, UcError)
from unicorn import x86_const as U

from ..wiring import Lines
from .i8086_blocks import BlockClock
from .i8086_debug import StepSupport
from .i8086_interrupts import InterruptBoundary
from .i8086_memory import MemoryMap
from . import fasthook, sem8086
from .fasthook import (BSTART, BUSY, CUR, CYC, HEAD, HELD, HOR, HORF, INSNS, LASTPY, LOOPAT, LOOPD, LOOPSUM,
                       PEXTRA, PFALL, PGEN, PGEN_NOW, PREP, PREPCX, PRFLAGS, PRPER, PVAL, PY, REPACT, SHADOW, STOPREQ,
                       VREG)
from .i8086_defs import CPUHalt, _never, _REGS, _SHADOWS, TCG_BUFFER

try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None



class I8086(MemoryMap, InterruptBoundary, BlockClock, StepSupport, Lines):
    """The main board's 8086: Unicorn runs the code, the parts charge its
    clocks (i8086_blocks), take its interrupts (i8086_interrupts), map its
    memory (i8086_memory) and step it for a debugger (i8086_debug)."""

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
                     "_native", "_watched",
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
        # Code in the EPROMs cannot change: its blocks are never re-checked.
        # The top one (bank 1, up to 1 MB) by one comparison; a second one
        # below it (revision B's bank 2) by its range.
        roms = sorted((r.base, r.base + r.size) for r in regions if r.kind == "rom")
        self._rom_base = roms[-1][0] if roms else 1 << 20
        self._rom2 = roms[-2] if len(roms) > 1 else (1 << 20, 1 << 20)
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



