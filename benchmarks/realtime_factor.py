"""The whole machine's real-time factor, and where its wall time goes.

Both boards and the arm in MuJoCo, the committed ROMs:
1. the demo (examples/palletize.txt via tools/demo.py's program:
   ZERO-RETURN, then palletizing nine blocks: every axis under closed-loop
   control, the setpoint ring streaming, the 8085's servo loop and the
   physics all the way);
2. an idle console: booted to the prompt, then 20 s with nothing typed
   (the servo loop holding the arm, the 8086 in HLT between its ticks).
The demo runs twice, through the reference (Python) paths of both CPUs
first (the "before") and then the native ones, with the run's signature
(the same both ways).
For each: emulated seconds per wall second, each CPU's emulated MHz (its
clocks per wall second spent running it, busy clocks only) beside its
ceiling, MuJoCo steps per second, and the wall time split by part, the
reference's (before) and the native's (after) -- timed by wrapping each
part's entry point, with mj_step's share from MuJoCo's own timer (the
8085's native loop runs the physics steps itself), in second runs of the
same length: the wrappers' own cost stays out of the factors above.

Ceilings: the 8086 -- Unicorn with no hook at all on a C-shaped loop
(bcc-like frames, [BP+disp] operands, a CALL), its instructions per second
times the clocks per instruction our model charges for the same loop; the
8085 -- the reference Python core alone, and the native loop alone, on
benchmarks/i8085_speed.py's servo-like loop.

The ceiling ratio (issue 31's goal: <= 1.5): the native run's wall time
over the sum of its parts' ceilings for the same work, all measured in
this run -- the physics alone (MuJoCo's own timer of the run's mj_step
calls), the 8086's busy clocks at Unicorn's bare rate, the 8085's at the
native loop's rate alone.  1.0 would be a machine that costs nothing but
its parts.

"Reference" is SCARA86_REFERENCE=1: both CPUs through their Python
paths (the 8086's block hook, the 8085's core); "native" the default.

    python benchmarks/realtime_factor.py [--idle-seconds S]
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
from scara86.emulator.cpu import fasthook  # noqa: E402
from scara86.emulator.machine import Machine  # noqa: E402
from scara86.emulator.romimage import load, load_servo  # noqa: E402
from scara86.emulator.symbols import SymbolMap  # noqa: E402
from scara86.sim.arm import POWER_ON_POSE, Arm  # noqa: E402
from tests.conftest import MAIN_ROM  # noqa: E402
from scara86.tools.demo import DEMO_PROGRAM  # noqa: E402


def machine(reference: bool = False) -> Machine:
    with fasthook.path(reference):
        return Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                       servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm(initial=POWER_ON_POSE))


class Split:
    """Wall time per part, by wrapping each part's entry point on `m`; and
    MuJoCo's own timer for mj_step, wherever it is called from (the 8085's
    native loop runs the physics steps itself: sim/stepper.py)."""

    MJ = "MuJoCo mj_step"
    PARTS = ("8086", "8085", MJ, "bridge (the rest of the physics)", "other events + glue")

    def __init__(self, m):
        import mujoco
        self.t = dict.fromkeys(self.PARTS, 0.0)
        self._stack = []          # the parts running, innermost last: each timed exclusive of those inside it
        self._last = 0.0
        timer = m.bridge.arm.data.timer[mujoco.mjtTimer.mjTIMER_STEP]
        self._mj = lambda: timer.duration
        self._mj_last = self._mj()
        self._wrap(m.main.cpu, "run_until", "8086")
        self._wrap(m.servo.cpu, "run_until", "8085")      # (also inside the 8086's: its reads run the 8085)
        self._wrap(m.bridge, "catch_up", self.PARTS[3])    # (inside the 8085's, an event's, a quantum's end)

    def _account(self, now):
        """The time since the last transition to the part running, less what
        MuJoCo's timer counted meanwhile (mj_step's)."""
        mj = self._mj()
        d = mj - self._mj_last
        self._mj_last = mj
        self.t[self.MJ] += d
        if self._stack:
            self.t[self._stack[-1]] += now - self._last - d
        self._last = now

    def _wrap(self, obj, name, part):
        inner, stack = getattr(obj, name), self._stack
        clock = time.perf_counter

        def timed(*a):
            self._account(clock())
            stack.append(part)
            try:
                return inner(*a)
            finally:
                self._account(clock())
                stack.pop()
        setattr(obj, name, timed)

    def report(self, wall: float) -> str:
        self.t["other events + glue"] = wall - sum(v for k, v in self.t.items() if k != "other events + glue")
        return ", ".join(f"{k} {100 * v / wall:.0f} %" for k, v in self.t.items())


def demo(split: bool, reference: bool = False):
    m = machine(reference)
    parts = Split(m) if split else None
    s = ConsoleSession(m)
    lines = open(DEMO_PROGRAM).read().splitlines()
    t0 = time.perf_counter()
    done = s.run_script(lines, 300 * MASTER_HZ)
    wall = time.perf_counter() - t0
    assert done and "RUN PALT: done" in s.transcript, s.transcript[-400:]
    return m, wall, parts


def idle(seconds: float, split: bool):
    m = machine()
    s = ConsoleSession(m)
    s.run_script([], 30 * MASTER_HZ)                 # to the first prompt
    parts = Split(m) if split else None
    c86, c85 = m.main.cpu, m.servo.cpu
    start = (m.clock.now, c86.busy_cycles, c85.busy_cycles, m.bridge.steps)
    t0 = time.perf_counter()
    m.run(m.clock.now + int(seconds * MASTER_HZ))
    wall = time.perf_counter() - t0
    return m, wall, parts, start


def ceiling_8086() -> tuple:
    """(Unicorn alone in emulated MHz, our model on the same loop)."""
    from unicorn import UC_ARCH_X86, UC_MODE_16, Uc, x86_const
    from benchmarks.emulated_mhz import C_LOOP, c_shaped_loop
    _, busy, insns, wall, _ = c_shaped_loop()
    uc = Uc(UC_ARCH_X86, UC_MODE_16)
    uc.mem_map(0, 0x100000)
    uc.mem_write(0xF0000, C_LOOP)
    uc.reg_write(x86_const.UC_X86_REG_CS, 0xF000)       # (emu_start takes the linear address)
    n = 20_000_000
    t0 = time.perf_counter()
    uc.emu_start(0xF0000, 0xFFFFF, count=n)
    bare = n / (time.perf_counter() - t0)
    return bare * busy / insns / 1e6, busy / wall / 1e6


def ceiling_8085(native: bool = False) -> float:
    from benchmarks.i8085_speed import measure
    _, _, t, wall = measure(30.0 if native else 3.0, native)
    return t / wall / 1e6


def cpu_mhz(parts, busy86, busy85) -> str:
    t = parts.t
    return (f"8086 {busy86 / t['8086'] / 1e6:.2f} emulated MHz while running it (a real one: 5), "
            f"8085 {busy85 / t['8085'] / 1e6:.2f} (a real one: 3.072)")


def warm_up() -> None:
    """The native code compiled or loaded from numba's cache before any run
    is timed (a fresh checkout's first run compiles it: seconds, once)."""
    m = machine(False)
    m.run(m.clock.now + MASTER_HZ // 4)


def ceiling_ratio(wall: float, parts, busy86: int, busy85: int, bare86: float, native85: float) -> str:
    """wall / (physics alone + the 8086 bare + the 8085 native alone): the figures in emulated MHz."""
    mj = parts.t[Split.MJ]
    c86, c85 = busy86 / (bare86 * 1e6), busy85 / (native85 * 1e6)
    return (f"ceiling ratio {wall / (mj + c86 + c85):.2f} (wall {wall:.2f} s over the parts alone "
            f"{mj + c86 + c85:.2f} s: physics {mj:.2f}, 8086 bare {c86:.2f}, 8085 native {c85:.2f})")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--idle-seconds", type=float, default=20.0)
    args = ap.parse_args()
    warm_up()
    bare, ours = ceiling_8086()
    native85 = ceiling_8085(True)
    walls = {}
    for reference in (True, False):
        m, wall, _ = demo(False, reference)
        walls[reference] = wall
        emulated = m.clock.now / MASTER_HZ
        c = m.main.cpu
        paths = "reference (Python) paths" if reference else "native paths"
        print(f"the demo (homing + palletizing 9 blocks), {paths}: "
              f"{emulated:.2f} emulated s in {wall:.2f} wall s: real-time factor {emulated / wall:.2f}; "
              f"signature 8086 {c.cycles}/{c.busy_cycles}/{c.instructions}, "
              f"8085 {m.servo.cpu.cycles}/{m.servo.cpu.instructions}")
    for reference in (True, False):
        m2, wall2, parts = demo(True, reference)
        c86, c85 = m2.main.cpu, m2.servo.cpu
        print(f"split, {'reference (before)' if reference else 'native (after)'}: "
              f"8086 {c86.cycles} clocks, {100 * c86.busy_cycles / c86.cycles:.0f} % busy; "
              f"8085 {c85.cycles} T-states, {100 * c85.busy_cycles / c85.cycles:.0f} % busy; "
              f"MuJoCo {m2.bridge.steps / wall2:.0f} steps per wall s ({m2.bridge.steps} steps)")
        print(f"  {cpu_mhz(parts, c86.busy_cycles, c85.busy_cycles)}")
        print(f"  wall time: {parts.report(wall2)}")
        if not reference:
            print(f"  {ceiling_ratio(walls[False], parts, c86.busy_cycles, c85.busy_cycles, bare, native85)}")

    m, wall_idle, _, start = idle(args.idle_seconds, False)
    print(f"an idle console: {args.idle_seconds:.0f} emulated s in {wall_idle:.2f} wall s: "
          f"real-time factor {args.idle_seconds / wall_idle:.2f}")
    m, wall, parts, start = idle(args.idle_seconds, True)
    b86, b85 = m.main.cpu.busy_cycles - start[1], m.servo.cpu.busy_cycles - start[2]
    print(f"  {cpu_mhz(parts, b86, b85)}; MuJoCo {(m.bridge.steps - start[3]) / wall:.0f} steps per wall s")
    print(f"  wall time: {parts.report(wall)}")
    print(f"  {ceiling_ratio(wall_idle, parts, b86, b85, bare, native85)}")

    print(f"ceilings: the 8086 under Unicorn with no hook {bare:.0f} emulated MHz "
          f"(with our clock model, on the same loop: {ours:.1f}); "
          f"the 8085 alone: the reference core {ceiling_8085():.1f} emulated MHz, "
          f"the native loop {native85:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
