"""The servo board: 8085A, 8155, EPROM, RAM, the dual-port RAM and the
servo I/O block, built from `board.SERVO_MEMORY` / `SERVO_PORTS`.

The 8085's whole address space is one bytearray; the dual-port RAM is a
window of it (8000h-87FFh) that the main board maps at E0000h, so both
CPUs see one memory.  Pages the core cannot touch directly -- the EPROM
(writes), the servo I/O block and the holes of the map -- go through
`_read` / `_write`, which report what nothing decodes.
"""
from __future__ import annotations

from . import board as B
from .bus import BusFault, PortBus
from .chips.i8155 import I8155
from .chips.servo_io import ServoIO
from .cpu.i8085 import I8085


class ServoCPU:
    """The 8085 core as the machine's scheduler sees a CPU."""

    name = "i8085"

    def __init__(self, clock, domain, core: I8085):
        self.clock = clock
        self.tpc = domain.ticks
        self.core = core
        self.stopped = None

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
        rung at its time), and the 8085 must stop there to see it."""
        self.core.run(-(-min(horizon, self.clock.horizon) // self.tpc))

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

    # --- the core's slow paths ----------------------------------------------
    def _read(self, addr, t):
        if self._kind[addr >> 8] == "mmio":
            # Reads of the I/O block schedule nothing: no need to re-check the horizon.
            self.clock.now = t * self.cpu.tpc
            return self.io.read(addr & 0xFF)
        self._fault("unmapped-memory", addr, "read; nothing is mapped here")
        return 0xFF

    def _write(self, addr, value, t):
        kind = self._kind[addr >> 8]
        if kind == "mmio":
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
        return bytes(self.dpram[offset:offset + size])
