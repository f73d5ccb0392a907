"""N independent runs on N cores: does each keep its lone speed?

The demo (`scara86 demo --nvram none`, the committed images) run alone,
then N copies at once as separate processes (the sweep's and a CI's way of
using the cores), for N = 2 up to the cores: each copy's wall time against
the lone run's, and their mean as a share of it (issue 31's goal: >= 90 %
on N idle cores).  Nothing is shared between the runs but the read-only
compiled-code cache (emulator/jitcache.py) and the image files; no lock is
taken.  The control -- a pure loop sharing nothing -- says what the
machine itself keeps of a lone run with N busy (turbo, shared cores): the
demo's figure is to be read against it.  The machines are shared: a
figure is a ratio within one run.

    python benchmarks/parallel_runs.py [--max N]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEMO = [sys.executable, "-m", "scara86.tools.cli", "demo", "--nvram", "none"]
# The machine's own answer, for comparison: a loop that shares nothing at all
# (no files, no memory to speak of), alone and N at once.
CONTROL = [sys.executable, "-c", "s = 0\nfor i in range(60_000_000): s += i"]


def runs(n: int, cmd=DEMO) -> list:
    """The wall time of each of n copies of `cmd` started together."""
    t0 = time.perf_counter()
    procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for _ in range(n)]
    walls = []
    for p in procs:
        _, err = p.communicate()
        if p.returncode:
            raise SystemExit(f"a demo failed ({p.returncode}):\n{err[-1500:]}")
        walls.append(time.perf_counter() - t0)
    return walls


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    runs(1)                                            # (compiled code loaded, files in the page cache)
    for what, cmd in (("the demo", DEMO), ("the control loop", CONTROL)):
        lone = min(runs(1, cmd)[0] for _ in range(2))
        print(f"{what} alone: {lone:.2f} s (the best of two)")
        for n in range(2, args.max + 1):
            walls = runs(n, cmd)
            mean = sum(walls) / n
            print(f"  {n} at once: " + ", ".join(f"{w:.2f}" for w in walls) + f" s; each at "
                  f"{100 * lone / mean:.0f} % of the lone run's speed (the slowest at {100 * lone / max(walls):.0f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
