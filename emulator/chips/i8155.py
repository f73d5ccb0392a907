"""Intel 8155 RAM-I/O port-timer (the servo board's).

From the Intel 8155/8156 data sheet (order no. 230997): 256 bytes of
static RAM (plain memory in the 8085's address space, at 2000h-20FFh on
this board); registers at I/O ports base+0..5:

    +0 write: command (PA, PB direction; PC mode; IEA, IEB; TM1 TM2)
       read:  status (INTR A, ABF A, INTE A, INTR B, ABF B, INTE B, TIMER)
    +1, +2 ports A and B; +3 port C (6 bits)
    +4 timer count, low byte; +5 count high 6 bits and mode M2 M1

The 14-bit down counter is clocked by TIMER IN (here the 8085's CLK OUT).
Modes: 0 single square wave, 1 continuous square wave, 2 single pulse on
terminal count, 3 continuous pulses.  In the square-wave modes TIMER OUT
is high for the first half of the count (the larger half when odd) and low
for the rest; in the pulse modes it goes low for one clock at terminal
count.  Either way one rising edge per period reaches the 8085's RST 7.5.
The TIMER status bit latches terminal count and clears when status is read.

Only the rising edge (terminal count) is an event on the clock, unless
something watches the line itself (`edges_as_events`: the probe's trace
and VCD): the fall is carried out when it next matters -- just before the
rise, or before a command that sets OUT high (stop, start).  What TIMER OUT
drives takes only its rising edges (RST 7.5 latches them; RIM reports the
latch, not the pin), so the CPUs run the same; an event fewer per period
is a quantum fewer for both boards.
Strobed (ALT 3/4) port C modes are not wired on this board.
"""
from __future__ import annotations

from .lines import PortPins, port_inputs


class I8155ModeError(ValueError):
    pass


