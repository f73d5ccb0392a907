"""The whole machine's real-time factor: emulated seconds per wall second.

Both boards and the arm in MuJoCo, the committed ROMs, through ZERO-RETURN
(every axis under closed-loop control in turn, the 8085's servo loop and
2 kHz physics all the way) and a wait at the prompt.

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


def main() -> int:
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm(initial=POWER_ON_POSE))
    s = ConsoleSession(m)
    t0 = time.perf_counter()
    done = s.run_script(["ZERO-RETURN"], 120 * MASTER_HZ)
    wall = time.perf_counter() - t0
    emulated = m.clock.now / MASTER_HZ
    assert done and "all axes homed" in s.transcript
    print(f"ZERO-RETURN session: {emulated:.2f} emulated s in {wall:.2f} wall s: "
          f"real-time factor {emulated / wall:.2f}")
    print(f"  8086 {m.main.cpu.cycles} clocks ({m.main.cpu.busy_cycles} busy), "
          f"8085 {m.servo.cpu.cycles} T-states, physics {m.bridge.steps} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
