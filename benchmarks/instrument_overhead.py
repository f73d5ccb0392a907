"""What the instruments cost: the real-time factor with tracing off, with
--trace (every record, to a file), with --vcd, and with servo-timing's
probe, in one run; and off against the build before the instruments
existed (the same workload in a git worktree of PRE_INSTRUMENTS), to show
that a machine without a probe runs as fast as one that never had the hooks.

The workload: the demo's script (examples/palletize.txt) for SECONDS
emulated seconds (boot, ZERO-RETURN, the first picks), both boards and the
arm.  Off and the old build alternate ROUNDS times, so the machine's load
drifting hits both alike; the spread of those rounds is the noise.

    python benchmarks/instrument_overhead.py [--seconds S] [--rounds N]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRE_INSTRUMENTS = "9d3ccad"        # the last commit without emulator/probe.py

HARNESS = r"""
import sys, time
sys.path.insert(0, sys.argv[1])
from emulator.clock import MASTER_HZ
from emulator.console import ConsoleSession
from emulator.machine import Machine
from emulator.romimage import load, load_servo
from emulator.symbols import SymbolMap
from sim.arm import POWER_ON_POSE, Arm
root, seconds, mode, out = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
rom = root + "/firmware/images/main.rom"
m = Machine(load(rom), symbols=SymbolMap.beside(rom), servo_rom=load_servo(root + "/firmware/images/servo.rom"),
            arm=Arm(initial=POWER_ON_POSE))
probe = None
if mode != "off":
    from emulator.probe import Probe
    if mode == "trace":
        from tools.trace import TraceWriter
        sink = TraceWriter(out)
    elif mode == "vcd":
        from tools.vcd import VCDSink
        sink = VCDSink(out, m)
    else:
        from tools.servotiming import TimingSink
        sink = TimingSink(m)
    probe = Probe(m, [sink])
lines = open(root + "/examples/palletize.txt").read().splitlines()
t0 = time.perf_counter()
ConsoleSession(m).run_script(lines, int(seconds * MASTER_HZ))
if probe is not None:
    probe.close()
wall = time.perf_counter() - t0
print(m.clock.now / MASTER_HZ / wall, m.main.cpu.instructions, m.servo.cpu.instructions)
"""


def run(root: str, seconds: float, mode: str, out: str) -> tuple:
    r = subprocess.run([sys.executable, "-c", HARNESS, root, str(seconds), mode, out],
                       capture_output=True, text=True, env={**os.environ, "PYTHONHASHSEED": "0"})
    if r.returncode:
        raise SystemExit(f"{mode} run in {root} failed:\n{r.stderr[-2000:]}")
    factor, i86, i85 = r.stdout.split()
    return float(factor), int(i86), int(i85)


def old_build(tmp: str) -> str | None:
    path = os.path.join(tmp, "pre-instruments")
    r = subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", path, PRE_INSTRUMENTS],
                       capture_output=True, text=True)
    return path if r.returncode == 0 else None


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = old_build(tmp)
        try:
            off, before = [], []
            for _ in range(a.rounds):
                off.append(run(ROOT, a.seconds, "off", "")[0])
                if old:
                    before.append(run(old, a.seconds, "off", "")[0])
            trace_file = os.path.join(tmp, "t.jsonl")
            trace = run(ROOT, a.seconds, "trace", trace_file)[0]
            size = os.path.getsize(trace_file)
            with open(trace_file) as f:
                records = sum(1 for _ in f)
            vcd_file = os.path.join(tmp, "w.vcd")
            vcd = run(ROOT, a.seconds, "vcd", vcd_file)[0]
            timing = run(ROOT, a.seconds, "timing", "")[0]
        finally:
            if old:
                subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", old], capture_output=True)
    m_off = statistics.median(off)
    print(f"instrument overhead: the demo's first {a.seconds:g} emulated s, real-time factor (median of {a.rounds}):")
    print(f"  off (no probe)                 x{m_off:.2f}   rounds {', '.join(f'{v:.2f}' for v in off)}")
    if before:
        m_before = statistics.median(before)
        spread = (max(off + before) - min(off + before)) / m_off
        print(f"  build before the instruments   x{m_before:.2f}   rounds {', '.join(f'{v:.2f}' for v in before)}")
        print(f"  off / before: {m_off / m_before:.3f} (the rounds' spread is {100 * spread:.1f} %: "
              f"{'within' if abs(m_off / m_before - 1) <= spread else 'beyond'} the noise)")
    else:
        print(f"  (no git worktree of {PRE_INSTRUMENTS}: the comparison with the old build is left out)")
    print(f"  --trace (every record)         x{trace:.2f}   {m_off / trace:.2f} times slower; "
          f"{records} records, {size / 1e6:.0f} MB ({size / records:.0f} bytes a record)")
    print(f"  --vcd                          x{vcd:.2f}   {m_off / vcd:.2f} times slower")
    print(f"  servo-timing's probe           x{timing:.2f}   {m_off / timing:.2f} times slower")
    return 0


if __name__ == "__main__":
    sys.exit(main())
