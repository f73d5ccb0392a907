"""Two variants of the emulator over the same piece of the demo, in one
process and in turns, so that both figures share the machine's load (a
speed figure is a ratio within one run on a shared machine).

    from benchmarks.ab import compare
    compare({"before": setup_a, "after": setup_b}, seconds=25, rounds=2, report=fn)

`setup(machine)` is called before the run (return a context to report on,
or None), and the change it makes must be undone by the next setup; each
run goes through examples/palletize.txt (ZERO-RETURN, then palletizing)
for `seconds` emulated seconds.  `report(label, real_time_factor, machine,
context)` returns the run's line.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator.clock import MASTER_HZ  # noqa: E402
from scara86.emulator.console import ConsoleSession  # noqa: E402
from scara86.emulator.machine import Machine  # noqa: E402
from scara86.emulator.romimage import load, load_servo  # noqa: E402
from scara86.emulator.script import script_lines  # noqa: E402
from scara86.emulator.symbols import SymbolMap  # noqa: E402
from scara86.sim.arm import POWER_ON_POSE, Arm  # noqa: E402
from tests.conftest import MAIN_ROM  # noqa: E402


def demo_run(seconds: float, before_run=None) -> tuple:
    """(real-time factor, machine, what before_run(machine) returned)."""
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm(initial=POWER_ON_POSE))
    context = before_run(m) if before_run else None
    s = ConsoleSession(m)
    lines = script_lines(open(os.path.join(ROOT, "examples", "palletize.txt")).read())
    t0 = time.perf_counter()
    s.run_script(lines, int(seconds * MASTER_HZ))
    wall = time.perf_counter() - t0
    return m.clock.now / MASTER_HZ / wall, m, context


def compare(variants: dict, seconds: float, rounds: int, report) -> dict:
    """Run each variant `rounds` times in turns; print each run's line and
    the mean real-time factors.  Returns label -> mean factor."""
    figures = {label: [] for label in variants}
    for _ in range(rounds):
        for label, setup in variants.items():
            rt, m, context = demo_run(seconds, setup)
            figures[label].append(rt)
            print(report(label, rt, m, context), flush=True)
    means = {label: sum(v) / len(v) for label, v in figures.items()}
    (first, a), (last, b) = list(means.items())[0], list(means.items())[-1]
    print(f"mean real-time factor: {first} {a:.2f}, {last} {b:.2f} (x{b / a:.3f})")
    return means


def main(variants: dict, seconds: float, report, restore) -> int:
    """A benchmark's command line: --rounds N (2), then `compare`, then
    `restore()` whatever happened (the variants patch the emulator)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    try:
        compare(variants, seconds, args.rounds, report)
    finally:
        restore()
    return 0
