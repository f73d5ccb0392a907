"""What the prefetch queue costs the whole machine (emulator/cpu/biu8086.py).

The demo's first 25 emulated seconds, run alternately with each block's
clocks from the bus interface unit (the prefetch queue, fetches against
the EU's bus cycles; `I8086.prefetch_queue`) and with each instruction's
timing-model clocks alone (as before the queue), in one process so that
the figures share the machine's load.  The queue is simulated once per
decoded block, so what it can cost is decode time.  Prints each run's
real-time factor, the 8086's busy clocks (the queue's clocks are more:
code waits for the bus) and the decoded blocks.

    python benchmarks/queue_cost.py [--rounds N]
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks import ab  # noqa: E402
from scara86.emulator.cpu.i8086 import I8086  # noqa: E402

SECONDS = 25


def without(m):
    I8086.prefetch_queue = False


def with_queue(m):
    I8086.prefetch_queue = True


def report(label, rt, m, _):
    cpu = m.main.cpu
    return f"{label}: real-time factor {rt:.2f}, 8086 busy {cpu.busy_cycles} clocks, {len(cpu._blocks)} blocks decoded"


def main() -> int:
    return ab.main({"timing model alone (before)": without, "with the prefetch queue": with_queue}, SECONDS,
                   report, restore=lambda: with_queue(None))


if __name__ == "__main__":
    sys.exit(main())
