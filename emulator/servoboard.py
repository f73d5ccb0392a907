"""The servo board: 8085A, 8155, EPROM, RAM, the dual-port RAM and the
servo I/O block, built from `board.SERVO_MEMORY` / `SERVO_PORTS`.

The 8085's whole address space is one bytearray; the dual-port RAM is a
window of it (8000h-87FFh) that the main board maps at E0000h, so both
CPUs see one memory.  Pages the core cannot touch directly -- the EPROM
(writes), the servo I/O block and the holes of the map -- go through
`_read` / `_write`, which report what nothing decodes.
"""
from __future__ import annotations

import numpy as np

from . import board as B
from .bus import BusFault, PortBus
from .chips.i8155 import I8155
from .chips.servo_io import ServoIO
from .cpu import i8085_native as N
from .cpu.i8085 import I8085

PENDING_MAX = 1 << 14            # main-board writes the dual-port RAM holds pending at most


class ServoCPU:
    """The 8085 core as the machine's scheduler sees a CPU."""

    name = "i8085"

    def __init__(self, clock, domain, core: I8085):
        self.clock = clock
        self.tpc = domain.ticks
        self.core = core
        self.stopped = None
        self.board = None            # the ServoBoard (its dual-port RAM's pending writes)
        # The HOLD input held high (a fault: emulator/inject.py): the 8085
        # stops at the end of its machine cycle and floats the bus; its clock
        # runs on, nothing is executed, no interrupt is taken.
        self.hold = False

    @property
    def cycles(self) -> int:
        return self.core.t

    @property
    def instructions(self) -> int:
        return self.core.icount

    @property
    def busy_cycles(self) -> int:
        """T-states not spent halted: the servo firmware's load."""
        return self.core.t - self.core.halted_t

    @property
    def halted(self) -> bool:
        return self.core.halted

    @property
    def time(self) -> int:
        return self.core.t * self.tpc

    def limit(self) -> int:
        return -(-self.clock.horizon // self.tpc)

    def run_until(self, horizon: int) -> None:
        """Run to the clock's horizon as it stands now: the CPU that ran
        before this one in the quantum may have pulled it in (a doorbell
        rung at its time), and the 8085 must stop there to see it.  The
        main board's dual-port RAM writes that are due by then land."""
        end = -(-min(horizon, self.clock.horizon) // self.tpc)
        if self.hold:
            if end > self.core.t:            # (held: its time passes as a halted CPU's, doing nothing)
                self.core.halted_t += end - self.core.t
                self.core.t = end
        else:
            self.core.run(end)
        if self.board is not None:
            self.board.land_due(self.core.t * self.tpc)

    def sync(self, t: int) -> None:
        """A device access at T-state t: the clock shows that time, and a
        device that scheduled something sooner shortens the run."""
        self.clock.now = t * self.tpc

    def after_access(self) -> None:
        if self.clock.horizon <= self.clock.now:
            return                       # no run under way on this clock (a bare board)
        lim = self.limit()
        if lim < self.core.limit:
            self.core.limit = lim


class ServoBoard:
    # (pending: saved by snapshot_extra, its pages' slow marks go with it;
    # rom: the image's -- a loaded state's memory gets the EPROM's bytes again)
    SNAPSHOT_SKIP = ("pending", "rom")

    def __init__(self, clock, rom: bytes, faults: list | None = None):
        self.clock = clock
        self.faults = faults if faults is not None else []
        self.mem = bytearray(0x10000)
        rom_r = B.region("rom", B.SERVO_MEMORY)
        if len(rom) != rom_r.size:
            raise ValueError(f"servo ROM image is {len(rom)} bytes; the EPROM holds {rom_r.size}")
        self.mem[:rom_r.size] = rom
        self.rom = bytes(rom)                     # (as loaded: what a recording names)
        dp = B.region("dpram", B.SERVO_MEMORY)
        self.dpram = memoryview(self.mem)[dp.base:dp.end]
        self.io = ServoIO()
        self.io.on_fault = lambda off, detail: self._fault("unmapped-memory", 0xC000 + off, detail)
        self.i8155 = I8155(clock, B.CPU8085.ticks)
        self.bus = PortBus(B.SERVO_PORTS, {"i8155": self.i8155})
        self.bus.on_fault = self._fault

        self.core = I8085(self.mem, on_read=self._read, on_write=self._write,
                          on_in=self._in, on_out=self._out)
        self.cpu = ServoCPU(clock, B.CPU8085, self.core)
        if B.SERVO_INTERRUPTS.get("rst75") == "i8155.timer_out":
            self.i8155.announce_rises_to(self.core)  # (TIMER OUT -> RST 7.5: its rises latched by the core itself)
        self.cpu.board = self
        # The main board's writes into the dual-port RAM that this CPU has
        # not reached yet, in time order (the 8086 runs first in a quantum;
        # docs/dpram.md, "Between the boards"): i8085_native's layout.
        self.pending = np.zeros(N.P_HEAD + 3 * PENDING_MAX, np.int64)
        self.pending[N.P_TPC] = self.cpu.tpc
        self.pending[N.P_BASE] = dp.base
        self.pending[N.P_PAGES] = dp.size >> 8
        self.pending[N.P_PHYSICS] = N.NO_PHYSICS
        self.core.pending = self.pending
        self.physics = None          # sim.bridge.ServoBridge, when the arm is simulated (its catch_up)
        self._dp_pages = range(dp.base >> 8, dp.end >> 8)
        # Which pages the core may not touch directly.
        kinds = ["hole"] * 256
        for r in B.SERVO_MEMORY:
            for page in range(r.base >> 8, r.end >> 8):
                kinds[page] = r.kind
        self._kind = kinds
        for page, kind in enumerate(kinds):
            self.core.rk[page] = 0 if kind in ("rom", "ram", "dpram") else 1
            self.core.wk[page] = 0 if kind in ("ram", "dpram") else 1
        # The I/O block's registers that the core's native loop may touch in
        # place (ServoIO.native_offsets); everything else in its page comes here.
        sio = B.region("servo_io", B.SERVO_MEMORY)
        assert sio.size == 0x100, "the native loop takes the I/O block as one page"
        self.core.native_mmio = (sio.base >> 8, self.io)

        # The devices by the netlist's names (the machine wires them: board.SERVO_INTERRUPTS, WIRES).
        self.devices = {"i8155": self.i8155, "servo_io": self.io, "i8085": self.core}
        assert set(self.devices) == set(B.SERVO_DEVICES), set(self.devices) ^ set(B.SERVO_DEVICES)

    def _fault(self, kind, where, detail=""):
        self.faults.append(BusFault(kind, where, 0, self.core.pc, self.core.t, detail, cpu="i8085"))

    # --- the dual-port RAM between the boards ---------------------------
    # Every access of it is seen in time order by both CPUs, whatever the
    # quantum: the 8086 runs first, so a write of its is held here until
    # the 8085 reaches the write's time (the pages are marked for the 8085
    # meanwhile: i8085_native.PENDING_PAGE), and a read of its first brings
    # the 8085 up to the read's time (`main_read`).
    def main_write(self, tick: int, offset: int, data: bytes) -> None:
        """The 8086 writes `data` at `offset` (bytes into the dual-port RAM)
        at master tick `tick`."""
        p = self.pending
        first, end = int(p[N.P_FIRST]), int(p[N.P_END])
        if first == end and tick <= self.cpu.time:
            self.dpram[offset:offset + len(data)] = data     # (the 8085 is there already: a held 8086)
            return
        if end + len(data) > PENDING_MAX:
            self.land_due(tick)                          # (never in practice: 2 KB written twice in one quantum)
            first, end = int(p[N.P_FIRST]), int(p[N.P_END])
            if end + len(data) > PENDING_MAX:
                raise RuntimeError("dual-port RAM: more main-board writes pending than the list holds")
        if first == end:
            self._mark(N.PENDING_PAGE)
        for k, byte in enumerate(data):
            at = N.P_HEAD + 3 * (end + k)
            p[at], p[at + 1], p[at + 2] = tick, offset + k, byte
        p[N.P_END] = end + len(data)

    def main_read(self, tick: int, offset: int, size: int) -> bytes:
        """What the 8086 reads at `offset` at master tick `tick`: the 8085
        run first up to that time (never past the clock's horizon: an event
        due there comes first), then the memory with the 8086's own writes
        not landed yet on top."""
        self.sync_to(tick)
        return self._overlaid(offset, size)

    def sync_to(self, tick: int) -> None:
        """The 8085 run up to master tick `tick` (not past the clock's
        horizon), from inside the other CPU's run: what the main board reads
        then is what this board had done by then."""
        cpu = self.cpu
        target = min(tick, self.clock.horizon)
        if cpu.time < target and not self.core.breakpoints and cpu.stopped is None:
            now = self.clock.now
            cpu.run_until(target)
            self.clock.now = now

    def pending_writes(self) -> list:
        """The writes still held: [(master tick, offset, byte)], in time order."""
        p = self.pending
        return [tuple(int(v) for v in p[N.P_HEAD + 3 * k:N.P_HEAD + 3 * k + 3])
                for k in range(int(p[N.P_FIRST]), int(p[N.P_END]))]

    def snapshot_extra(self) -> list:
        return self.pending_writes()

    def snapshot_check(self, pending) -> None:
        room = (len(self.pending) - N.P_HEAD) // 3
        if not isinstance(pending, list) or len(pending) > room:
            raise ValueError(f"the held dual-port RAM writes are not a list of at most {room}")
        last = 0
        for w in pending:
            if (not isinstance(w, tuple) or len(w) != 3 or not all(type(v) is int for v in w)
                    or not (last <= w[0] and 0 <= w[1] < len(self.dpram) and 0 <= w[2] <= 0xFF)):
                raise ValueError(f"a held dual-port RAM write {w!r}: not (tick, offset, byte) in time order")
            last = w[0]

    def restore_extra(self, pending: list) -> None:
        rom_r = B.region("rom", B.SERVO_MEMORY)
        self.mem[:rom_r.size] = self.rom          # (whatever the state's memory said there)
        p = self.pending
        p[N.P_FIRST] = p[N.P_END] = 0
        for k, (tick, at, byte) in enumerate(pending):
            p[N.P_HEAD + 3 * k:N.P_HEAD + 3 * k + 3] = (tick, at, byte)
        p[N.P_END] = len(pending)
        self._mark(N.PENDING_PAGE if pending else 0)
        if self.physics is not None:
            self.physics.publish_next()                   # (the restored arm's next step)

    def land_due(self, tick: int) -> None:
        """The pending writes at or before master tick `tick` (an 8085
        T-state's) into the memory: the native loop's own landing
        (i8085_native._land), the pages unmarked once none is left."""
        p = self.pending
        if p[N.P_FIRST] != p[N.P_END]:
            u8 = np.uint8
            N._land(p, np.frombuffer(self.mem, u8), np.frombuffer(self.core.rk, u8),
                    np.frombuffer(self.core.wk, u8), tick // self.cpu.tpc)

    @property
    def traced(self) -> bool:
        """A probe reads every access of the dual-port RAM: its pages stay
        slow, and the pending writes land through its tap (the board's path)."""
        return bool(self.pending[N.P_TRACED])

    @traced.setter
    def traced(self, on: bool) -> None:
        self.pending[N.P_TRACED] = int(on)

    def _mark(self, kind: int) -> None:
        if self.traced:
            return
        for page in self._dp_pages:
            self.core.rk[page] = self.core.wk[page] = kind

    def dpram_read(self, addr: int, t: int) -> int:
        """The 8085's read of the dual-port RAM at T-state t (on the slow path)."""
        self.land_due(t * self.cpu.tpc)
        return self.mem[addr]

    def dpram_write(self, addr: int, value: int, t: int) -> None:
        self.land_due(t * self.cpu.tpc)
        self.mem[addr] = value

    # --- the core's slow paths ----------------------------------------------
    def _read(self, addr, t):
        kind = self._kind[addr >> 8]
        if kind == "dpram":
            return self.dpram_read(addr, t)
        if kind == "mmio":
            if self.physics is not None:
                self.physics.catch_up(t * self.cpu.tpc)
            # Reads of the I/O block schedule nothing: no need to re-check the horizon.
            self.clock.now = t * self.cpu.tpc
            return self.io.read(addr & 0xFF)
        self._fault("unmapped-memory", addr, "read; nothing is mapped here")
        return 0xFF

    def _write(self, addr, value, t):
        kind = self._kind[addr >> 8]
        if kind == "dpram":
            self.dpram_write(addr, value, t)
        elif kind == "mmio":
            if self.physics is not None:
                self.physics.catch_up(t * self.cpu.tpc)
            self.cpu.sync(t)
            self.io.write(addr & 0xFF, value)
            self.cpu.after_access()
        elif kind == "rom":
            self._fault("rom-write", addr, f"write of {value:02X}h dropped: EPROM")
        else:
            self._fault("unmapped-memory", addr, f"write of {value:02X}h; nothing is mapped here")

    def _in(self, port, t):
        self.cpu.sync(t)
        v = self.bus.read(port)
        self.cpu.after_access()
        return v

    def _out(self, port, value, t):
        self.cpu.sync(t)
        self.bus.write(port, value)
        self.cpu.after_access()

    def read_dpram(self, offset: int, size: int) -> bytes:
        """The host's view: the memory with the main board's held writes on
        top (they are made; only the 8085 has not reached them yet)."""
        return self._overlaid(offset, size)

    def _overlaid(self, offset: int, size: int) -> bytes:
        data = bytearray(self.dpram[offset:offset + size])
        p = self.pending
        for k in range(int(p[N.P_FIRST]), int(p[N.P_END])):
            at = int(p[N.P_HEAD + 3 * k + 1])
            if offset <= at < offset + size:
                data[at - offset] = int(p[N.P_HEAD + 3 * k + 2])
        return bytes(data)
