"""Build the controller from the board description and run it.

The machine owns the master clock and hands out time in quanta: every CPU
runs up to the horizon (the next event or the quantum's end, whichever is
first), then the events due by then fire in time order.  Devices are wired
to each other only here (`wire`), by the netlist of the board description:
`board.MAIN_IRQS`, `SERVO_INTERRUPTS` and `WIRES`.
"""
from __future__ import annotations

from . import board as B
from .bus import BusFault, PortBus
from .chips.doorbell import Doorbell
from .chips.estop import EStop
from .wiring import PinError
from .chips.i8251 import I8251
from .chips.i8253 import I8253
from .chips.i8255 import I8255
from .chips.i8259 import I8259
from .chips.nvram import NVRAM
from .chips.parity import RAMParity
from .clock import MASTER_HZ, Clock
from .inputs import Inputs
from .inject import Injector
from .pendant import Pendant
from .cpu.i8086 import I8086
from .symbols import SymbolMap

# The longest any CPU runs unsynchronised: 1 ms, with both boards too (the
# quanta end on a grid of that length, or sooner at an event).
# Signals between the boards are events at the sender's time; the dual-port
# RAM is seen by both CPUs in the order of their accesses whatever the
# quantum (emulator/servoboard.py: the 8086 runs first, a read of its brings
# the 8085 up to its time, a write of its lands when the 8085 gets there).
# What the quantum still bounds: an IRQ3 the 8085 raises while the 8086 runs
# without reading the dual-port RAM is taken at the quantum's end.
QUANTUM = MASTER_HZ // 1000
# ... except while the servo board may be answering the main board: from a
# line raised towards it (the doorbell) until one comes back (IRQ3), or for
# ANSWER_WINDOW at most, the quanta are this short -- the answer's IRQ3 is
# taken at most this late when the 8086 runs without reading the dual-port
# RAM meanwhile.
ANSWER_QUANTUM = MASTER_HZ // 50000
ANSWER_WINDOW = MASTER_HZ // 500
# ... and while the 8086 sleeps in HLT with nothing to take (the 8085 then
# runs first, so an IRQ3 it raises pulls the horizon in and wakes the 8086
# at its time; everything else that wakes it is an event), quanta of up to
# 10 ms: between two of them only the host looks in (a script's next step,
# whose waits are clock events of their own, a --save-state --at).
HALTED_QUANTUM = MASTER_HZ // 100


