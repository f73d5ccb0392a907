"""A long motion loop's memory: 600 emulated seconds of MOVE / MOVES after
homing, the process's resident set printed every 30 s (issue 27 item 8).

The figure that matters is the growth after the first minute: it was
~0.14 MB an emulated second (Unicorn filling its 1 GB translation buffer
with blocks translated again for interrupt splits); with the buffer bounded
(emulator/cpu/i8086.py TCG_BUFFER) it stays flat.

    python benchmarks/motion_memory.py [SECONDS]
"""
from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from benchmarks.realtime_factor import machine  # noqa: E402
from scara86.emulator.clock import MASTER_HZ  # noqa: E402
from scara86.emulator.console import ConsoleSession  # noqa: E402

LOOP = ["ZERO-RETURN", "LSET A = 400, 100, 50, 0", "LSET B = 500, 200, 80, 0", "EDIT L",
        "10 FOR K = 1 TO 5000", "20 MOVE A", "30 MOVES B", "40 NEXT K", "E", "RUN L"]


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def main() -> int:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 600.0
    m = machine()
    session = ConsoleSession(m)
    runner = session.script(LOOP)
    marks = []
    t = 0.0
    while t < seconds:
        t = min(t + 30.0, seconds)
        m.run(round(t * MASTER_HZ), lambda: runner.poll() and False)
        marks.append((t, rss_mb()))
        print(f"{t:6.0f} emulated s   rss {marks[-1][1]:7.1f} MB", flush=True)
    after_first = [mb for s, mb in marks if s >= 60.0] or [marks[-1][1]]
    print(f"growth after the first minute: {max(after_first) - min(after_first):.1f} MB over "
          f"{seconds - 60:.0f} emulated s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
