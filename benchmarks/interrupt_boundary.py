"""What taking interrupts at the 8086's instruction boundary costs the
whole machine (emulator/cpu/i8086.py: held blocks, cut blocks).

The demo's first 25 emulated seconds (ZERO-RETURN, then palletizing), run
alternately with interrupts taken at the exact instruction boundary and at
the first translated-block boundary after they rise (the model before), in
one process so that the figures share the machine's load.  Prints each
run's real-time factor, the interrupts taken, and how often a block was
held at the horizon and how often one was cut at the interrupt's boundary.

    python benchmarks/interrupt_boundary.py [--rounds N]
"""
from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.ab import compare  # noqa: E402
from scara86.emulator.cpu.i8086 import I8086  # noqa: E402

SECONDS = 25


class Counting:
    """Counts the CPU's holds, cuts and interrupts by wrapping its methods."""

    def __init__(self, cpu):
        self.holds = self.cuts = self.acks = 0
        run_until, cut, ack = cpu.run_until, cpu._cut, cpu._take_interrupt

        def counted_run(horizon):
            run_until(horizon)
            self.holds += cpu._held

        def counted_cut(j):
            self.cuts += 1
            cut(j)

        def counted_ack():
            taken = ack()
            self.acks += taken
            return taken
        cpu.run_until, cpu._cut, cpu._take_interrupt = counted_run, counted_cut, counted_ack


def model(exact: bool):
    def setup(m):
        I8086.exact_boundary = exact
        return Counting(m.main.cpu)
    return setup


def report(label, rt, m, n):
    return f"{label}: real-time factor {rt:.2f}; {n.acks / SECONDS:.0f} interrupts/s, " \
           f"{n.holds / SECONDS:.0f} blocks held/s, {n.cuts / SECONDS:.0f} cut/s"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    try:
        compare({"block boundary (before)": model(False), "instruction boundary": model(True)},
                SECONDS, args.rounds, report)
    finally:
        I8086.exact_boundary = True
    return 0


if __name__ == "__main__":
    sys.exit(main())
