"""The master tick and the clocks derived from it (below every other part:
the CPUs, the chips and the physics count time in these).

A master tick is 1/3.84 GHz, the least common multiple of the board's two
crystals (15 MHz for the 8284A, 6.144 MHz for the 8085), so that every
clock in the machine is a whole number of ticks (emulator/clock.py).
"""
from __future__ import annotations

from dataclasses import dataclass

MASTER_HZ = 3_840_000_000


@dataclass(frozen=True)
class Domain:
    """A clock derived from the master: `ticks` master ticks per cycle."""
    name: str
    hz: int

    @property
    def ticks(self) -> int:
        t, rem = divmod(MASTER_HZ, self.hz)
        if rem:
            raise ValueError(f"{self.name}: {self.hz} Hz is not a divisor of the master clock")
        return t
