"""What charging multiplies by their operands costs the whole machine.

The demo's first 25 emulated seconds, run alternately with the register-
form MUL/IMUL/AAM loops charged as they run (a code hook on each: the
native fasthook.loop_hook, or I8086._on_loop; timing8086.muldiv_clocks
from the registers then) and with the estimate only (the data sheet's
middle, as before), in one process so that the figures share the
machine's load.  Prints each run's real-time factor, the 8086's busy
clocks, and how many of the decoded blocks' register-form multiply sites
were hooked.

    python benchmarks/muldiv_cost.py [--rounds N]
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks import ab  # noqa: E402
from scara86.emulator.cpu import fasthook, timing8086  # noqa: E402

SECONDS = 25
BY_OPERANDS = fasthook.loop_at_run


def estimate_only(m):
    fasthook.loop_at_run = lambda t: False


def by_operands(m):
    fasthook.loop_at_run = BY_OPERANDS


def coverage(m) -> tuple:
    """(register-form multiply sites in the decoded blocks, of which hooked)."""
    sites, exact = set(), set()
    cpu = m.main.cpu
    for blk in cpu._blocks.values():
        for k in range(blk.count):
            lin = blk.addrs[k]
            t = timing8086.decode(bytes(m.main.read_linear(lin & 0xFFFFF, 8)))
            if BY_OPERANDS(t):
                sites.add(lin)
                if lin in cpu._loops:
                    exact.add(lin)
    return len(sites), len(exact)


def report(label, rt, m, _):
    total, charged = coverage(m)
    return (f"{label}: real-time factor {rt:.2f}, 8086 busy {m.main.cpu.busy_cycles} clocks, "
            f"{charged} of {total} register-form multiplies in the decoded blocks charged by their operands")


def main() -> int:
    return ab.main({"the estimate (before)": estimate_only, "by the operands": by_operands}, SECONDS, report,
                   restore=lambda: by_operands(None))


if __name__ == "__main__":
    sys.exit(main())