class MainBoard:
    """The 8086 board: CPU, memories, and the chips of board.md."""

    SNAPSHOT_SKIP = ("rom", "rom2", "_image")   # (the EPROMs are the image's: a state file cannot change them)

    def __init__(self, clock: Clock, rom: bytes, nvram_path: str | None = None,
                 symbols: SymbolMap | None = None, dpram=None, nvram_read_only: bool = False):
        self.clock = clock
        self.symbols = symbols or SymbolMap()
        self.faults: list[BusFault] = []
        sizes = {r.name: r.size for r in B.MAIN_MEMORY}
        self.ram = bytearray(sizes["ram"])
        self.nvram = NVRAM(sizes["nvram"], nvram_path, read_only=nvram_read_only)
        self.dpram = dpram if dpram is not None else bytearray(sizes["dpram"])
        # One bank (64 KB: bank 2's socket reads FFh, erased) or both (128 KB,
        # bank 2 first: romimage.py).
        if len(rom) not in (sizes["rom"], sizes["rom"] + sizes["rom2"]):
            raise ValueError(f"ROM image is {len(rom)} bytes; the EPROMs hold {sizes['rom']} (bank 1) "
                             f"or {sizes['rom'] + sizes['rom2']} (both banks)")
        self.rom = bytearray(rom[-sizes["rom"]:])
        self.rom2 = bytearray(rom[:sizes["rom2"]]) if len(rom) > sizes["rom"] else bytearray(b"\xff" * sizes["rom2"])
        self._image = bytes(self.rom) if self.rom2.count(0xFF) == len(self.rom2) else bytes(self.rom2 + self.rom)

        self.pic = I8259("pic")
        self.pit = I8253(clock, B.PIT_CLK.ticks, "pit")
        # A PIT output that only the 8259A's inputs take (board.MAIN_IRQS)
        # matters only by its rises while they are edge-triggered: its falls
        # may be carried out late (chips/i8253.py).
        drives = {}
        for src, dst in [(irq.pin, f"pic.IR{irq.n}") for irq in B.MAIN_IRQS] + list(B.WIRES):
            drives.setdefault(src, []).append(dst)
        for k, counter in enumerate(self.pit.counters):
            if drives.get(f"pit.out{k}") and all(d.startswith("pic.IR") for d in drives[f"pit.out{k}"]):
                counter.late_falls = lambda: not self.pic.level_triggered
        self.console = I8251(clock, self.pit.counters[1].period_ticks, "console")
        self.pendant = I8251(clock, self.pit.counters[2].period_ticks, "pendant")
        self.ppi = I8255("ppi")
        self.ppi.set_input("C", 0xE0)                   # PC6-7 unconnected (PC4: the E-stop chain, PC5 the battery)
        self.ppi.set_input("A", 0x00)                   # the external inputs: nothing on
        self.doorbell = Doorbell("doorbell")
        self.estop = EStop("estop")
        self.parity = RAMParity("parity")     # revision B: the static RAM's parity, to NMI
        devices = {"pic": self.pic, "pit": self.pit, "ppi": self.ppi, "console": self.console,
                   "pendant": self.pendant, "doorbell": self.doorbell}
        self.bus = PortBus(B.MAIN_PORTS, devices)
        self.bus.on_fault = self._fault

        buffers = {"ram": self.ram, "nvram": self.nvram.data, "dpram": self.dpram, "rom": self.rom,
                   "rom2": self.rom2}
        self.cpu = I8086(clock, B.CPU8086, B.MAIN_MEMORY, buffers, self.bus)
        self.cpu.intr_source = self.pic                 # the INTA cycles' answer
        self.cpu.on_fault = self._fault
        self.parity.watch = self.cpu.watch_byte
        self.devices = {**devices, "estop": self.estop, "nvram": self.nvram, "parity": self.parity, "i8086": self.cpu}
        assert set(self.devices) == set(B.MAIN_DEVICES), set(self.devices) ^ set(B.MAIN_DEVICES)

    def image(self) -> bytes:
        """The EPROM image as loaded: bank 1, or both banks (bank 2 first)
        when bank 2 holds anything (what a state file or a recording is
        tied to) -- as it was given, before a debugger's patch or a bit
        flipped on purpose changed the parts' bytes."""
        return self._image

    def _fault(self, kind: str, where: int, detail: str = "") -> None:
        cs, ip = self.cpu.cs_ip if hasattr(self, "cpu") else (0, 0)
        cycle = self.cpu.now_cycles() if hasattr(self, "cpu") else 0
        self.faults.append(BusFault(kind, where, cs, ip, cycle, detail))

    # --- host access to emulated memory, by symbol ---------------------------
    def cell(self, addr: int, size: int = 1) -> tuple:
        """(buffer, offset) holding linear `addr`..+size: read as often as
        wanted, cheaply (the buffers stay the same objects for the board's
        life; a snapshot's restore refills them in place)."""
        for r, buf in ((B.region("ram"), self.ram), (B.region("nvram"), self.nvram.data),
                       (B.region("dpram"), self.dpram), (B.region("rom"), self.rom),
                       (B.region("rom2"), self.rom2)):
            if r.base <= addr and addr + size <= r.end:
                return buf, addr - r.base
        raise ValueError(f"{addr:05X}h+{size} is not inside one memory region")

    def read_linear(self, addr: int, size: int) -> bytes:
        buf, at = self.cell(addr, size)
        return bytes(buf[at:at + size])

    def read_symbol(self, name: str, size: int | None = None) -> bytes:
        return self.read_linear(self.symbols.linear(name), size or self.symbols.size(name))

    def power_off(self, whole_only: bool = False) -> None:
        """The NVRAM file written (`whole_only`: as the store was at the last
        prompt, for an exit in the middle of a command) and released."""
        self.nvram.save(whole_only)
        self.nvram.close()


class Crossing:
    """A line from one board to the other: a level the sender drives
    reaches the receiver as an event at the sender's time (an object, so
    that a pending one is named in a snapshot)."""

    SNAPSHOT_EVENTS = ("deliver",)

    def __init__(self, clock, sink, to_servo: bool = False):
        self.clock = clock
        self.sink = sink
        self.to_servo = to_servo      # main board -> servo board (else the other way)
        self.on_cross = None          # callback(crossing): the machine's (Machine._crossed)

    def __call__(self, level) -> None:
        self.clock.schedule(self.clock.now, self.deliver, level)
        if self.on_cross is not None:
            self.on_cross(self)

    def deliver(self, level) -> None:
        self.sink(level)


