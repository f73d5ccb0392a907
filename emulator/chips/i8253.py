"""Intel 8253 programmable interval timer.

Behaviour from the Intel 8253 data sheet (order no. 231306): control word
(SC, RW, M, BCD), counter latch command, LSB/MSB read and write order, and
the six modes.  A new count is loaded into the counting element on the
first CLK after it is written; the counter decrements on every CLK after
that.  Counters are evaluated lazily from the master clock; only an OUT pin
that something listens to (the 8259A's IRQ0) gets scheduled edge events --
and only its rises, while what it drives takes rises only (`late_falls`:
the 8259A's edge-triggered input, on the board): a fall is carried out just
before the rise that follows it, or before a command that sets OUT, at its
own time on the clock (an instrument's record of it is held back until
then: `pending_fall_tick`).  An event fewer per period is a quantum fewer
for both boards.
GATE is tied high on this board: modes 1 and 5 start on `trigger_gate`.
"""
from __future__ import annotations

from ..wiring import Lines


def _from_bcd(v: int) -> int:
    return ((v >> 12) & 15) * 1000 + ((v >> 8) & 15) * 100 + ((v >> 4) & 15) * 10 + (v & 15)


def _to_bcd(v: int) -> int:
    v %= 10000
    return (v // 1000) << 12 | (v // 100 % 10) << 8 | (v // 10 % 10) << 4 | v % 10


class Counter:
    SNAPSHOT_EVENTS = ("_edge",)

    def __init__(self, pit: "I8253", index: int):
        self.pit = pit
        self.index = index
        self.on_out = None        # callback(level: bool) for the OUT pin
        self.mode = 0
        self.rw = 3               # 1 LSB only, 2 MSB only, 3 LSB then MSB
        self.bcd = False
        self.count = 0            # the count register as written
        self.n = 0                # effective initial count (0 -> 65536 / 10000)
        self.n_running = 0
        self.start = None         # clock index at which counting started
        self.out = True
        self._write_lsb_next = True
        self._read_lsb_next = True
        self._latch = None
        self._event = None
        self._fall_at = None      # clock index of a fall carried out late (not an event), or None
        self.late_falls = None    # callable: may falls be carried out late (what OUT drives takes only rises)?

    # --- time -----------------------------------------------------------
    def _clk(self) -> int:
        return self.pit.clock.now // self.pit.tpc

    def _elapsed(self, clk: int | None = None):
        if self.start is None:
            return None
        e = (self._clk() if clk is None else clk) - self.start
        return e if e >= 0 else None

    # --- programming ----------------------------------------------------
    def control(self, rw: int, mode: int, bcd: bool) -> None:
        self._settle()
        if rw == 0:
            if self._latch is None:
                self._latch = self.value()
                self._read_lsb_next = True
            return
        self.rw, self.mode, self.bcd = rw, mode, bcd
        self._write_lsb_next = True
        self._read_lsb_next = True
        self._latch = None
        self.start = None
        self._set_out(self.mode != 0)      # mode 0: OUT low after mode set; others high
        self._reschedule()

    def write(self, value: int) -> None:
        self._settle()
        if self.rw == 1:
            self.count = value
        elif self.rw == 2:
            self.count = value << 8
        elif self._write_lsb_next:
            self.count = (self.count & 0xFF00) | value
            self._write_lsb_next = False
            if self.mode == 0:             # writing the first byte stops a mode 0 count
                self.start = None
                self._set_out(False)
                self._reschedule()
            return
        else:
            self.count = (self.count & 0x00FF) | (value << 8)
            self._write_lsb_next = True
        self._load()

    def _load(self) -> None:
        n = _from_bcd(self.count) if self.bcd else self.count
        self.n = n or (10000 if self.bcd else 0x10000)
        if self.mode in (1, 5):
            return                          # waits for a GATE trigger
        if self.mode in (2, 3) and self.start is not None and self._elapsed() is not None:
            # A new count does not disturb the present period: it takes
            # effect at the next reload (data sheet, modes 2 and 3).
            old = self.n_running
            e = self._elapsed()
            self.start = self.start + (e // old + 1) * old
            self.n_running = self.n
            self._reschedule()
            return
        self.n_running = self.n
        if self.mode == 0:
            self._set_out(False)
        self.start = self._clk() + 1
        self._reschedule()

    def trigger_gate(self) -> None:
        self._settle()
        if self.mode in (1, 5) and self.n:
            self.start = self._clk() + 1
            if self.mode == 1:
                self._set_out(False)
            self._reschedule()

    # --- reading --------------------------------------------------------
    def value(self) -> int:
        e = self._elapsed()
        n = self.n
        if e is None or n == 0:
            v = self.count
            return v
        m = self.mode
        if m in (2,):
            v = n - (e % n)
        elif m == 3:
            p = e % n
            half = (n + 1) // 2
            v = (n - 2 * p) if p < half else (n - 2 * (p - half))
            v = max(v, 2) & ~1 if n > 1 else n
        else:
            v = (n - e) % (10000 if self.bcd else 0x10000)
        v &= 0xFFFF
        return _to_bcd(v) if self.bcd else v

    def read(self) -> int:
        v = self._latch if self._latch is not None else self.value()
        if self.rw == 1:
            self._latch = None
            return v & 0xFF
        if self.rw == 2:
            self._latch = None
            return v >> 8
        if self._read_lsb_next:
            self._read_lsb_next = False
            return v & 0xFF
        self._read_lsb_next = True
        self._latch = None
        return v >> 8

    def period_ticks(self):
        """Master ticks per OUT period in modes 2 and 3 (a baud clock), else None."""
        if self.mode in (2, 3) and self.n and self.start is not None:
            return self.n * self.pit.tpc
        return None

    # --- the OUT pin ----------------------------------------------------
    def out_level(self, clk: int | None = None) -> bool:
        e = self._elapsed(clk)
        if e is None:
            return self.out
        n, m = self.n, self.mode
        if m == 0:
            return e >= n
        if m == 1:
            return e >= n
        if m == 2:
            return (e % n) != n - 1
        if m == 3:
            return (e % n) < (n + 1) // 2
        if m in (4, 5):
            return e != n
        return True

    def _set_out(self, level: bool) -> None:
        if level != self.out:
            self.out = level
            if self.on_out:
                self.on_out(level)

    def _next_edge(self, clk: int | None = None):
        """Clock index of the next OUT change after now (or after clk), or None."""
        e = self._elapsed(clk)
        if self.start is None:
            return None
        n, m, s = self.n, self.mode, self.start
        if e is None:
            e = -1
        if m in (0, 1):
            return s + n if e < n else None
        if m in (4, 5):
            if e < n:
                return s + n
            if e == n:
                return s + n + 1
            return None
        if m == 2:
            k = e // n if e >= 0 else 0
            low = s + k * n + n - 1
            if e >= 0 and e >= k * n + n - 1:
                return s + (k + 1) * n      # back high at the reload
            return low
        if m == 3:
            if e < 0:
                return s + (n + 1) // 2
            k, p = divmod(e, n)
            half = (n + 1) // 2
            return s + k * n + (half if p < half else n)
        return None

    def _reschedule(self) -> None:
        if self.on_out is None:
            return
        clock = self.pit.clock
        clock.cancel(self._event)
        self._event = None
        self._settle()
        self._fall_at = None
        edge = self._next_edge()
        if (edge is not None and self.out and self.late_falls is not None and self.late_falls()
                and not self.out_level(edge)):
            after = self._next_edge(edge)
            if after is not None and self.out_level(after):
                self._fall_at, edge = edge, after        # (the fall carried out late; the event is the rise)
        if edge is not None:
            self._event = clock.schedule(edge * self.pit.tpc, self._edge)

    def _settle(self) -> None:
        """A fall carried out late that is due by now: carried out, at its time."""
        if self._fall_at is None or self._fall_at > self._clk():
            return
        clock = self.pit.clock
        now, clock.now = clock.now, self._fall_at * self.pit.tpc
        self._fall_at = None
        try:
            self._set_out(False)
        finally:
            clock.now = now

    def settle(self) -> None:
        """Every fall due by now carried out (a run's end, for its record)."""
        self._settle()

    def pending_fall_tick(self) -> int | None:
        """The master tick of a fall not yet carried out (records wait for it)."""
        return None if self._fall_at is None else self._fall_at * self.pit.tpc

    def _edge(self) -> None:
        self._event = None
        self._settle()
        self._set_out(self.out_level())
        self._reschedule()


class I8253(Lines):
    PART = "8253"
    OUTPUTS = {f"out{n}": f"counters.{n}.on_out" for n in range(3)}

    def __init__(self, clock, tpc: int, name: str = "pit"):
        self.name = name
        self.clock = clock
        self.tpc = tpc            # master ticks per counter clock
        self.counters = [Counter(self, i) for i in range(3)]

    @staticmethod
    def register_name(offset: int, direction: str, value: int) -> str:
        return "control word" if offset == 3 else f"counter {offset}"

    def read(self, offset: int) -> int:
        if offset == 3:
            return 0xFF           # the 8253 control register cannot be read
        return self.counters[offset].read()

    def write(self, offset: int, value: int) -> None:
        if offset == 3:
            self.write_control(value)
        else:
            self.counters[offset].write(value)

    def write_control(self, value: int) -> None:
        sc = value >> 6
        if sc == 3:
            return                # read-back exists only on the 8254
        self.counters[sc].control((value >> 4) & 3, (value >> 1) & 7 if (value >> 1) & 7 < 6 else (value >> 1) & 3,
                                  bool(value & 1))
