"""What the 8086's exact forms cost the whole machine (emulator/cpu/sem8086.py).

The demo's first 25 emulated seconds (ZERO-RETURN, then palletizing: the
planner's inverse kinematics and the console), run alternately with the
forms carried out as an 8086 does and with them left to Unicorn (a 386,
as before they were added), in one process so that the figures share the
machine's load.  Prints each run's real-time factor, the 8086's clocks
(busy: the same both ways, the model's time not depending on it) and how many addresses
were hooked.

    python benchmarks/exact8086_cost.py [--rounds N]
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks import ab  # noqa: E402
from scara86.emulator.cpu import sem8086  # noqa: E402

SECONDS = 25
EXACT = sem8086.special


def as_386(m):
    sem8086.special = lambda code, cl=None: None


def exact(m):
    sem8086.special = EXACT


def report(label, rt, m, _):
    return f"{label}: real-time factor {rt:.2f}, 8086 busy {m.main.cpu.busy_cycles} clocks, " \
           f"{len(m.main.cpu._special)} addresses hooked"


def main() -> int:
    return ab.main({"as a 386 (before)": as_386, "8086 forms exact": exact}, SECONDS, report,
                   restore=lambda: exact(None))


if __name__ == "__main__":
    sys.exit(main())
