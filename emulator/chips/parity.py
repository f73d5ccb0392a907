"""The static RAM's parity (revision B, docs/board.md): a ninth bit per
byte, written with it and checked as it is read, as the IBM PC's memory
did.  A byte whose bit changed on its own (a soft error, a bit flipped on
purpose: emulator/inject.py) no longer matches its parity bit: the first
read of it raises `error` (the 8086's NMI); writing the byte stores a new
parity bit and mends it.

The chip sees the CPU's accesses only to the bytes it holds bad: the board
asks the CPU to tell it of those (`watch`, the machine's wiring), so the
RAM's other bytes cost nothing until a byte goes bad.  (A byte mended by
a write stays watched -- its watch cannot be taken away from inside the
CPU's access -- and is simply good again.)
"""
from __future__ import annotations

from ..wiring import Lines


class RAMParity(Lines):
    PART = "RAM parity"
    OUTPUTS = {"error": "on_error"}
    SNAPSHOT_SKIP = ("watch",)

    def __init__(self, name: str = "parity"):
        self.name = name
        self.bad = set()          # linear addresses whose parity bit does not match
        self.errors = 0           # reads that found one
        self.on_error = None      # callback(level): a pulse to NMI
        self.watch = None         # callback(addr, on_read, on_write): the board's

    def corrupt(self, addr: int) -> None:
        """The byte at `addr` changed without its parity bit."""
        if addr not in self.bad:
            self.bad.add(addr)
            if self.watch is not None:
                self.watch(addr, self.read, self.write)

    def read(self, addr: int) -> None:
        if addr in self.bad:
            self.errors += 1
            if self.on_error:
                self.on_error(True)
                self.on_error(False)

    def write(self, addr: int) -> None:
        self.bad.discard(addr)

    def snapshot_extra(self) -> list:
        return sorted(self.bad)

    @staticmethod
    def snapshot_check(saved) -> None:
        if not isinstance(saved, list) or not all(type(a) is int and 0 <= a < 1 << 20 for a in saved):
            raise ValueError("the RAM's bad parity bytes are not addresses")

    def restore_extra(self, saved: list) -> None:
        self.bad = set()
        for a in saved:
            self.corrupt(a)