class I8155(PortPins):
    PART = "8155"
    OUTPUTS = {"timer_out": "on_timer_out"}
    # Every port pin can be driven from outside: PA0-PA7, PB0-PB7, PC0-PC5.
    INPUTS = port_inputs({"A": 8, "B": 8, "C": 6})
    REGISTERS = ("command", "port A", "port B", "port C", "timer low", "timer high")
    SNAPSHOT_SKIP = ("edges_as_events",)    # (the instruments' choice, not the chip's state)

    def __init__(self, clock, tpc: int, name: str = "i8155"):
        self.name = name
        self.clock = clock
        self.tpc = tpc                 # master ticks per TIMER IN clock
        self.on_timer_out = None       # callback(level)
        self.edges_as_events = False   # both of TIMER OUT's edges as events (an instrument watches it)
        self.on_port = None            # callback(port "A"/"B"/"C", value)
        self.pins = {"A": 0xFF, "B": 0xFF, "C": 0x3F}
        self.reset()

    def reset(self) -> None:
        self.command = 0               # RESET: ports are inputs, timer stopped
        self.latch = {"A": 0, "B": 0, "C": 0}
        self.count_reg = 0             # the 14-bit count as written
        self.mode = 0
        self.timer_status = False
        self.out = True
        self._running = False
        self._start = 0                # clock index at which the running count began
        self._n = 0
        self._stop_at_tc = False
        self._pending_start = False
        self._event = None
        self._fall_at = None           # clock index of a fall carried out late (not an event), or None

    # --- time -----------------------------------------------------------
    def _clk(self) -> int:
        return self.clock.now // self.tpc

    # --- registers ------------------------------------------------------
    def register_name(self, offset: int, direction: str, value: int) -> str:
        if offset == 0 and direction == "r":
            return "status"
        return self.REGISTERS[offset]

    def read(self, offset: int) -> int:
        if offset == 0:
            return self.read_status()
        if offset in (1, 2, 3):
            return self.read_port("ABC"[offset - 1])
        v = self.current_count()
        if offset == 4:
            return v & 0xFF
        return ((v >> 8) & 0x3F) | (self.mode << 6)

    def write(self, offset: int, value: int) -> None:
        if offset == 0:
            self.write_command(value)
        elif offset in (1, 2, 3):
            port = "ABC"[offset - 1]
            self.latch[port] = value & (0x3F if port == "C" else 0xFF)
            if self.on_port and self._is_output(port):
                self.on_port(port, self.latch[port])
        elif offset == 4:
            self.count_reg = (self.count_reg & 0x3F00) | value
        else:
            self.count_reg = (self.count_reg & 0xFF) | (value & 0x3F) << 8
            self.mode = value >> 6

    def _is_output(self, port: str) -> bool:
        c = self.command
        if port == "A":
            return bool(c & 1)
        if port == "B":
            return bool(c & 2)
        return (c >> 2) & 3 == 3

    def read_port(self, port: str) -> int:
        v = self.latch[port] if self._is_output(port) else self.pins[port]
        return v & (0x3F if port == "C" else 0xFF)

    def read_status(self) -> int:
        # INTE A / INTE B mirror IEA / IEB; the strobe bits stay 0 (not wired).
        v = (0x40 if self.timer_status else 0) | (0x04 if self.command & 0x10 else 0) | \
            (0x20 if self.command & 0x20 else 0)
        self.timer_status = False
        return v

    def write_command(self, value: int) -> None:
        pc_mode = (value >> 2) & 3
        if pc_mode in (1, 2):
            raise I8155ModeError(f"{self.name}: command {value:02X}h selects a strobed port C mode "
                                 "(ALT 3/4), which this board does not wire")
        self.command = value & 0x3F | (self.command & 0xC0)
        tm = value >> 6
        if tm in (1, 3):
            self._settle()                           # (a fall due by now first: the rise after it is an edge)
        if tm == 1:                                  # stop now
            self._running = False
            self._set_out(True)
            self._reschedule()
        elif tm == 2:                                # stop after terminal count
            if self._running:
                self._stop_at_tc = True
        elif tm == 3:                                # start (again)
            n = self.count_reg & 0x3FFF
            if n < 2:
                raise I8155ModeError(f"{self.name}: timer count {n} is below the minimum of 2")
            if self._running:
                self._pending_start = True           # the new count starts after this TC
            else:
                self._begin(n)

    def _begin(self, n: int) -> None:
        self._n = n
        self._start = self._clk() + 1
        self._running = True
        self._stop_at_tc = False
        self._pending_start = False
        self._set_out(True)
        self._reschedule()

    # --- counting -------------------------------------------------------
    def current_count(self) -> int:
        if not self._running:
            return self.count_reg & 0x3FFF
        e = self._clk() - self._start
        if e < 0:
            return self._n
        return self._n - (e % self._n)

    def _half(self):
        return (self._n + 1) // 2

    def _next_edge(self):
        """(clock index, new level, is terminal count) of the next OUT change."""
        if not self._running:
            return None
        e = self._clk() - self._start
        n = self._n
        k = max(e, 0) // n
        square = self.mode in (0, 1)
        if square:
            low_at = self._start + k * n + self._half()
            tc_at = self._start + (k + 1) * n
            if self._clk() < low_at:
                return low_at, False, False
            return tc_at, True, True
        low_at = self._start + k * n + n - 1           # the last count of the period
        tc_at = self._start + (k + 1) * n
        if self._clk() < low_at:
            return low_at, False, False
        return tc_at, True, True

    def _reschedule(self) -> None:
        self.clock.cancel(self._event)
        self._event = None
        self._fall_at = None
        nxt = self._next_edge()
        if nxt is not None:
            at, level, tc = nxt
            if not level and not self.edges_as_events:
                # The fall, carried out late; the event is the rise after it.
                self._fall_at = at
                n = self._n
                at, level, tc = self._start + ((at - self._start) // n + 1) * n, True, True
            self._event = self.clock.schedule(at * self.tpc, self._edge, level, tc)

    def _settle(self) -> None:
        """A fall carried out late that is due by now: carried out."""
        if self._fall_at is not None and self._fall_at <= self._clk():
            self._fall_at = None
            self._set_out(False)

    def watch_edges(self, on: bool) -> None:
        """Both edges as events (or only the rises): what an instrument of the
        line asks for."""
        self._settle()
        self.edges_as_events = bool(on)
        if self._running:
            self._reschedule()

    def _edge(self, level: bool, tc: bool) -> None:
        self._event = None
        self._settle()
        self._set_out(level)
        if tc:
            self.timer_status = True
            single = self.mode in (0, 2)
            if self._pending_start:
                self._begin(self.count_reg & 0x3FFF)
                return
            if single or self._stop_at_tc:
                self._running = False
                return
        self._reschedule()

    def _set_out(self, level: bool) -> None:
        if level != self.out:
            self.out = level
            if self.on_timer_out:
                self.on_timer_out(level)
