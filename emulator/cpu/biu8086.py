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
state a jump leaves).

The rules are MartyPC's (github.com/dbalsom/martypc, `cpu_808x/biu.rs`,
`cycle.rs`, `queue.rs`: the 8086 with its 16-bit bus), in this module's
own terms:
- Every bus cycle is T1..T4 and is preceded by an *address cycle*: Tr, Ts,
  T0, after which the cycle may begin only at an idle clock or at the
  previous cycle's T4.  A code fetch moves the word at the fetch address
  (a byte's worth after a jump to an odd address); its bytes are in the
  queue from the clock after T4.
- The fetch decision, at T2 of every cycle (and at T4, and when the queue
  is read with the bus idle): no room (more than 4 bytes queued) pauses
  fetching; during a code fetch a queue of 3 or 4 bytes (the policy
  lengths of a 6-byte queue fetched a word at a time) delays the next
  fetch 3 clocks -- a queue read at 3 bytes ends the delay; else the next
  fetch's address cycle starts.
- The EU's bus request: with the bus idle its address cycle starts at
  once; in T1/T2 of a cycle it claims the bus before the fetch decision
  (its address cycle runs beside the cycle); in T3/T4 with a fetch's
  address cycle pending that fetch is aborted at T4 and the EU's address
  cycle resumes from Ts.  A pending delay is waited out and aborted.  A
  word at an odd address is two cycles back to back.  After a read the EU
  goes on in its T4; an instruction's closing write lets the next
  instruction's first byte be read in its T3.
- SUSP waits for a code fetch's T4 and drops the pending address cycle;
  prefetching stays off until FLUSH, which empties the queue and starts
  the target's fetch.
The one place the vectors decided what the fragments of MartyPC leave
open: a fetch is not started while prefetching is suspended.
"""
from __future__ import annotations

QUEUE_BYTES = 6

# EU program operations: (kind, argument)
FIRST = "F"          # an instruction's (or prefix's) first byte from the queue
NEXT = "Q"           # a later byte of the instruction from the queue
CLOCKS = "C"         # n clocks of the EU's own work
READ = "R"           # a bus read of n cycles (2: a word at an odd address); the EU waits for it
WRITE = "w"          # a bus write of n cycles inside the instruction (the EU goes on at its T4, as after a read)
WRITE_LAST = "W"     # the instruction's closing bus write of n cycles
SUSPEND = "S"        # stop prefetching (after the fetch on the bus)
FLUSH = "J"          # empty the queue; fetch from a target of this parity (1: odd)

TI, T1, T2, T3, T4 = range(5)          # bus T-states (TI: idle)
TD, TR, TS, T0, TA = range(5)          # address cycle: done, request, set-up, T0, aborted
NORMAL, PAUSED, SUSPENDED, DELAYED = range(4)


class Rules:
    """The constants of the rules above."""
    policy_lengths = (3, 4)      # queue lengths at which a fetch's successor is delayed
    delay = 3                    # clocks of that delay
    room = QUEUE_BYTES - 2       # fetch only with at most this many bytes queued


RULES = Rules()

_SEEN = {}                       # (state, rules, program) -> (clocks, state after): BIU.execute
SEEN_MAX = 1 << 16


class BIU:
    """The unit's state between instructions; `execute` runs one."""

    __slots__ = ("rules", "t", "q", "tc", "bus", "ta", "pending_kind", "early_late", "fs", "delay",
                 "odd_target", "odd_now", "discard", "begin_next", "limit")

    def __init__(self, queued: int, rules: Rules = RULES):
        self.rules = rules
        self.t = 0                   # the clock of the next instruction's first byte
        self.q = queued              # bytes in the queue
        self.tc = TI                 # the bus cycle's T-state
        self.bus = None              # None, "code" or "eu": what the bus cycle moves
        self.ta = TD                 # the address cycle's state
        self.pending_kind = None     # what the address cycle is for
        self.early_late = None       # the EU's claim on the bus: None, "early", "late"
        self.fs = PAUSED             # fetching: NORMAL, PAUSED (full), SUSPENDED, DELAYED
        self.delay = 0
        self.odd_target = False      # the next fetch is at an odd address (one byte of the word)
        self.odd_now = False         # ... the fetch on the bus is
        self.discard = False         # the fetch on the bus was flushed
        self.begin_next = None       # the bus cycle that begins at the next clock
        self.limit = 1 << 30         # (a program that never lets the next byte come: an error)

    @classmethod
    def full(cls, ip_odd: bool, rules: Rules = RULES) -> "BIU":
        """The queue as full as it gets: 6 bytes, 5 at an odd IP (a word
        fetch needs two free bytes) -- testdata/sst8086's start."""
        return cls(QUEUE_BYTES - 1 if ip_odd else QUEUE_BYTES, rules)

    @classmethod
    def flushed(cls, target_odd: bool = False, rules: Rules = RULES) -> "BIU":
        """As a jump to a target of this parity leaves it: at the target's
        first byte (the jump's own clocks ran to there)."""
        b = cls(0, rules)
        b.fs = NORMAL
        b.odd_target = bool(target_odd)
        b._fetch_start()
        while b.q == 0:
            b._cycle()
        b.t = 0
        return b

    def copy(self) -> "BIU":
        b = BIU.__new__(BIU)
        for k in self.__slots__:
            setattr(b, k, getattr(self, k))
        return b

    # --- the BIU's decisions ------------------------------------------------
    def _room(self) -> bool:
        return self.q <= self.rules.room

    def _address_start(self, kind) -> None:
        self.ta = TS if self.ta == TA else TR
        self.pending_kind = kind

    def _fetch_start(self) -> None:
        if self.early_late != "early" and self.pending_kind != "code" and self.fs not in (DELAYED, SUSPENDED):
            self.fs = NORMAL
            self._address_start("code")

    def _decide(self) -> None:
        if self.fs == SUSPENDED:
            return                              # (held until the flush, full queue or not)
        if not self._room():
            self.fs = PAUSED
        elif self.early_late != "early":
            if self.q in self.rules.policy_lengths and self.bus == "code":
                if self.ta == TD and not (self.fs == DELAYED and self.delay > 0):
                    self.fs, self.delay = DELAYED, self.rules.delay
            elif self.ta == TD:
                self._fetch_start()

    def _decide_t4(self) -> None:
        if self.ta == TD and self._room():
            if self.fs == PAUSED:
                self.ta = TA
            self._fetch_start()

    def _on_queue_read(self) -> None:
        if self.fs == DELAYED and self.q == 3:
            self.delay = 0
        if self.bus is None and self._room():
            if self.fs == SUSPENDED:
                self.ta = TD
            elif self.fs == PAUSED:
                if self.tc != TI:
                    return
                self.ta = TD
            self._fetch_start()

    # --- one clock ------------------------------------------------------------
    def _cycle(self) -> None:
        if self.bus is None:
            if self.fs == DELAYED and self.delay == 0:
                self.fs = NORMAL                # (the delay is over: fetching resumes)
                self._decide()
        elif self.tc == T2:
            self._decide()
        elif self.tc == T4:
            if self.bus == "code" and not self.discard:
                self.q = min(QUEUE_BYTES, self.q + (1 if self.odd_now else 2))
            self._decide_t4()
        if self.fs == DELAYED and self.delay > 0:
            self.delay -= 1
        # the address cycle
        if self.ta == TR:
            self.ta = TS
        elif self.ta == TS:
            self.ta = T0
        elif self.ta == T0 and self.tc in (TI, T4):
            if self.pending_kind == "code":
                if self.early_late == "late":
                    self.ta = TA
                elif self.fs != SUSPENDED:
                    if self._room():
                        self.begin_next = "code"
                        self.odd_now, self.odd_target, self.discard = self.odd_target, False, False
                        self.pending_kind = None
                    self.ta = TD
            elif self.pending_kind == "eu":
                self.begin_next = "eu"
                self.ta, self.pending_kind = TD, None
        # the bus cycle's T-state
        if self.begin_next is not None:
            self.tc, self.bus, self.begin_next = T1, self.begin_next, None
        elif self.tc == T4:
            self.tc, self.bus = TI, None
        elif self.tc != TI:
            self.tc += 1
        self.t += 1
        if self.t > self.limit:
            raise RuntimeError("biu8086: an EU program that never reaches the next instruction (a flush "
                               "without its suspend's order?)")

    # --- the EU ----------------------------------------------------------------
    def _read_queue(self) -> None:
        while self.q == 0:
            self._cycle()
        self.q -= 1
        self._on_queue_read()
        self._cycle()

    def _bus(self, write_last: bool, cycles: int) -> None:
        for k in range(cycles):
            last = k == cycles - 1
            if k == 0:
                abort = False
                if self.tc == TI:
                    if self.pending_kind == "code" and self.ta == TS:
                        self._cycle()           # (a fetch's address cycle past its request yields a clock late)
                    self._address_start("eu")
                elif self.tc in (T1, T2):
                    self.early_late = "early"
                    self._address_start("eu")
                elif self.pending_kind == "code":
                    self.early_late = "late"
                    abort = True
                while self.bus is not None and self.tc != T4:
                    self._cycle()
                waited = False
                if self.fs == DELAYED:
                    if self.delay > 0:
                        for _ in range(self.delay):
                            self._cycle()
                        self.ta = TA
                    else:
                        self.ta = TD
                    self.fs, waited = NORMAL, True
                while self.ta not in (TD, TA):
                    self._cycle()
                if waited or abort:
                    self._address_start("eu")
                    while self.ta not in (TD, TA):
                        self._cycle()
                if self.tc == T4 and self.bus != "code":
                    self._cycle()
                self.early_late = None
                self.pending_kind = None
                self.begin_next = None
            # the EU's cycle: T1 now (the second of an odd word: right after the first's T4)
            self.tc, self.bus = T1, "eu"
            if write_last and last:
                while self.tc != T3:
                    self._cycle()
                return
            while self.tc != T4:
                self._cycle()
            if not last:
                self._cycle()

    def _state(self) -> tuple:
        return (self.q, self.tc, self.bus, self.ta, self.pending_kind, self.early_late, self.fs, self.delay,
                self.odd_target, self.odd_now, self.discard, self.begin_next)

    def execute(self, program) -> int:
        """Run one instruction: its first byte is read now (the queue must
        hold it, or the instruction waits for it first), then `program`.
        Returns the clocks until the next instruction's first byte.  The
        same program from the same state always does the same, so each
        (state, rules, program) is simulated once per process (the block
        decoder meets the same few hundred again and again)."""
        r = self.rules
        key = (self._state(), r.policy_lengths, r.delay, r.room, tuple(program))
        hit = _SEEN.get(key)
        if hit is not None:
            clocks, (self.q, self.tc, self.bus, self.ta, self.pending_kind, self.early_late, self.fs, self.delay,
                     self.odd_target, self.odd_now, self.discard, self.begin_next) = hit
            self.t += clocks
            return clocks
        clocks = self._execute(program)
        if len(_SEEN) < SEEN_MAX:
            _SEEN[key] = (clocks, self._state())
        return clocks

    def _execute(self, program) -> int:
        self.limit = self.t + 100_000
        while self.q == 0:
            self._cycle()
        start = self.t
        self.q -= 1
        self._on_queue_read()
        self._cycle()
        for kind, arg in program:
            if kind == NEXT or kind == FIRST:
                self._read_queue()
            elif kind == CLOCKS:
                for _ in range(arg):
                    self._cycle()
            elif kind == READ or kind == WRITE or kind == WRITE_LAST:
                self._bus(kind == WRITE_LAST, arg)
            elif kind == SUSPEND:
                self.fs = SUSPENDED
                if self.bus == "code":
                    while self.tc != T4:
                        self._cycle()
                self.ta, self.pending_kind = TD, None
            elif kind == FLUSH:
                self.q = 0
                if self.bus == "code":
                    self.discard = True
                self.fs = NORMAL
                self.odd_target = bool(arg)
                self._fetch_start()
            else:
                raise ValueError(f"unknown EU operation {kind!r}")
        while self.q == 0:
            self._cycle()
        return self.t - start
