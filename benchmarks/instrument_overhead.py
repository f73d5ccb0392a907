"""What the instruments cost: the real-time factor with no probe, with
--trace (every record, to a file), with --vcd, and with servo-timing's
probe, in one run.  (With no probe nothing is tapped: the board's own
callbacks are the ones called.)

--trace is measured three ways: every record, every record gzip-compressed
(FILE.jsonl.gz), and the DAC filter (`--trace-filter "cpu=8085 dev=DAC"`:
the probe taps only the DAC registers).

The workload: the demo's script (examples/palletize.txt) for SECONDS
emulated seconds (boot, ZERO-RETURN, the first picks), both boards and the
arm.  The run with no probe is repeated ROUNDS times (first, so a compile
it pays is paid before the others); the spread of those rounds is the
noise.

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

HARNESS = r"""
import importlib, os, sys, time
sys.path.insert(0, sys.argv[1])
def mod(name):
    return importlib.import_module("scara86." + name)
MASTER_HZ = mod("emulator.clock").MASTER_HZ
ConsoleSession = mod("emulator.console").ConsoleSession
Machine = mod("emulator.machine").Machine
load, load_servo = mod("emulator.romimage").load, mod("emulator.romimage").load_servo
SymbolMap = mod("emulator.symbols").SymbolMap
POWER_ON_POSE, Arm = mod("sim.arm").POWER_ON_POSE, mod("sim.arm").Arm
root, seconds, mode, out = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
rom = root + "/firmware/images/main.rom"
m = Machine(load(rom), symbols=SymbolMap.beside(rom), servo_rom=load_servo(root + "/firmware/images/servo.rom"),
            arm=Arm(initial=POWER_ON_POSE))
probe = None
if mode != "off":
    Probe = mod("emulator.probe").Probe
    if mode == "trace":
        sink = mod("tools.trace").TraceWriter(out)
    elif mode == "trace-dac":
        tr = mod("tools.trace")
        sink = tr.TraceWriter(out, tr.TraceFilter(["cpu=8085 dev=DAC"]))
    elif mode == "vcd":
        sink = mod("tools.vcd").VCDSink(out, m)
    else:
        sink = mod("tools.servotiming").TimingSink(m)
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


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rounds", type=int, default=3, help="runs with no probe (the noise)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        off = [run(ROOT, a.seconds, "off", "")[0] for _ in range(a.rounds)]
        trace_file = os.path.join(tmp, "t.jsonl")
        trace = run(ROOT, a.seconds, "trace", trace_file)[0]
        size = os.path.getsize(trace_file)
        with open(trace_file) as f:
            records = sum(1 for _ in f)
        gz_file = os.path.join(tmp, "t.jsonl.gz")
        trace_gz = run(ROOT, a.seconds, "trace", gz_file)[0]
        gz_size = os.path.getsize(gz_file)
        dac_file = os.path.join(tmp, "dac.jsonl")
        dac = run(ROOT, a.seconds, "trace-dac", dac_file)[0]
        with open(dac_file) as f:
            dac_records = sum(1 for _ in f)
        vcd_file = os.path.join(tmp, "w.vcd")
        vcd = run(ROOT, a.seconds, "vcd", vcd_file)[0]
        timing = run(ROOT, a.seconds, "timing", "")[0]
    m_off = statistics.median(off)
    spread = (max(off) - min(off)) / m_off
    print(f"instrument overhead: the demo's first {a.seconds:g} emulated s, real-time factor:")
    print(f"  no probe (median of {a.rounds})      x{m_off:.2f}   rounds {', '.join(f'{v:.2f}' for v in off)} "
          f"(spread {100 * spread:.0f} %)")
    print(f"  --trace (every record)         x{trace:.2f}   {m_off / trace:.2f} times slower; "
          f"{records} records, {size / 1e6:.0f} MB ({size / records:.0f} bytes a record)")
    print(f"  --trace FILE.jsonl.gz          x{trace_gz:.2f}   {m_off / trace_gz:.2f} times slower; "
          f"{gz_size / 1e6:.1f} MB ({100 * gz_size / size:.0f} % of the plain file)")
    print(f"  --trace-filter 'cpu=8085 dev=DAC'  x{dac:.2f}   {m_off / dac:.2f} times slower; {dac_records} records")
    print(f"  --vcd                          x{vcd:.2f}   {m_off / vcd:.2f} times slower")
    print(f"  servo-timing's probe           x{timing:.2f}   {m_off / timing:.2f} times slower")
    return 0


if __name__ == "__main__":
    sys.exit(main())
