"""The demo's run signature, traced: the fast path twice and the reference
path once, which must agree to the last clock and the last trace record.

The signature: both CPUs' cycle and instruction counts (the 8086's busy
clocks too), the SHA-256 of the whole I/O trace -- every record the probe
gives `scara86 boot --trace` (tools/trace.py's JSON lines, hashed as they
come instead of written) -- and where the nine blocks ended up.  Prints
each run's signature, its wall time and record count, and whether they
agree (exit status 1 if not).

    python benchmarks/run_signature.py
"""
from __future__ import annotations

import hashlib
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from benchmarks.realtime_factor import machine  # noqa: E402
from scara86.emulator.clock import MASTER_HZ  # noqa: E402
from scara86.emulator.console import ConsoleSession  # noqa: E402
from scara86.emulator.probe import Probe  # noqa: E402
from scara86.tools.demo import DEMO_PROGRAM  # noqa: E402
from scara86.tools.trace import TraceFilter, as_json  # noqa: E402


class TraceHash:
    """The probe's sink: the trace's lines into a hash, in their order."""

    def __init__(self):
        self.filter = TraceFilter()
        self.needs = self.filter.needs
        self.sha = hashlib.sha256()
        self.count = 0

    def record(self, rec: dict) -> None:
        self.sha.update(as_json(rec).encode("ascii"))
        self.sha.update(b"\n")
        self.count += 1

    def close(self) -> None:
        pass


def signature(reference: bool) -> tuple:
    m = machine(reference)
    sink = TraceHash()
    probe = Probe(m, [sink])
    s = ConsoleSession(m)
    lines = open(DEMO_PROGRAM).read().splitlines()
    t0 = time.perf_counter()
    done = s.run_script(lines, 300 * MASTER_HZ)
    wall = time.perf_counter() - t0
    probe.close()
    assert done and "RUN PALT: done" in s.transcript, s.transcript[-400:]
    c86, c85 = m.main.cpu, m.servo.cpu
    sig = (c86.cycles, c86.busy_cycles, c86.instructions, c85.cycles, c85.instructions, sink.sha.hexdigest(),
           tuple(tuple(b) for b in m.bridge.arm.blocks_mm()))
    return sig, wall, sink.count, m.clock.now / MASTER_HZ


def main() -> int:
    runs = []
    for name, reference in (("fast", False), ("fast again", False), ("reference", True)):
        sig, wall, records, emulated = signature(reference)
        runs.append(sig)
        print(f"{name:10s}: 8086 {sig[0]}/{sig[1]}/{sig[2]}, 8085 {sig[3]}/{sig[4]}, trace {sig[5][:16]}... "
              f"({records} records), {emulated:.2f} emulated s traced in {wall:.1f} wall s")
    print(f"blocks (mm): {runs[0][6]}")
    same = all(r == runs[0] for r in runs)
    print("identical: the fast path twice and the reference path" if same else "DIFFERENT")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
