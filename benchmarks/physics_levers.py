"""What the physics steps cost that the demo may not need, one lever at a
time (issue 31, item 3): the whole demo with MuJoCo's options as the model
has them, then with each lever pulled alone, in one process; for each run
MuJoCo's own timer of its mj_step calls, the steps, and where the nine
blocks ended up against the model as it is (the goal: a lever that moves no
block by more than 0.01 mm).  Nothing here changes the model for anyone
else: a lever is applied to the run's own MjModel after it is built.

Levers:
- noslip 0: no noslip iterations (the model: 4), whatever is gripped;
- pyramidal: the friction cone as pyramids instead of the model's elliptic
  (fewer rows when few contacts, more when many: measured, not assumed);
- noslip gripped: the model's noslip iterations only while the gripper is
  closed (the switch is Python's already: sim/bridge.py).
(Not yet here: the resting blocks' contacts, and collision pairs that can
never touch -- each needs the model's own change, not an option.)

    python benchmarks/physics_levers.py
"""
from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import mujoco  # noqa: E402

from benchmarks.realtime_factor import machine  # noqa: E402
from scara86.emulator.clock import MASTER_HZ  # noqa: E402
from scara86.emulator.console import ConsoleSession  # noqa: E402
from scara86.tools.demo import DEMO_PROGRAM  # noqa: E402


def noslip_off(model):
    model.opt.noslip_iterations = 0


def pyramidal(model):
    model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL


def noslip_gripped(model, arm):
    """The model's noslip iterations only while the gripper is closed."""
    n = model.opt.noslip_iterations
    model.opt.noslip_iterations = n if arm.gripper_closed else 0
    grip = arm.set_gripper

    def set_gripper(closed):
        grip(closed)
        model.opt.noslip_iterations = n if closed else 0
    arm.set_gripper = set_gripper


LEVERS = {"as the model is": None, "noslip 0": noslip_off, "pyramidal": pyramidal,
          "noslip gripped": noslip_gripped}


def run(lever) -> tuple:
    m = machine()
    model, data = m.bridge.arm.model, m.bridge.arm.data
    if lever is noslip_gripped:
        lever(model, m.bridge.arm)
    elif lever is not None:
        lever(model)
    timer = data.timer[mujoco.mjtTimer.mjTIMER_STEP]
    s = ConsoleSession(m)
    t0 = time.perf_counter()
    done = s.run_script(open(DEMO_PROGRAM).read().splitlines(), 300 * MASTER_HZ)
    wall = time.perf_counter() - t0
    assert done and "RUN PALT: done" in s.transcript, s.transcript[-400:]
    from scara86.tools.session import _robot
    blocks = _robot(m)["blocks_mm"]
    return wall, timer.duration, timer.number, blocks


def main() -> int:
    run(None)                                   # (a first run warms what a first run warms; not counted)
    base = None
    for label, lever in LEVERS.items():
        wall, mj, steps, blocks = run(lever)
        if base is None:
            base = (mj, blocks)
            moved = ""
        else:
            worst = max(max(abs(a - b) for a, b in zip(p, q)) for p, q in zip(blocks, base[1]))
            moved = (f"; blocks moved up to {worst:.3f} mm from the model's run "
                     f"({'within' if round(worst, 3) <= 0.01 else 'beyond'} 0.01 mm)")
        print(f"{label:>16}: mj_step {mj:.2f} s for {steps} steps ({1e6 * mj / max(steps, 1):.1f} us a step"
              f"{'' if base[0] == mj else f', x{base[0] / mj:.2f}'}), the whole run {wall:.2f} s{moved}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
