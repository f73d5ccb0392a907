"""The master clock: one timeline for every CPU and device on both boards.

Time is counted in master ticks at 3.84 GHz, the least common multiple of
the board's two crystals (15 MHz for the 8284A, 6.144 MHz for the 8085), so
that every clock in the machine is a whole number of ticks:

    8086 clock   5 MHz      768 ticks
    8085 T-state 3.072 MHz  1250 ticks
    8253 input   1.25 MHz   3072 ticks

Devices schedule events (a timer's terminal count, the end of a UART
character) on the clock; CPUs run in quanta up to the `horizon`, which is
the earliest of the quantum's end and the next event, so an event never
lands later than the end of the instruction block that crosses it.
"""
from __future__ import annotations

import heapq

from .timebase import MASTER_HZ, Domain  # noqa: F401  (the clock's users take them from here too)


def dropped(*args) -> None:
    """An event of a part the loading run left out (emulator/snapshot.py
    loads it as this; restore_extra drops it from the queue)."""


class Event:
    __slots__ = ("time", "seq", "fn", "args", "cancelled")

    def __init__(self, time, seq, fn, args):
        self.time, self.seq, self.fn, self.args = time, seq, fn, args
        self.cancelled = False

    def __lt__(self, other):
        # (the heap's comparison, thousands of times a second: no tuples)
        return self.time < other.time or (self.time == other.time and self.seq < other.seq)


class Clock:
    """Event queue plus the current time, in master ticks."""

    SNAPSHOT_SKIP = ("_queue", "before_fire")   # the queue: saved whole by snapshot_extra, events and all

    def __init__(self):
        self.now = 0
        self.horizon = 0          # a running CPU stops at or after this tick
        self._queue: list[Event] = []
        self._seq = 0             # keeps same-time events in scheduling order
        self.before_fire = None   # callback(tick): what must be brought up to an event's time first (the physics)

    SNAPSHOT_EVENTS = ("mark",)

    def mark(self) -> None:
        """An event that does nothing: a time the quanta must stop at (a
        replayed input's)."""

    def snapshot_extra(self) -> list:
        return list(self._queue)

    @staticmethod
    def snapshot_check(queue) -> None:
        if not isinstance(queue, list) or not all(isinstance(ev, Event) for ev in queue):
            raise ValueError("the clock's queue is not a list of events")

    def restore_extra(self, queue: list) -> None:
        """The saved queue, less the events of a part the loading run left
        out (a script it replaced: the snapshot loads those as `dropped`)."""
        self._queue = [ev for ev in queue if ev.fn is not dropped]
        heapq.heapify(self._queue)

    def schedule(self, time: int, fn, *args) -> Event:
        if time < self.now:
            time = self.now
        self._seq += 1
        ev = Event(time, self._seq, fn, args)
        heapq.heappush(self._queue, ev)
        if time < self.horizon:
            self.horizon = time
        return ev

    def schedule_in(self, delay: int, fn, *args) -> Event:
        return self.schedule(self.now + delay, fn, *args)

    @staticmethod
    def cancel(ev: Event | None) -> None:
        if ev is not None:
            ev.cancelled = True

    def next_time(self) -> int | None:
        q = self._queue
        while q and q[0].cancelled:
            heapq.heappop(q)
        return q[0].time if q else None

    def fire_due(self, until: int) -> None:
        """Fire every event at or before `until`, each at its own time."""
        q = self._queue
        before = self.before_fire
        while q and q[0].time <= until:
            ev = heapq.heappop(q)
            if ev.cancelled:
                continue
            if ev.time > self.now:
                self.now = ev.time
            if before is not None:
                before(ev.time)
            ev.fn(*ev.args)
        if until > self.now:
            self.now = until
        if before is not None:
            before(until)

    def seconds(self, ticks: int | None = None) -> float:
        return (self.now if ticks is None else ticks) / MASTER_HZ
