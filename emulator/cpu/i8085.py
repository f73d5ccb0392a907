"""The 8085A servo CPU: a cycle-exact core in Python.

Every opcode of `i8085_ops.OPS` becomes a few lines of Python source, and a
run of straight-line code is compiled into one Python function (a basic
block) with the registers in local variables, so the core keeps up with a
real 3.072 MHz 8085 many times over.  Exactness comes first:

- T-states are the data sheet's, charged per instruction, with conditional
  instructions charged their taken or not-taken figure;
- a block runs only if it cannot cross the time limit (the next event on
  the master clock); near the limit the core steps one instruction at a
  time, so an interrupt raised at T-state n is taken at the first
  instruction boundary at or after n, as on the chip;
- memory and I/O accesses that reach a device carry the T-state at which
  their instruction started.

Interrupts (8085A data sheet): TRAP (non-maskable, edge and level), RST
7.5 (rising edge, latched, visible to RIM, reset by SIM or acknowledge),
RST 6.5 and 5.5 (level), INTR (level; the instruction comes from the bus),
in that priority order; acknowledging any clears IE; EI takes effect after
the next instruction; HLT waits for an interrupt without spending host time.
The undocumented flags V (bit 1) and K (bit 5) follow Dehnhardt & Sorensen
(1979): V is two's-complement overflow, K is S xor V after arithmetic and
the carry/borrow out of bit 15 for INX/DCX.
"""
from __future__ import annotations


import numpy as np

from ..wiring import NO_EDGE, EdgeTaker, Lines
from .i8085_blocks import BlockCache
from .i8085_ops import OPS

# Acknowledge costs (data sheet): TRAP and the RST x.5 restarts are a
# 12-T-state restart; INTR runs the instruction on the bus, whose own
# T-states (RST 12, CALL 18) are charged.
ACK_RESTART = 12
NO_RISE = NO_EDGE            # (I8085.rise_at: no edge announced to the core)
MAX_BLOCK = 24
_SERVED, _TAKEN, _HALTED, _WOKE = "served", "taken", "halted", "woke"      # I8085._between_blocks


