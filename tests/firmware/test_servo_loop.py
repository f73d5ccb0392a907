"""The servo firmware in closed loop with the arm: the 8085's PID through
the servo I/O block, the bridge and MuJoCo, and back."""
import struct

import pytest

from emulator import board as B
from emulator.clock import MASTER_HZ
from emulator.machine import Machine
from emulator.romimage import load_servo
from sim import params as P
from sim.arm import Arm
from tests.conftest import MAIN_ROM, make_rom
from tools.servotiming import default_map, isr_durations

L = B.DPRAM_LAYOUT
A = B.DPRAM_AXIS
SERVO_ROM = MAIN_ROM.with_name("servo.rom")
# The gains tuned for the arm (sim/params.py): Kp, Kd, Ki shift, bias (docs/dpram.md)
GAINS = [tuple(v & 0xFF for v in g) for g in P.DEFAULT_GAINS]


class Rig:
    """Both boards and the arm; the host plays the main board's part in the
    dual-port RAM (as the motion planner will)."""

    def __init__(self, initial=(0, 0, 0, 0), flimit=30000):
        self.m = Machine(make_rom(b"\xf4"), servo_rom=load_servo(str(SERVO_ROM)),
                         arm=Arm(initial=initial, blocks=0))
        self.dp = self.m.servo.dpram
        self.run(0.05)                                   # the servo board boots
        for i, g in enumerate(GAINS):
            at = self.block(i) + A["AX_KP"]
            self.dp[at:at + 4] = bytes(g)
        self.dp[L["DP_FLIMIT"]:L["DP_FLIMIT"] + 2] = flimit.to_bytes(2, "little")

    def run(self, seconds):
        self.m.run(self.m.clock.now + int(seconds * MASTER_HZ))

    @staticmethod
    def block(axis):
        return L["DP_AXIS"] + A["AX_SIZE"] * axis

    def setpoint(self, axis, counts):
        at = self.block(axis) + A["AX_SETPT"]
        self.dp[at:at + 2] = (counts & 0xFFFF).to_bytes(2, "little")

    def servo(self, mask):
        self.dp[L["DP_SERVO"]] = mask

    def actual(self, axis):
        at = self.block(axis) + A["AX_ACTUAL"]
        return struct.unpack("<i", bytes(self.dp[at:at + 4]))[0]

    def ferr(self, axis):
        at = self.block(axis) + A["AX_FERR"]
        return struct.unpack("<h", bytes(self.dp[at:at + 2]))[0]

    @property
    def q(self):
        return self.m.bridge.arm.q()


def test_every_axis_settles_on_its_setpoint():
    r = Rig()
    steps = [1500, -1500, 3000, 1200]                     # counts: 1.35 deg, 1.7 deg, 15 mm, 2.2 deg
    for axis, s in enumerate(steps):
        r.setpoint(axis, s)
    r.servo(0x0F)
    r.run(2.0)
    for axis, s in enumerate(steps):
        d = P.DRIVES[axis]
        assert abs(r.ferr(axis)) <= 3, (d.name, r.ferr(axis))
        assert r.actual(axis) == pytest.approx(s, abs=3)
        assert r.q[axis] * d.counts_per_unit == pytest.approx(s, abs=4)   # the arm is really there
    assert r.dp[L["DP_FAULT"]] == 0


def test_the_brake_holds_z_when_the_loop_is_open():
    r = Rig()
    r.setpoint(2, 4000)
    r.servo(0x04)
    r.run(2.0)
    z = r.q[2]
    assert z == pytest.approx(4000 / P.DRIVES[2].counts_per_unit, abs=2e-5)
    r.servo(0x00)                                         # amplifier off, brake on
    r.run(0.5)
    assert abs(r.q[2] - z) < 2e-4


def test_encoder_extension_survives_the_counters_wrap():
    r = Rig()
    r.servo(0x01)
    target = 0
    for _ in range(20):                                   # 20 x 2000 counts: past 32767
        target += 2000
        r.setpoint(0, target)
        r.run(0.15)
    r.run(1.0)
    assert target > 32767
    assert r.actual(0) == pytest.approx(target, abs=3)     # 32-bit, not wrapped
    assert r.q[0] * P.DRIVES[0].counts_per_unit == pytest.approx(target, abs=4)


def test_following_error_fault_stops_everything_and_raises_irq3():
    r = Rig(flimit=500)
    r.servo(0x0F)
    r.run(0.05)
    r.setpoint(1, 5000)                                   # J2 jumps far beyond the limit
    r.run(0.02)
    assert r.dp[L["DP_FAULT"]] == 0x10 + 1 + 1            # following error, axis 1 (J2)
    assert r.dp[L["DP_SERVO"]] == 0
    io = r.m.servo.io
    assert all(not io.amplifier(i)["enabled"] for i in range(4))
    assert r.m.main.pic.irr & 0x08                        # IRQ3 requested at the 8259A (masked there)


def test_servo_interrupt_timing_is_measured_and_deterministic():
    """The figure benchmarks/servo_isr.py prints: the same ROM and inputs
    give the same T-states tick for tick."""
    runs = []
    for _ in range(2):
        r = Rig()
        r.setpoint(0, 800)
        r.servo(0x01)
        r.run(0.05)
        runs.append(isr_durations(r.m, 5, default_map()))
    assert runs[0] == runs[1] and all(d > 0 for d in runs[0])


def every_axis_moving():
    """All four axes under control, each on its way to a new setpoint: the
    servo interrupt's worst case (also benchmarks/servo_isr.py's)."""
    r = Rig()
    for axis in range(4):
        r.setpoint(axis, 800 * (1 if axis % 2 else -1))
    r.servo(0x0F)
    r.run(0.05)
    return r


def test_the_servo_interrupt_fits_its_period_with_every_axis_moving():
    r = every_axis_moving()
    durations = isr_durations(r.m, 20, default_map())
    assert max(durations) < B.SERVO_TICK_COUNT, durations      # no tick is late


@pytest.mark.parametrize("axis,per_tick,bound", [
    (0, 133, 60),      # J1 at 60 deg/s: within 60 counts (0.05 deg)
    (1, 107, 60),      # J2 at 60 deg/s
    (2, 20, 60),       # Z at 50 mm/s: within 0.3 mm
])
def test_a_setpoint_moving_every_servo_tick_is_followed(axis, per_tick, bound):
    """D acts on the error's change, so a steadily moving setpoint (as the
    interpolated setpoints of a planned move are) is followed closely."""
    r = Rig()
    r.servo(1 << axis)
    r.run(0.05)
    sp, worst = 0, 0
    for k in range(300):
        sp += per_tick
        r.setpoint(axis, sp)
        r.run(0.002)
        if k > 100:                                        # after the start's transient
            worst = max(worst, abs(r.ferr(axis)))
    assert worst < bound and r.dp[L["DP_FAULT"]] == 0
