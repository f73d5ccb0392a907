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

Time, not events: what TIMER OUT drives takes only its rising edges (the
8085's RST 7.5 latches them; RIM reports the latch, not the pin).  On the
board (`announce_rises_to`: OUT wired to the 8085's RST 7.5, an
EdgeTaker of emulator/wiring.py) a continuous count announces its rises to
the input, which latches each at the first instruction boundary at or
after it, cutting its blocks there as at a limit (I8085.rise_at) -- where
the rise's event would have ended the run
-- and the status latch, the count and OUT's level are worked out from
the time when read or changed.  Otherwise (a single count, a stop after
TC, a new count waiting, no core) each terminal count is a clock event,
and the fall is carried out when it next matters: just before the rise,
or before a command that sets OUT high.  An instrument that watches the
line (`watch_edges`: the probe) gets both edges at their times: through
the core's on_edge when handed, else as events.
Strobed (ALT 3/4) port C modes are not wired on this board.
"""
from __future__ import annotations

from ..wiring import PortPins, port_inputs


class I8155ModeError(ValueError):
    pass


class I8155(PortPins):
    PART = "8155"
    OUTPUTS = {"timer_out": "on_timer_out"}
    # Every port pin can be driven from outside: PA0-PA7, PB0-PB7, PC0-PC5.
    INPUTS = port_inputs({"A": 8, "B": 8, "C": 6})
    REGISTERS = ("command", "port A", "port B", "port C", "timer low", "timer high")
    SNAPSHOT_SKIP = ("edges_as_events", "_taker")    # (the instruments' choice; the wiring)
    SNAPSHOT_EVENTS = ("_edge",)

    def __init__(self, clock, tpc: int, name: str = "i8155"):
        self.name = name
        self.clock = clock
        self.tpc = tpc                 # master ticks per TIMER IN clock
        self.on_timer_out = None       # callback(level)
        self.edges_as_events = False   # both of TIMER OUT's edges seen at their times (an instrument watches it)
        self._taker = None             # the input OUT drives, when it takes announced rises (wiring.EdgeTaker)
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
        self._handed = False           # the rises handed to the core (and no events)
        if self._taker is not None:
            self._taker.withdraw()
        self._tc_seen = 0              # handed: terminal counts since the start the status has taken in

    # --- time -----------------------------------------------------------
    def _clk(self) -> int:
        return self.clock.now // self.tpc

    # --- registers ------------------------------------------------------
    def register_name(self, offset: int, direction: str, value: int) -> str:
        if offset == 0 and direction == "r":
            return "status"
        return self.REGISTERS[offset]

    def read(self, offset: int) -> int:
        self._sync_handed()
        if offset == 0:
            return self.read_status()
        if offset in (1, 2, 3):
            return self.read_port("ABC"[offset - 1])
        v = self.current_count()
        if offset == 4:
            return v & 0xFF
        return ((v >> 8) & 0x3F) | (self.mode << 6)

    def write(self, offset: int, value: int) -> None:
        self._sync_handed()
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
            mode, self.mode = self.mode, value >> 6
            if self._handed and self.mode != mode:
                self._unhand()                       # (the running count's edges from its new mode)
                self._reschedule()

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
        if tm:
            self._unhand()                           # (what the core held, settled: OUT's level as it is now)
        if tm in (1, 3):
            self._settle()                           # (a fall due by now first: the rise after it is an edge)
        if tm == 1:                                  # stop now
            self._running = False
            self._set_out(True)
            self._reschedule()
        elif tm == 2:                                # stop after terminal count
            if self._running:
                self._stop_at_tc = True
            self._reschedule()
        elif tm == 3:                                # start (again)
            n = self.count_reg & 0x3FFF
            if n < 2:
                raise I8155ModeError(f"{self.name}: timer count {n} is below the minimum of 2")
            if self._running:
                self._pending_start = True           # the new count starts after this TC
                self._reschedule()
            else:
                self._begin(n)

    def _begin(self, n: int) -> None:
        self._n = n
        self._start = self._clk() + 1
        self._tc_seen = 0
        self._fall_at = None                         # (the new count's own edges from here)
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
        self._settle()                               # (a fall carried out late that is due: not lost)
        self._fall_at = None
        if (self._taker is not None and self._running and self.mode in (1, 3) and not self._stop_at_tc
                and not self._pending_start):
            self._hand()
            return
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
        """Both edges at their times (or only the rises): what an instrument
        of the line asks for."""
        self._unhand()
        self._settle()
        self.edges_as_events = bool(on)
        if self._taker is not None:
            self._taker.watch(self._taken_edge if on else None)
        if self._running:
            self._reschedule()

    # --- the rises announced to the input OUT drives --------------------
    def announce_rises_to(self, taker) -> None:
        """OUT drives an input that takes announced edges (the board's
        wiring: the 8085's RST 7.5): a continuous count's rises go to it."""
        self._unhand()
        self._taker = taker
        taker.watch(self._taken_edge if self.edges_as_events else None)
        if self._running:
            self._reschedule()

    def _level_at(self, clk: int) -> bool:
        """OUT of the running count at clock index clk (high before it starts)."""
        e = clk - self._start
        if e < 0:
            return True
        pos = e % self._n
        if self.mode in (0, 1):
            return pos < self._half()
        return pos != self._n - 1

    def _hand(self) -> None:
        """The next rise (terminal count), the period and the next fall,
        announced to the input; no event."""
        clk, n, start = self._clk(), self._n, self._start
        k = max(clk - start, 0) // n
        rise = start + (k + 1) * n
        fall = start + k * n + (self._half() if self.mode in (0, 1) else n - 1)
        if fall <= clk:
            fall += n                                # (this period's fall is behind: OUT already low)
        self._taker.announce(rise, n, fall)
        self._handed = True

    def _sync_handed(self) -> None:
        """The status latch as the terminal counts since the start leave it."""
        if not self._handed:
            return
        e = self._clk() - self._start
        k = e // self._n if e >= 0 else 0
        if k > self._tc_seen:
            self._tc_seen = k
            self.timer_status = True

    def _unhand(self) -> None:
        """Take the count back from the input: the status, and OUT's level
        as it stands now onto the line (a fall not yet carried out, now)."""
        if not self._handed:
            return
        self._sync_handed()
        self._handed = False
        taker = self._taker
        taker.withdraw()
        level = self._level_at(self._clk())
        if not level and taker.level():
            self.out = True
            self._set_out(False)                     # (the fall the core left for later: now)
        self.out = level

    def _taken_edge(self, level: bool, at: int) -> None:
        """An announced edge the input reached, watched: onto the line at its time."""
        clock = self.clock
        now = clock.now
        clock.now = at * self.tpc
        try:
            self._set_out(level)
        finally:
            clock.now = now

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