class I8085(BlockCache, Lines, EdgeTaker):
    """The core.  `mem` is the 64 KB address space as one bytearray; pages
    marked in `rk` / `wk` (one byte per 256-byte page, nonzero = slow) go
    through `on_read(addr, t)` / `on_write(addr, value, t)` instead."""

    PART = "8085A"
    INPUTS = {pin: (lambda self, level, pin=pin: self.set_pin(pin, level))
              for pin in ("trap", "rst75", "rst65", "rst55", "intr")}
    # The compiled code and what marks its pages (wk = 2) are a cache, and
    # the slow-page marks are the board's and its instruments' (a probe
    # routes the dual-port RAM's reads through its tap): a snapshot leaves
    # them out, the loading board sets its own and the core compiles again.
    SNAPSHOT_SKIP = ("_blocks", "_singles", "_code_pages", "code_map", "rk", "wk", "breakpoints", "on_break",
                     "_bp_resume", "_nat", "native_mmio", "pending", "on_physics", "watch_pc", "watch_sp")
    # What a state file may set these to: the native loop indexes the
    # memory with them, unchecked.
    SNAPSHOT_RANGES = {**{r: (0, 0xFF) for r in ("a", "f", "b", "c", "d", "e", "h", "l")},
                       "sp": (0, 0xFFFF), "pc": (0, 0xFFFF), "masks": (0, 0xFF),
                       "t": (0, (1 << 62) - 1), "icount": (0, (1 << 62) - 1), "limit": (0, (1 << 62) - 1)}

    def __init__(self, mem=None, on_read=None, on_write=None, on_in=None, on_out=None, native=None):
        self.name = "i8085"
        self.mem = mem if mem is not None else bytearray(0x10000)
        self.rk = bytearray(256)
        self.wk = bytearray(256)
        # The generated code calls these directly (no wrapper in between);
        # on_read and on_in must answer 0-255.
        self.on_read = on_read or (lambda addr, t: 0xFF)
        self.on_write = on_write or (lambda addr, value, t: None)
        self.on_in = on_in or (lambda port, t: 0xFF)
        self.on_out = on_out or (lambda port, value, t: None)
        self.on_sod = None           # callback(level)
        self.intr_vector = None      # callback() -> instruction bytes put on the bus by INTA
        # Instruments (emulator/probe.py): None costs one test per run() / interrupt.
        self.on_ack = None           # callback(pin): an interrupt acknowledged, before the push
        self.on_block = None         # callback(): after every block or single step while set
        self.on_edge = None          # callback(level, T-state): the handed timer's edges, watched (the probe)
        # on_watch() at the first block boundary where pc and sp are these
        # (the probe's watch for a handler's return); the native loop keeps
        # running while one is set (-1: none).
        self.watch_pc = self.watch_sp = -1
        self.on_watch = None
        # A debugger's: addresses to stop before (run() returns there, short of
        # its limit), and on_break(pc) told when it does.
        self.breakpoints = set()
        self.on_break = None
        self._bp_resume = None
        self._blocks = {}
        self._singles = {}
        self._code_pages = {}
        self.code_map = bytearray(0x10000)   # per byte: how many compiled blocks hold it (255: many)
        self.smc = False             # a store hit the bytes of the block being run
        self._run_lo = self._run_len = 0
        # The native loop (i8085_native.py), unless the reference path is
        # asked for (SCARA86_REFERENCE=1); `native_mmio`: (page, ServoIO)
        # whose registers it may touch itself, set by the board.
        from .. import native as native_paths
        self.native = native_paths.enabled() if native is None else bool(native and _N.available())
        self.native_mmio = None
        self.pending = None          # the board's pending dual-port RAM writes (i8085_native.PENDING_PAGE)
        self.on_physics = None       # callback(master tick): the physics brought up to it (i8085_native.PHYSICS_DUE)
        self._nat = None
        self.reset()

    # --- state ------------------------------------------------------------
    def reset(self) -> None:
        self.a = self.f = self.b = self.c = self.d = self.e = self.h = self.l = 0
        self.sp = 0
        self.pc = 0
        self.t = 0                   # T-states since power-on
        self.halted_t = 0            # of which halted (waiting for an interrupt)
        self.icount = 0
        self.limit = 0
        self.ie = False
        self.ei_pending = False
        self.halted = False
        self.masks = 0x07            # M7.5 M6.5 M5.5 set after RESET
        self.r75 = False             # the RST 7.5 latch
        self.pins = {"trap": False, "rst75": False, "rst65": False, "rst55": False, "intr": False}
        self._trap_latch = False
        self._ie_before_trap = None
        self.sid = 0
        self.sod = 0
        # RST 7.5's rising edges from a periodic source that hands them to the
        # core (the 8155's timer: I8155.announce_rises_to) instead of clock events:
        # the T-state of the next one (NO_RISE: none) and the period (0: once).
        # The core cuts its blocks there as at a limit and latches the edge at
        # the first boundary at or after it -- where the edge's event would
        # have ended the run -- so the run is the event's, without the event.
        # `fall_at` / `on_edge`: for an instrument that watches the line (the
        # probe): both edges go to on_edge(level, T-state) at their boundary.
        self.rise_at = NO_RISE
        self.rise_period = 0
        self.fall_at = NO_RISE

    # --- RST 7.5 takes announced edges (wiring.EdgeTaker) -------------------
    def announce(self, rise: int, period: int, fall: int) -> None:
        self.rise_at, self.rise_period, self.fall_at = rise, period, fall

    def withdraw(self) -> None:
        self.rise_at = self.fall_at = NO_RISE
        self.rise_period = 0

    def watch(self, on_edge) -> None:
        self.on_edge = on_edge

    def level(self) -> bool:
        return self.pins["rst75"]

    # --- the timer's edges handed to the core -------------------------------
    def _edges(self, falls_only: bool = False) -> None:
        """At a boundary: the handed edges due by now (a fall carried out
        just before its rise unless watched)."""
        while ((self.t >= self.rise_at and not falls_only)
               or (self.on_edge is not None and self.t >= self.fall_at and self.fall_at < self.rise_at)):
            if self.fall_at < self.rise_at:
                at, self.fall_at = self.fall_at, self.fall_at + self.rise_period if self.rise_period else NO_RISE
                if self.on_edge is not None:
                    self.on_edge(False, at)
                else:
                    self.pins["rst75"] = False
                continue
            at, self.rise_at = self.rise_at, self.rise_at + self.rise_period if self.rise_period else NO_RISE
            if self.on_edge is not None:
                self.on_edge(True, at)
            else:
                self.pins["rst75"] = True
                self.r75 = True

    def _edge_due(self) -> bool:
        """A handed edge to take at this boundary (a fall only when watched:
        else it is carried out just before its rise)."""
        return self.t >= self.rise_at or (self.on_edge is not None and self.t >= self.fall_at)

    def _wake_limit(self) -> int:
        """Where a halted core stops waiting: the limit, or a handed edge."""
        w = min(self.limit, self.rise_at)
        return min(w, self.fall_at) if self.on_edge is not None else w

    # --- interrupts -------------------------------------------------------
    def set_pin(self, name: str, level: bool) -> None:
        was = self.pins[name]
        self.pins[name] = bool(level)
        if name == "rst75" and level and not was:
            self.r75 = True
        if name == "trap":
            if level and not was:
                self._trap_latch = True
            elif not level:
                self._trap_latch = False

    def read_rim(self) -> int:
        ie = self.ie
        if self._ie_before_trap is not None:       # the first RIM after TRAP tells the old IE
            ie, self._ie_before_trap = self._ie_before_trap, None
        return ((self.sid & 1) << 7 | (0x40 if self.r75 else 0) | (0x20 if self.pins["rst65"] else 0)
                | (0x10 if self.pins["rst55"] else 0) | (0x08 if ie else 0) | self.masks)

    def write_sim(self, a: int) -> None:
        if a & 0x08:
            self.masks = a & 0x07
        if a & 0x10:
            self.r75 = False
        if a & 0x40:
            self.sod = a >> 7
            if self.on_sod:
                self.on_sod(self.sod)

    def _pending(self):
        """The interrupt the core would take now, by priority, or None."""
        if self._trap_latch and self.pins["trap"]:
            return "trap"
        if not self.ie:
            return None
        m = self.masks
        if self.r75 and not m & 4:
            return "rst75"
        if self.pins["rst65"] and not m & 2:
            return "rst65"
        if self.pins["rst55"] and not m & 1:
            return "rst55"
        if self.pins["intr"]:
            return "intr"
        return None

    def _take(self, which) -> None:
        if self.on_ack is not None:
            self.on_ack(which)
        self.halted = False
        if which == "trap":
            self._trap_latch = False
            self._ie_before_trap = self.ie
            self.ie = False
            self._restart(0x24)
            return
        self.ie = False
        if which == "rst75":
            self.r75 = False
            self._restart(0x3C)
        elif which == "rst65":
            self._restart(0x34)
        elif which == "rst55":
            self._restart(0x2C)
        else:
            code = bytes(self.intr_vector()) if self.intr_vector else b"\xff"   # open bus: RST 7
            op = OPS[code[0]]
            if op.family == "rst":
                self._restart(op.args[0] * 8)
            elif op.family == "call":
                self._push_pc()
                self.pc = code[1] | code[2] << 8
                self.t += op.t
            else:
                raise ValueError(f"INTA: the bus supplied {op.mnemonic}; the 8085 expects RST n or CALL")

    def _push_pc(self) -> None:
        for byte in (self.pc >> 8, self.pc & 0xFF):
            self.sp = (self.sp - 1) & 0xFFFF
            if self.wk[self.sp >> 8]:
                self.wr(self.sp, byte, self.t)
            else:
                self.mem[self.sp] = byte

    def _restart(self, vector: int) -> None:
        self._push_pc()
        self.pc = vector
        self.t += ACK_RESTART

    # --- running ----------------------------------------------------------
    def run(self, limit: int) -> None:
        """Run until T-state `limit` (which a device may lower by setting
        `self.limit` while the core runs)."""
        self.limit = limit
        if self.native and not self.breakpoints and self.on_block is None:
            self._run_native()
            return
        blocks = self._blocks
        observe = self.on_block
        while self.t < self.limit:
            if self._edge_due():
                self._edges()
            between = self._between_blocks()
            if between is not None:
                if between is _HALTED:
                    return
                if between is _SERVED:
                    if observe is not None:
                        observe()
                    if self.watch_pc >= 0:
                        self._watched()
                continue
            blk = blocks.get(self.pc)
            if blk is None:
                blk = self._compile(self.pc, MAX_BLOCK)
                blocks[self.pc] = blk
            if self.t + blk.tmax > min(self.limit, self.rise_at):
                blk = self._single(self.pc)         # (near the limit, or a handed edge: one at a time)
            if self.breakpoints:
                if self.pc in self.breakpoints and self._bp_resume != self.pc:
                    self._bp_resume = self.pc
                    if self.on_break is not None:
                        self.on_break(self.pc)
                    return                           # (short of the limit: the machine stops here)
                self._bp_resume = None
                if any(blk.lo < b < blk.lo + blk.length for b in self.breakpoints):
                    blk = self._single(self.pc)       # (a breakpoint inside: one instruction at a time)
            self._exec(blk)
            if observe is not None:
                observe()
            if self.watch_pc >= 0:
                self._watched()
        if self.on_edge is not None and self.t >= self.fall_at:
            self._edges(falls_only=True)             # (a watched fall, before the instrument reads past it)

    def _watched(self) -> None:
        """on_watch(), if this boundary is the watched one."""
        if self.pc == self.watch_pc and self.sp == self.watch_sp and self.on_watch is not None:
            self.on_watch()

    def _between_blocks(self):
        """What the core does before its next block: EI's shielded
        instruction (_SERVED), an interrupt's acknowledge (_TAKEN), HLT's
        wait to the limit (_HALTED), or nothing (None: run the block at pc)."""
        if self.ei_pending:
            self.ei_pending = False
            self._exec(self._single(self.pc))        # the instruction after EI is shielded
            self.ie = True
            return _SERVED
        which = self._pending()
        if which is not None:
            self._take(which)
            return _TAKEN
        if self.halted:
            wake = self._wake_limit()
            self.halted_t += wake - self.t
            self.t = wake                            # nothing to do until an interrupt (or a handed edge)
            return _HALTED if wake >= self.limit else _WOKE
        return None

    def _native_arrays(self):
        """The native loop's state array and views of this core's memory and
        marks (made again when a snapshot's load replaced a buffer)."""
        mmio = self.native_mmio
        io = mmio[1] if mmio is not None else None
        nat = self._nat
        if (nat is not None and nat[0] is self.mem and nat[1] is self.rk and nat[2] is self.wk
                and nat[3] is self.code_map and nat[4] is io
                and (io is None or (nat[5] is io.regs and nat[6] == (io.on_dac is None, io.observed)))
                and nat[9] is self.pending):
            return nat[7], nat[8]
        N = _N
        st = np.zeros(N.NSTATE, np.int64)
        if io is not None:
            regs = io.regs
            sio_r, sio_w = io.native_offsets()
            st[N.MMIO] = mmio[0]
        else:
            regs = np.zeros((1, 1), np.int64)
            sio_r = sio_w = np.zeros(256, np.uint8)
            st[N.MMIO] = -1
        u8 = np.uint8
        pend = self.pending
        if pend is None:                     # (a bare core: nothing pending, no physics)
            pend = np.zeros(_N.P_HEAD, np.int64)
            pend[_N.P_PHYSICS] = _N.NO_PHYSICS
        arrays = (np.frombuffer(self.mem, u8), np.frombuffer(self.rk, u8), np.frombuffer(self.wk, u8),
                  np.frombuffer(self.code_map, u8), regs, sio_r, sio_w, pend)
        self._nat = (self.mem, self.rk, self.wk, self.code_map, io, io.regs if io is not None else None,
                     None if io is None else (io.on_dac is None, io.observed), st, arrays, self.pending)
        return st, arrays

    def _run_native(self) -> None:
        """run() through the native loop, which does the reference's work
        between blocks itself (i8085_native's docstring); what it hands
        back -- an acknowledge it leaves to Python, an instruction it
        cannot run, the arm's physics due -- the reference's own code does."""
        N = _N
        BLEFT, BLO, BLEN, SHIELD, IRQ, HALTED_T, run = N.BLEFT, N.BLO, N.BLEN, N.SHIELD, N.IRQ, N.HALTED_T, N.run
        AT_LIMIT, AT_BOUNDARY, PHYSICS_DUE = N.AT_LIMIT, N.AT_BOUNDARY, N.PHYSICS_DUE
        if self.t >= self.limit:
            return
        if self._edge_due():
            self._edges()
        if (self.halted and not self.ei_pending and self._pending() is None
                and self._wake_limit() >= self.limit):
            self.halted_t += self.limit - self.t      # (the wait, without entering the loop)
            self.t = self.limit
            return
        st, arrays = self._native_arrays()
        st[BLEFT] = 0
        ack_python, edge_python, shield = int(self.on_ack is not None), int(self.on_edge is not None), 0
        RISE, FALL, RISEN = N.RISE, N.FALL, N.RISEN
        pins = self.pins
        while True:
            # (in the order of the state array's slots: i8085_native.REGS; then
            # IRQ .. WATCH_SP in one write, and everything back in one read --
            # each numpy element access is ~0.1 us, and this runs ~80,000
            # times in the demo)
            st[:BLEFT] = (self.a, self.f, self.b, self.c, self.d, self.e, self.h, self.l, self.sp, self.pc,
                          self.t, self.icount, self.limit, self.ie, self.halted, self.ei_pending)
            st[IRQ:N.NSTATE] = (
                (self.r75 and N.IRQ_R75) | (pins["rst65"] and N.IRQ_RST65) | (pins["rst55"] and N.IRQ_RST55)
                | (pins["intr"] and N.IRQ_INTR) | (self._trap_latch and pins["trap"] and N.IRQ_TRAP),
                self.masks, ack_python, 0, shield, self.rise_at, self.rise_period, self.fall_at, edge_python, 0,
                self.watch_pc, self.watch_sp)
            why = run(st, *arrays)
            v = st.tolist()
            (self.a, self.f, self.b, self.c, self.d, self.e, self.h, self.l, self.sp, self.pc, self.t,
             self.icount, _, ie, halted, ei_pending) = v[:BLEFT]
            self.ie, self.halted, self.ei_pending = ie != 0, halted != 0, ei_pending != 0
            self.r75 = bool(v[IRQ] & N.IRQ_R75)
            self.halted_t += v[HALTED_T]
            self.rise_at, self.fall_at, shield = v[RISE], v[FALL], v[SHIELD]
            if v[RISEN]:
                pins["rst75"] = True
            if why == AT_LIMIT:
                if self.on_edge is not None and self.t >= self.fall_at:
                    self._edges(falls_only=True)
                return
            if why == AT_BOUNDARY:
                # An acknowledge the loop leaves to Python (TRAP, INTR, an
                # observer, a slow stack), a watched edge or return: the
                # reference's boundary, as often as it takes.
                while True:
                    if self.watch_pc >= 0:
                        self._watched()
                    if self.t >= self.limit:
                        if self.on_edge is not None and self.t >= self.fall_at:
                            self._edges(falls_only=True)
                        return
                    if self._edge_due():
                        self._edges()
                    between = self._between_blocks()
                    if between is _HALTED:
                        return
                    if between is None:
                        break
            elif why == PHYSICS_DUE:
                # The arm brought up to this instruction's start (as the
                # board's slow path does for the reference core), then on.
                self.on_physics(self.t * int(self.pending[N.P_TPC]))
            else:
                # NEEDS_PYTHON: this one instruction by the reference; the
                # native block goes on after it (no interrupt looked at in
                # between, as in the reference's block) unless it changed
                # the block's own bytes.
                lo, ln = v[BLO], v[BLEN]
                before = self._span(lo, ln)
                self._exec(self._single(self.pc))
                st[BLEFT] -= 1
                if shield:
                    shield = 0                 # (EI's shielded instruction)
                    self.ie = True
                if st[BLEFT] and self._span(lo, ln) != before:
                    st[BLEFT] = 0

    def step(self) -> None:
        """Exactly one instruction (or one interrupt acknowledge)."""
        if self._edge_due():
            self._edges()
        if self.ei_pending:
            self.ei_pending = False
            self._exec(self._single(self.pc))
            self.ie = True
            if self.watch_pc >= 0:
                self._watched()
            return
        which = self._pending()
        if which is not None:
            self._take(which)
            return
        if not self.halted:
            self._exec(self._single(self.pc))
            if self.on_block is not None:
                self.on_block()
            if self.watch_pc >= 0:
                self._watched()





# (last: the native loop takes its tables from this module)
from . import i8085_native as _N  # noqa: E402
