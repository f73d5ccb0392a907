"""The parts broken on purpose where they are (sim/stepper.py's fault
table): each kind changes what the physics gives or takes, the way the
part would; the native steps and the Python steps agree under faults too."""
import math

import numpy as np

from scara86.emulator import board as B
from scara86.emulator.chips import servo_io as SIO
from scara86.emulator.clock import MASTER_HZ
from scara86.sim import stepper as S

from .test_stepper import rig

J1, J2, Z = 0, 1, 2


def run(bridge, clock, ms: float) -> None:
    clock.fire_due(clock.now + round(ms * MASTER_HZ / 1000))


def driven(native=True, volts=2.0, axis=J1):
    """The rig with one axis' amplifier on, driven at `volts`."""
    clock, io, arm, bridge, cell, seen = rig(native)
    io.regs[SIO.ROW_AMP, axis] = B.AMP_ON | B.AMP_BRAKE_OFF
    io.regs[SIO.ROW_DAC, axis] = SIO.DAC_ZERO + round(volts / SIO.VOLTS_PER_LSB)
    return clock, io, arm, bridge


def count(io, axis):
    return int(io.regs[SIO.ROW_COUNT, axis])


def test_a_dead_encoder_holds_its_count_and_then_misses_what_moved():
    clock, io, arm, bridge = driven()
    run(bridge, clock, 50)
    held = count(io, J1)
    bridge.broken[J1, S.F_ENC] = S.ENC_DEAD
    q = arm.q()[J1]
    run(bridge, clock, 50)
    assert count(io, J1) == held and arm.q()[J1] != q          # the joint moved, the counter did not
    moved = round((arm.q()[J1] - q) * bridge.drives[J1].counts_per_unit)
    bridge.broken[J1, S.F_ENC] = S.ENC_OK
    run(bridge, clock, 0.5)
    true = round((arm.q()[J1] - bridge.q0[J1]) * bridge.drives[J1].counts_per_unit) & 0xFFFF
    assert abs(((true - count(io, J1)) & 0xFFFF) - moved) <= 60  # it counts on, short of what it missed
    assert moved > 100


def test_a_stuck_encoder_reads_its_value_and_a_jump_stays():
    clock, io, arm, bridge = driven()
    bridge.broken[J1, S.F_ENC], bridge.broken[J1, S.F_ARG] = S.ENC_STUCK, 0x1234
    run(bridge, clock, 20)
    assert count(io, J1) == 0x1234
    bridge.broken[J1, S.F_ENC] = S.ENC_OK
    run(bridge, clock, 0.5)
    before = count(io, J1)
    bridge.broken[J1, S.F_OFFS] += 1000
    run(bridge, clock, 0.5)
    assert 990 < (count(io, J1) - before) & 0xFFFF < 1100


def test_a_noisy_encoder_scatters_about_the_true_count():
    clock, io, arm, bridge = driven(volts=0.0)
    io.regs[SIO.ROW_AMP, J1] = 0                             # standing still
    run(bridge, clock, 2)
    still = count(io, J1)
    bridge.broken[J1, S.F_ENC], bridge.broken[J1, S.F_ARG], bridge.broken[J1, S.F_RNG] = S.ENC_NOISY, 30, 12345
    readings = []
    for _ in range(200):
        run(bridge, clock, 0.5)
        readings.append(((count(io, J1) - still + 0x8000) & 0xFFFF) - 0x8000)
    assert max(readings) <= 31 and min(readings) >= -31
    assert len(set(readings)) > 30 and abs(np.mean(readings)) < 6


def test_a_stuck_converter_and_a_tripped_amplifier():
    clock, io, arm, bridge = driven(volts=0.0)
    bridge.broken[J1, S.F_DAC], bridge.broken[J1, S.F_DAC_CODE] = 1, SIO.DAC_ZERO + 400   # stuck at +2 V
    run(bridge, clock, 30)
    assert bridge.efforts()[J1] > 10 and arm.q()[J1] > bridge.q0[J1]
    bridge.broken[J1, S.F_DAC] = 0
    bridge.broken[J1, S.F_AMP] = 1
    io.regs[SIO.ROW_DAC, J1] = SIO.DAC_ZERO + 1000
    run(bridge, clock, 1)
    assert bridge.efforts()[J1] == 0.0
    assert io.regs[SIO.ROW_SWITCHES, J1] & B.SW_AMP_FAULT       # its fault line, on the switches byte
    assert not io.regs[SIO.ROW_SWITCHES, J2] & B.SW_AMP_FAULT


