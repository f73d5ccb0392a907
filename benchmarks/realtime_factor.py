"""The whole machine's real-time factor: emulated seconds per wall second.

Both boards and the arm in MuJoCo, the committed ROMs, through the demo
(examples/palletize.txt: ZERO-RETURN, then the palletizing program: every
axis under closed-loop control, the setpoint ring streaming, the 8085's
servo loop and 2 kHz physics all the way).  Also prints how busy each CPU
was: the 8086 (planning and the console) and the 8085 (the servo loop).

    python benchmarks/realtime_factor.py
"""
from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from emulator.clock import MASTER_HZ  # noqa: E402
from emulator.console import ConsoleSession  # noqa: E402
from emulator.machine import Machine  # noqa: E402
from emulator.romimage import load, load_servo  # noqa: E402
from emulator.symbols import SymbolMap  # noqa: E402
from sim.arm import POWER_ON_POSE, Arm  # noqa: E402
from tests.conftest import MAIN_ROM  # noqa: E402
from tools.demo import DEMO_PROGRAM  # noqa: E402


def main() -> int:
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm(initial=POWER_ON_POSE))
    s = ConsoleSession(m)
    lines = open(DEMO_PROGRAM).read().splitlines()
    t0 = time.perf_counter()
    done = s.run_script(lines, 300 * MASTER_HZ)
    wall = time.perf_counter() - t0
    emulated = m.clock.now / MASTER_HZ
    assert done and "RUN PALT: done" in s.transcript, s.transcript[-400:]
    print(f"the demo (homing + palletizing 9 blocks): {emulated:.2f} emulated s in {wall:.2f} wall s: "
          f"real-time factor {emulated / wall:.2f}")
    c86, c85 = m.main.cpu, m.servo.cpu
    print(f"  8086 {c86.cycles} clocks, {100 * c86.busy_cycles / c86.cycles:.0f} % busy; "
          f"8085 {c85.cycles} T-states, {100 * c85.busy_cycles / c85.cycles:.0f} % busy; "
          f"physics {m.bridge.steps} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
