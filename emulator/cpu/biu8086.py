"""The 8086's bus interface unit, clock by clock: its 6-byte prefetch queue,
the code fetches it makes in the bus's free clocks, and the execution
unit's bus cycles that compete with them.

The data sheet's clocks assume the next instruction is already queued and
the bus free when the EU wants it.  On silicon a fetch in flight delays a
memory read, a jump waits for the fetch it suspends and then for its
target's first bytes, and an instruction that drains the queue waits for
the next one.  `BIU.execute` runs one instruction's EU program (built by
`emulator/cpu/eu8086.py`) against this unit and returns the clocks from
its first byte's read to the next instruction's, the span
testdata/sst8086 counts.  The unit keeps its state from one instruction to
the next, so a block of code runs through it in order (`BIU.flushed`: the
state after a jump).

Rules (the structure is the bus's; the clock constants are fitted to the
16,050 silicon vectors of testdata/sst8086, which give only each
instruction's total -- the value each rule's comment names is what those
totals select; docs/timing.md has the figures):
- A bus cycle is T1..T4, four clocks.  A code fetch moves a word from an
  even address (a byte from an odd one, after a jump there); it may start
  when the queue has room for it (two free bytes for a word).  Its bytes
  are in the queue from the clock after T4, one clock later when the EU
  read the queue in T4 (the queue is not written while it is read).
- A fetch from an idle BIU starts 2 clocks after the read that made room
  when that read was an instruction's first byte, 3 after a later byte
  (SingleStepTests/8086's README: "two Ti cycle states" after the first
  byte from a full queue).
- In T3 of a fetch the BIU schedules the next one back to back when the
  queue (without the bytes in flight) holds 3 bytes or fewer; with 4 it
  holds off for 2 clocks after T4 (the 8088's "policy length" rule in
  MartyPC, github.com/dbalsom/martypc `cpu_808x/biu.rs`, at the 8086's
  queue length), and no EU cycle may start in them.
- The EU's bus request: while a fetch is on the bus it waits for its T4,
  then 1 clock; 2 more when the fetch had scheduled its successor (the
  abort); with a fetch only scheduled, it cancels it and starts 2 clocks
  later; from an idle BIU, 2 clocks later.  A word at an odd address is
  two cycles back to back.  The EU goes on (or, after an instruction's
  closing write, the next instruction's first byte is read) in the clock
  after T4.
- SUSP (jumps) waits while a fetch is before its T4 and then stops
  prefetching; FLUSH empties the queue and starts fetching at the target
  3 clocks later.
"""
from __future__ import annotations

QUEUE_BYTES = 6

# EU program operations: (kind, argument)
FIRST = "F"          # an instruction's (or prefix's) first byte from the queue
NEXT = "Q"           # a later byte of the instruction from the queue
CLOCKS = "C"         # n clocks of the EU's own work
READ = "R"           # a bus read of n cycles (2: a word at an odd address); the EU waits for it
WRITE_LAST = "W"     # the instruction's closing bus write of n cycles
SUSPEND = "S"        # stop prefetching (after the fetch on the bus)
FLUSH = "J"          # empty the queue; fetch from a target of this parity (1: odd)


class Rules:
    """The clock constants of the rules above (fitted; see the module's doc)."""
    after_first = 2          # idle BIU: a fetch's T1 this many clocks after a first byte's read
    after_prefix = 2         # ... after a prefix, as the instruction's first read
    after_next = 3           # ... after a later byte's read
    chain_at = 2             # the T-state index (T1 = 0) of the back-to-back decision
    chain_limit = 3          # ... which needs the queue at most this full
    policy_at = 3            # the index where a queue of `policy_length` holds the BIU off
    policy_length = 4
    policy_clocks = 2
    eu_after_fetch = 1       # the EU's T1 after a fetch's T4 + 1
    eu_abort = 2             # ... when that fetch had scheduled its successor
    eu_cancel = 2            # the EU's T1 after its request when it cancels a scheduled fetch
    eu_idle = 2              # ... from an idle BIU
    write_end = 3            # the T-state index after which a closing write lets the next byte be read
    read_end = 3             # ... after which a read lets the EU go on
    suspend_wait = 3         # SUSP waits while the fetch on the bus is before this index
    flush_fetch = 3          # FLUSH: the target's fetch this many clocks later
    queue_read_blocks_write = True


RULES = Rules()