def test_a_brake_that_does_not_release_holds_the_quill():
    clock, io, arm, bridge = driven(volts=-3.0, axis=Z)
    bridge.broken[Z, S.F_BRAKE] = 1
    z = arm.q()[Z]
    run(bridge, clock, 100)
    assert abs(arm.q()[Z] - z) < 1e-4                         # (the motor pushes; the brake wins)
    bridge.broken[Z, S.F_BRAKE] = 0
    run(bridge, clock, 100)
    assert abs(arm.q()[Z] - z) > 1e-3


def test_stuck_switches():
    clock, io, arm, bridge = driven(volts=0.0)
    bridge.broken[J2, S.F_SW_ON] = B.SW_UPPER
    run(bridge, clock, 1)
    assert io.regs[SIO.ROW_SWITCHES, J2] & B.SW_UPPER
    home = io.regs[SIO.ROW_SWITCHES, J1] & B.SW_HOME
    bridge.broken[J1, S.F_SW_OFF if home else S.F_SW_ON] = B.SW_HOME
    run(bridge, clock, 1)
    assert (io.regs[SIO.ROW_SWITCHES, J1] & B.SW_HOME) != home


def test_an_overloaded_joint_moves_slower_and_recovers():
    speeds = []
    for times in (0, 10):
        clock, io, arm, bridge = driven(volts=2.0)
        bridge.broken[J1, S.F_DRAG] = round(times * bridge.drives[J1].viscous / S.DRAG_UNIT)
        run(bridge, clock, 200)
        speeds.append(arm.q()[J1] - bridge.q0[J1])
        if times:
            damping = arm.model.dof_damping[int(bridge._k[J1, S.K_VADR])]
            bridge.broken[J1, S.F_DRAG] = 0
            bridge.drag_ended(J1)
            run(bridge, clock, 1)
            after = arm.model.dof_damping[int(bridge._k[J1, S.K_VADR])]
            assert math.isclose(after, bridge.drives[J1].viscous) and damping > 5 * after
    assert speeds[1] < 0.7 * speeds[0]


def test_the_supply_cut_stops_every_amplifier_and_drops_the_brake():
    clock, io, arm, bridge = driven(volts=3.0)
    io.regs[SIO.ROW_AMP, Z] = B.AMP_ON | B.AMP_BRAKE_OFF
    run(bridge, clock, 2)
    io.power_in(False)
    run(bridge, clock, 1)
    assert bridge.efforts()[J1] == 0.0 and not math.isnan(bridge._caught[Z])


def faulty_drive(native: bool):
    clock, io, arm, bridge = driven(native, volts=1.5)
    io.regs[SIO.ROW_AMP, Z] = B.AMP_ON | B.AMP_BRAKE_OFF
    io.regs[SIO.ROW_DAC, Z] = SIO.DAC_ZERO - 300
    plan = {10: (J1, S.F_ENC, S.ENC_NOISY), 11: (J1, S.F_ARG, 40), 12: (J1, S.F_RNG, 99),
            30: (J2, S.F_DAC, 1), 31: (J2, S.F_DAC_CODE, SIO.DAC_ZERO + 200), 50: (Z, S.F_BRAKE, 1),
            70: (J1, S.F_ENC, S.ENC_DEAD), 90: (J2, S.F_DRAG, 40_000_000), 100: (Z, S.F_BRAKE, 0)}
    for k in range(140):
        if k in plan:
            axis, col, v = plan[k]
            bridge.broken[axis, col] = v
        run(bridge, clock, 1.5)
    return arm.data.qpos.tobytes(), io.regs.tolist(), bridge.broken.tolist()


def test_the_native_steps_agree_with_python_under_faults():
    assert faulty_drive(True) == faulty_drive(False)