def wire(clock, main: dict, servo: dict | None, crossings: list | None = None) -> list:
    """Connect every line of the netlist between the boards' devices (name ->
    device); a line that crosses between the boards becomes an event at the
    sender's time.  With the servo board left out, its lines are left out
    too; any other name the devices do not have is an error.  Returns the
    (output, input) pairs wired."""
    board_of = {n: "main" for n in B.MAIN_DEVICES} | {n: "servo" for n in B.SERVO_DEVICES}
    board_of |= {n: "world" for n in B.EXTERNAL_DEVICES if n not in board_of}
    devices = {**main, **(servo or {})}
    done = []
    for src, dst in Machine.netlist():
        ends = []
        for end in (src, dst):
            dev, dot, line = end.partition(".")
            if not dot or dev not in board_of:
                raise PinError(f"board netlist: {end!r} names no device of either board "
                               f"(devices: {', '.join(sorted(board_of))})")
            ends.append((dev, line))
        (sdev, sline), (ddev, dline) = ends
        if sdev not in devices or ddev not in devices:
            continue                             # the servo board is left out
        sink = devices[ddev].input(dline)
        if board_of[sdev] != board_of[ddev] and not {sdev, ddev} & set(B.EXTERNAL_DEVICES):
            sink = Crossing(clock, sink, board_of[sdev] == "main")   # across the boards: at the sender's time
            if crossings is not None:
                crossings.append(sink)
        devices[sdev].connect(sline, sink)
        done.append((src, dst))
    return done


class FaultList(list):
    """The machine's fault list, telling a watcher of each fault as it is
    recorded (while the CPU that made it is still at it: --strict,
    emulator/strict.py)."""

    def __init__(self):
        super().__init__()
        self.on_append = None

    def append(self, fault) -> None:
        super().append(fault)
        if self.on_append is not None:
            self.on_append(fault)


