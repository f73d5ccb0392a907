"""No false alarm: the demo looped for ten emulated minutes (the palletizing
program and PALB carrying the blocks back, 7 times each:
examples/palletize_loop.txt) with nothing broken on purpose.  Prints the
runs that finished, the findings the controller made (its console's stop
and warning lines, and the fault log read from the CMOS store, which must
both be empty) and the wall time; exit 0 only if every run finished and
nothing was found.

    .venv/bin/python benchmarks/false_alarms.py [--seconds 700]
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
from scara86.tools.elog import entries  # noqa: E402
from scara86.tools.faultwatch import TEXTS  # noqa: E402
from tests.conftest import MAIN_ROM  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=700.0, help="emulated seconds at most (default 700)")
    a = ap.parse_args()
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm(initial=POWER_ON_POSE))
    s = ConsoleSession(m)
    with open(os.path.join(ROOT, "examples", "palletize_loop.txt")) as f:
        lines = script_lines(f.read())
    t0 = time.perf_counter()
    finished = s.run_script(lines, int(a.seconds * MASTER_HZ))
    wall = time.perf_counter() - t0
    text = s.transcript
    runs = text.count(": done, 1 time")
    wanted = sum(1 for ln in lines if ln.startswith("RUN "))
    told = [ln for ln in text.split("\n") if ln.startswith(("?", "!")) and any(t in ln for t in TEXTS)]
    log = entries(bytes(m.main.nvram.data))
    logged = [] if log is None else log["entries"]
    print(f"emulated {m.clock.now / MASTER_HZ:.1f} s in {wall:.0f} s wall; the script "
          f"{'finished' if finished else 'did not finish'}: {runs} of {wanted} runs done")
    print(f"findings told: {len(told)}" + "".join(f"\n  {ln}" for ln in told))
    print(f"fault log entries: {len(logged)}" + "".join(f"\n  {e}" for e in logged))
    m.power_off()
    return 0 if finished and runs == wanted and not told and not logged else 1


if __name__ == "__main__":
    sys.exit(main())