class BIU:
    """The unit's state between instructions; `execute` runs one."""

    __slots__ = ("t", "q", "odd_fetch", "fetch", "eu", "sched", "decided", "suspended",
                 "late", "last_read", "held_until", "rules")

    def __init__(self, queued: int, odd_fetch: bool = False, rules: Rules = RULES):
        self.rules = rules
        self.t = 0                   # the clock of the next instruction's first byte
        self.q = queued              # bytes in the queue
        self.odd_fetch = odd_fetch   # the next fetch is at an odd address (a byte)
        self.fetch = None            # [T1, bytes, discarded] of the code fetch on the bus
        self.eu = None               # T1 of the EU's bus cycle on the bus
        self.sched = None            # the clock from which a scheduled fetch may start
        self.decided = False         # the fetch on the bus scheduled its successor
        self.suspended = False
        self.late = None             # (clock, bytes): a fetch's bytes held back a clock
        self.last_read = -1
        self.held_until = -99        # the policy hold-off's end

    @classmethod
    def full(cls, ip_odd: bool) -> "BIU":
        """The queue as full as it gets: 6 bytes, 5 at an odd IP (a word
        fetch needs two free bytes) -- testdata/sst8086's start."""
        return cls(QUEUE_BYTES - 1 if ip_odd else QUEUE_BYTES)

    @classmethod
    def flushed(cls, target_odd: bool = False, rules: Rules = RULES) -> "BIU":
        """As a jump to a target of this parity leaves it: at the target's
        first byte (the jump's own clocks ran to there), its fetch's bytes
        queued and the next fetch under way."""
        b = cls(0, rules=rules)
        b.last_read = -99
        b.odd_fetch = bool(target_odd)
        b.sched = rules.flush_fetch
        t = 0
        while b.q == 0:
            t = b._tick(t, None)
        b.t = t
        return b

    def copy(self) -> "BIU":
        b = BIU.__new__(BIU)
        for k in self.__slots__:
            v = getattr(self, k)
            setattr(b, k, list(v) if isinstance(v, list) else v)
        return b

    def _room(self) -> bool:
        return self.q <= (QUEUE_BYTES - 1 if self.odd_fetch else QUEUE_BYTES - 2)

    def execute(self, program) -> int:
        """Run one instruction: its first byte is read now (the queue must
        hold it, or the instruction waits for it first), then `program`.
        Returns the clocks until the next instruction's first byte."""
        r = self.rules
        t = self.t
        while self.q == 0:                    # (after a jump: the target's first byte)
            t = self._tick(t, None)
        start = t
        prefixed = len(program) > 1 and program[0] == (CLOCKS, 1) and program[1][0] == FIRST
        self.q -= 1
        self.last_read = t
        if self.fetch is None and self.sched is None and not self.suspended and self._room():
            self.sched = t + (r.after_prefix if prefixed else r.after_first)
        t += 1
        pc = 0
        sub = 0
        n = len(program)
        req = None          # the clock the EU asked for the bus, and from when it may have it
        req_min = 0
        second = False      # the second cycle of an odd word follows at once
        while True:
            t = self._biu(t, req, req_min, second)
            if self.eu is not None and self.eu == t and req is not None:
                req = None
                second = False
            if pc >= n:
                if self.q > 0:
                    self.t = t
                    return t - start
                t += 1
                continue
            kind, arg = program[pc]
            if kind == NEXT or kind == FIRST:
                if self.q > 0:
                    self.q -= 1
                    pc += 1
                    self.last_read = t
                    if self.fetch is None and self.sched is None and not self.suspended and self._room():
                        self.sched = t + (r.after_first if kind == FIRST else r.after_next)
            elif kind == CLOCKS:
                sub += 1
                if sub >= arg:
                    sub = 0
                    pc += 1
            elif kind == READ or kind == WRITE_LAST:
                if req is None and self.eu is None and sub == 0 and not second:
                    req = t
                    if self.fetch is not None:
                        end = self.fetch[0] + 4
                        req_min = end + (r.eu_abort if self.decided else r.eu_after_fetch)
                        self.sched = None
                        self.decided = False
                    elif self.sched is not None:
                        self.sched = None
                        req_min = t + r.eu_cancel
                    else:
                        req_min = t + r.eu_idle
                    req_min = max(req_min, t + 1)
                if self.eu is not None and req is None:
                    ph = t - self.eu
                    if sub + 1 < arg:
                        if ph == 3:
                            sub += 1
                            req = t
                            second = True
                    elif (kind == WRITE_LAST and ph >= r.write_end) or (kind == READ and ph >= r.read_end):
                        pc += 1
                        sub = 0
                        if kind == READ:
                            self.eu = None
                        if self.fetch is None and self.sched is None and not self.suspended and self._room():
                            self.sched = t + 1
            elif kind == SUSPEND:
                f = self.fetch
                if not ((f is not None and t < f[0] + r.suspend_wait)):
                    self.suspended = True
                    self.sched = None
                    self.decided = False
                    pc += 1
            elif kind == FLUSH:
                self.suspended = False
                self.q = 0
                self.odd_fetch = bool(arg)
                if self.fetch is not None:
                    self.fetch[2] = True
                self.late = None
                self.sched = t + r.flush_fetch
                self.decided = False
                pc += 1
            else:
                raise ValueError(f"unknown EU operation {kind!r}")
            t += 1

    def _tick(self, t: int, req) -> int:
        """One clock with the EU waiting (for a byte)."""
        t = self._biu(t, req, 0, False)
        return t + 1

    def _biu(self, t: int, req, req_min: int, second: bool) -> int:
        """The bus unit's part of clock t (before the EU's); returns t."""
        r = self.rules
        if self.late is not None and self.late[0] == t:
            self.q += self.late[1]
            self.late = None
        f = self.fetch
        if f is not None:
            t1, nbytes, discarded = f
            ph = t - t1
            if ph == 4:
                if not discarded:
                    if r.queue_read_blocks_write and self.last_read == t - 1:
                        self.late = (t + 1, nbytes)
                    else:
                        self.q += nbytes
                self.fetch = None
            else:
                if ph == r.policy_at and not self.suspended and req is None and not discarded \
                        and self.q == r.policy_length:
                    self.held_until = t1 + 4 + r.policy_clocks
                if ph == r.chain_at and not self.suspended and req is None and not discarded \
                        and self.q <= r.chain_limit:
                    self.sched = t1 + 4
                    self.decided = True
        if self.eu is not None and t - self.eu == 4:
            self.eu = None
        if self.fetch is None and self.eu is None:
            if req is not None and (second or (t >= req_min and t >= self.held_until)):
                self.eu = t
            elif not self.suspended and self.sched is not None and t >= self.sched \
                    and t >= self.held_until and self._room():
                self.fetch = [t, 1 if self.odd_fetch else 2, False]
                self.odd_fetch = False
                self.sched = None
                self.decided = False
            elif not self.suspended and self.sched is None and self._room() and req is None:
                self.sched = t + r.after_next - 1
        return t
