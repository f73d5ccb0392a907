"""The physics step as native code (sim/stepper.py) against the bridge's
Python steps, the reference: the same drive inputs give the same floats,
encoder counts, switches, and part-sensor changes at the same times."""
import random

import numpy as np

from scara86.emulator import board as B
from scara86.emulator.chips import servo_io as SIO
from scara86.emulator.clock import MASTER_HZ, Clock
from scara86.sim import params as P
from scara86.sim import stepper as S
from scara86.sim.arm import POWER_ON_POSE, Arm
from scara86.sim.bridge import ServoBridge
from scara86.sim.cell import WorkCell


def rig(native: bool):
    clock = Clock()
    io = SIO.ServoIO()
    arm = Arm(initial=POWER_ON_POSE)
    bridge = ServoBridge(clock, io, arm, native=native)
    cell = WorkCell(arm)
    seen = []
    cell.on_part = lambda level: seen.append((clock.now, level))
    bridge.attach_cell(cell)
    return clock, io, arm, bridge, cell, seen


def drive(seed: int, native: bool, calls=None):
    """A minute's worth of servo outputs in 1-3 ms slices: amplifiers on and
    off, random DAC codes, the brake, the gripper's valve, blocks dropped
    into the nest (which breaks the beam)."""
    rng = random.Random(seed)
    clock, io, arm, bridge, cell, seen = rig(native)
    if calls is not None:
        real = S.advance
        S.advance = lambda *a: (calls.append(1), real(*a))[1]
    try:
        for k in range(400):
            for axis in range(B.NAXES):
                if rng.random() < 0.2:
                    io.regs[SIO.ROW_AMP, axis] = rng.choice((0, B.AMP_ON, B.AMP_ON | B.AMP_BRAKE_OFF))
                if rng.random() < 0.5:
                    io.regs[SIO.ROW_DAC, axis] = rng.randrange(0x700, 0x900)
            if rng.random() < 0.03:
                io.regs[SIO.ROW_AMP, B.GRIP_SLOT] ^= B.AMP_ON
            if k in (50, 200) and cell.delivered < arm.parts:
                cell.deliver(clock.now / MASTER_HZ)
            if k == 120:
                arm.drop_part(0, *(v + 0.2 for v in P.INFEED))      # taken out of the nest: the beam clears
            clock.fire_due(clock.now + rng.choice((1, 2, 3)) * MASTER_HZ // 1000)
    finally:
        if calls is not None:
            S.advance = real
    return (arm.data.qpos.tobytes(), arm.data.qvel.tobytes(), io.regs.tolist(), bridge.steps, seen,
            arm.gripper_closed)


def test_the_native_steps_give_the_python_steps_run():
    calls = []
    native = drive(1, True, calls)
    reference = drive(1, False)
    assert native == reference
    assert calls                                       # (the native steps did run)
    assert native[3] > 1000 and len(native[4]) >= 2    # the beam broke and cleared, at the same ticks


def test_an_observer_beside_the_cells_puts_the_steps_back_in_python():
    # Any other observer must see every step: the native steps stand aside.
    clock, io, arm, bridge, cell, seen = rig(True)
    times = []
    bridge.observers.append(lambda br: times.append(clock.now))
    clock.fire_due(clock.now + MASTER_HZ // 100)
    assert len(times) == 20 and times == [bridge.tick * (k + 1) for k in range(20)]
    bridge.observers.remove(bridge.observers[-1])
    n = len(times)
    clock.fire_due(clock.now + MASTER_HZ // 100)
    assert len(times) == n and bridge.steps == 40


def test_a_valve_switch_is_a_python_step():
    # The arm's actuators follow the valve from Python (Arm.set_gripper): the
    # native steps stop there.
    clock, io, arm, bridge, cell, seen = rig(True)
    clock.fire_due(clock.now + MASTER_HZ // 100)
    io.regs[SIO.ROW_AMP, B.GRIP_SLOT] = B.AMP_ON
    assert S.advance(bridge._ph, clock.now + MASTER_HZ) == S.NOT_YET
    assert bridge._ph[S.STOPPED] == S.GRIP_SWITCHED and not arm.gripper_closed
    clock.fire_due(clock.now + MASTER_HZ // 100)
    assert arm.gripper_closed and bridge.steps == 40
    assert np.isfinite(arm.data.qpos).all()