class Machine:
    """The whole controller on one master clock: the main board, and the
    servo board when a servo ROM is given."""

    SNAPSHOT_SKIP = ("probe", "breaking",
                     "_resume")   # the run's instruments (a snapshot's root of their own); a debugger's stop

    def __init__(self, rom: bytes, nvram_path: str | None = None, symbols: SymbolMap | None = None,
                 servo_rom: bytes | None = None, quantum: int | None = None, arm=None,
                 nvram_read_only: bool = False):
        """`arm`: a sim.arm.Arm to connect to the servo board's I/O block."""
        self.clock = Clock()
        self.servo = None
        self.bridge = None
        dpram = None
        faults = FaultList()              # (one list for both boards; --strict watches it)
        if servo_rom is not None:
            from .servoboard import ServoBoard
            self.servo = ServoBoard(self.clock, servo_rom, faults)
            dpram = self.servo.dpram
        self.main = MainBoard(self.clock, rom, nvram_path, symbols, dpram=dpram, nvram_read_only=nvram_read_only)
        self.main.faults = faults
        if self.servo is not None:
            self.main.cpu.dpram_peer = self.servo
        self.cell = None
        world = {}
        if arm is not None:
            if self.servo is None:
                raise ValueError("the arm needs the servo board (give a servo ROM)")
            from scara86.sim.bridge import ServoBridge
            from scara86.sim.cell import WorkCell
            self.bridge = ServoBridge(self.clock, self.servo.io, arm, drives=arm.drives)
            self.cell = WorkCell(arm)              # its part sensor on an external input
            self.bridge.attach_cell(self.cell)
            world["cell"] = self.cell
            # The physics is run when its state is needed (ServoBridge.catch_up):
            # by the 8085 at the I/O block (its native loop watches the next
            # step's tick), before an event, and when the 8086 reads the part
            # sensor's port -- the 8085 brought up to that time first, since
            # its outputs drive the arm.
            from .cpu.i8085_native import P_PHYSICS, P_STEP_CTX, P_STEP_FN
            self.servo.physics = self.bridge
            self.servo.core.on_physics = self.bridge.catch_up
            self.bridge.watch = (self.servo.pending, P_PHYSICS)
            self.servo.pending[P_STEP_FN], self.servo.pending[P_STEP_CTX] = self.bridge.native_steps()
            self.bridge.publish_next()
            self.main.ppi.before_read = self._world_now
        self.cpus = [self.main.cpu]
        if self.servo is not None:
            self.cpus.append(self.servo.cpu)
        self.crossings = []
        self.wiring = wire(self.clock, {**self.main.devices, **world}, self.servo.devices if self.servo else None,
                           self.crossings)
        self.answer_until = None   # master tick: the short quanta of an answer awaited, until then
        for c in self.crossings:
            c.on_cross = self._crossed
        self.main.estop.publish()                  # the chain's level onto its lines at power-on
        self.main.nvram.publish()                  # and the battery's
        # Every input from outside, through one place (recording, replay).
        self.inputs = Inputs(self)
        # Faults made on purpose (emulator/inject.py): one of those inputs.
        self.inject = Injector(self)
        # The pendant plugged into the second serial line (emulator/pendant.py).
        self.pendant = Pendant(self.clock, self.main.pendant, send=self.inputs.pendant)
        self.quantum = quantum or QUANTUM
        self.halted_quantum = max(self.quantum, HALTED_QUANTUM)
        # A halted 8086 with nothing to take does nothing until an event
        # wakes it, so the 8085 may run first: an IRQ3 it raises then pulls
        # the horizon in, and the 8086 takes it at the 8085's time, not at
        # the quantum's end.  Otherwise the 8086 runs first, and a doorbell
        # it rings stops the 8085 at the ring's time.
        self._servo_first = self.cpus[::-1]
        self.probe = None          # emulator.probe.Probe, while instruments are attached
        self.breaking = False      # a debugger stopped a CPU inside the quantum under way
        self._resume = None        # (horizon, start, CPUs still to run) of that quantum

    def _crossed(self, crossing) -> None:
        """A line between the boards changed: towards the servo board, an
        answer may follow (short quanta); back, it came."""
        self.answer_until = self.clock.now + ANSWER_WINDOW if crossing.to_servo else None

    def _world_now(self) -> None:
        """The 8086 reads a port the work cell drives, at the clock's time
        (its IN set it): the 8085 and the physics brought up to then (not
        past the horizon: an event due there comes first)."""
        tick = min(self.clock.now, self.clock.horizon)
        self.servo.sync_to(tick)
        self.bridge.catch_up(tick)

    @property
    def faults(self):
        return self.main.faults

    @staticmethod
    def netlist() -> list:
        """Every (output line, input line) of the board description."""
        nets = [(irq.pin, f"pic.IR{irq.n}") for irq in B.MAIN_IRQS]
        nets += [(src, f"i8085.{pin}") for pin, src in B.SERVO_INTERRUPTS.items() if src]
        return nets + list(B.WIRES)

    def cycles(self) -> dict:
        out = {"i8086": self.main.cpu.cycles}
        if self.servo is not None:
            out["i8085"] = self.servo.cpu.cycles
        return out

    def run(self, until: int, stop=None) -> None:
        """Advance the machine to master tick `until`, or until `stop()` is true
        (checked after every quantum and event).  A debugger's stop
        (`self.breaking`) returns in the middle of a quantum, with the CPU
        that stopped where it stands; the next run finishes that quantum
        first, so a run that stops and goes on is the run that never stopped."""
        clock = self.clock
        while clock.now < until or self._resume is not None:
            if self._resume is not None:
                horizon, start, cpus, pulled_in = self._resume
                self._resume = None
            else:
                nxt = clock.next_time()
                cpus = self.cpus
                quantum = self.quantum
                if self.answer_until is not None:
                    if clock.now >= self.answer_until:
                        self.answer_until = None
                    else:
                        quantum = min(quantum, ANSWER_QUANTUM)
                if self.servo is not None and self.main.cpu.halted and not (self.main.cpu.intr or self.main.cpu.nmi):
                    # The halted 8086 touches nothing until an event wakes it:
                    # the 8085 runs first, to the next event (or a main-board
                    # quantum), and no dual-port RAM order is at stake.
                    cpus = self._servo_first
                    quantum = self.halted_quantum
                horizon = min(until, (clock.now // quantum + 1) * quantum)   # (on the quanta's grid)
                if nxt is not None and nxt < horizon:
                    horizon = nxt
                start = clock.now
                pulled_in = horizon
            clock.horizon = pulled_in
            for k, cpu in enumerate(cpus):
                clock.now = start
                cpu.run_until(horizon)
                if self.breaking:
                    # (clock.horizon as the CPUs left it: an event one of them
                    # scheduled may have pulled it in)
                    self.breaking = False
                    self._resume = (horizon, start, cpus[k:], clock.horizon)
                    return
            clock.now = start
            clock.fire_due(clock.horizon)
            if self.probe is not None:
                # (a CPU held before a block that crosses the horizon is behind
                # the clock: its records from there on are still to come)
                self.probe.flush(min(clock.now, *(cpu.time for cpu in self.cpus)))
            if stop is not None and stop():
                return

    def run_seconds(self, seconds: float, stop=None) -> None:
        self.run(self.clock.now + int(seconds * MASTER_HZ), stop)

    def power_off(self, whole_only: bool = False) -> None:
        self.main.power_off(whole_only)
