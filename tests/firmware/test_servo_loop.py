"""The servo firmware in closed loop with the arm: the 8085's PID through
the servo I/O block, the bridge and MuJoCo, and back."""
import math
import struct

import pytest

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load_servo
from scara86.sim import params as P
from scara86.sim.arm import Arm
from tests.conftest import MAIN_ROM, make_rom
from scara86.tools.servotiming import isr_durations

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
        """... and its heartbeat: DP_HEART counted on every 10 ms (the servo
        ROM stops the loop when it stands: docs/faults.md)."""
        end = self.m.clock.now + int(seconds * MASTER_HZ)
        while self.m.clock.now < end:
            self.dp[L["DP_HEART"]] = (self.dp[L["DP_HEART"]] + 1) & 0xFF
            self.m.run(min(end, self.m.clock.now + MASTER_HZ // 100))

    @staticmethod
    def block(axis):
        return L["DP_AXIS"] + A["AX_SIZE"] * axis

    def push(self, steps, ticks=5, fracs=(0, 0, 0, 0), ff=(0, 0, 0, 0)):
        """Append a segment to the setpoint ring: per axis, counts (and
        1/256 counts) per 2 ms tick, for `ticks` ticks, and a feed-forward
        (what the 8086's timer interrupt does)."""
        n = B.RING_N
        while (self.dp[L["DP_RHEAD"]] + 1) % n == self.dp[L["DP_RTAIL"]]:
            self.run(0.002)                              # full: wait for the 8085
        head = self.dp[L["DP_RHEAD"]]
        R = B.RING_LAYOUT
        at = L["DP_RING"] + R["RING_ENTRY"] * head
        self.dp[at + R["RE_STEP"]:at + R["RE_STEP"] + 8] = struct.pack("<4h", *steps)
        self.dp[at + R["RE_FRAC"]:at + R["RE_FRAC"] + 4] = bytes(fracs)
        self.dp[at + R["RE_FF"]:at + R["RE_FF"] + 8] = struct.pack("<4h", *ff)
        self.dp[at + R["RE_TICKS"]] = ticks
        self.dp[L["DP_RHEAD"]] = (head + 1) % n

    def idle(self):
        """The ring drained and its last segment done."""
        while self.dp[L["DP_RHEAD"]] != self.dp[L["DP_RTAIL"]] or self.dp[L["DP_RBUSY"]]:
            self.run(0.002)

    def setpoint_now(self, axis):
        at = self.block(axis) + A["AX_SETPT"]
        return struct.unpack("<h", bytes(self.dp[at:at + 2]))[0]

    def setpoint(self, axis, counts):
        """Jump one axis' setpoint to `counts` in one tick, through the ring."""
        self.idle()
        steps = [0, 0, 0, 0]
        steps[axis] = (counts - self.setpoint_now(axis) + 0x8000) % 0x10000 - 0x8000
        self.push(steps, 1)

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
    r.servo(0x0F)
    for axis, s in enumerate(steps):
        r.setpoint(axis, s)
    r.run(2.0)
    # within 3 counts; the wrist within 5 (its friction against the integral:
    # a slow hunt of +-4 counts, 0.007 deg)
    for axis, s in enumerate(steps):
        d = P.DRIVES[axis]
        tol = 5 if d.name == "J4" else 3
        assert abs(r.ferr(axis)) <= tol, (d.name, r.ferr(axis))
        assert r.actual(axis) == pytest.approx(s, abs=tol)
        assert r.q[axis] * d.counts_per_unit == pytest.approx(s, abs=tol + 1)   # the arm is really there
    assert r.dp[L["DP_FAULT"]] == 0


def test_the_brake_holds_z_when_the_loop_is_open():
    r = Rig()
    r.servo(0x04)
    r.setpoint(2, 4000)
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
        r.servo(0x01)
        r.setpoint(0, 800)
        r.run(0.05)
        runs.append(isr_durations(r.m, 5))
    assert runs[0] == runs[1] and all(d > 0 for d in runs[0])


def every_axis_moving():
    """All four axes under control and moving, their setpoints interpolated
    from a full ring (a segment taken every 15 ticks): the servo interrupt's
    worst case (also benchmarks/servo_isr.py's)."""
    r = Rig()
    r.servo(0x0F)
    r.run(0.01)
    for k in range(B.RING_N - 1):
        r.push([40, -30, 10, 25] if k % 2 else [-40, 30, -10, -25], 15)
    r.run(0.004)
    return r


def test_the_servo_interrupt_fits_its_period_with_every_axis_moving():
    """Every kind of tick: inside a segment, at a switch to the next, and the
    one that finds the ring dry (7 segments of 15 ticks: dry at the 106th).
    Worst case within 80 % of the period (benchmarks/servo_isr.py prints it)."""
    r = every_axis_moving()
    durations = isr_durations(r.m, 115)
    assert r.dp[L["DP_RBUSY"]] == 0                                 # it did run dry
    assert max(durations) < 0.8 * B.SERVO_TICK_COUNT, max(durations)


def test_the_setpoints_are_interpolated_tick_by_tick_from_the_ring():
    r = Rig()
    r.servo(0x0F)
    r.run(0.01)
    start = [r.setpoint_now(a) for a in range(4)]
    r.push([7, -3, 2, 1], 5)
    r.push([-7, 3, -2, -1], 5)
    seen = []
    while len(seen) < 12:
        r.run(0.002)
        seen.append(r.setpoint_now(0) - start[0])
    # J1's setpoint climbs 7 counts a tick for five ticks, back for five, then stands.
    assert seen[seen.index(7):][:11] == [7, 14, 21, 28, 35, 28, 21, 14, 7, 0, 0]
    assert [r.setpoint_now(a) for a in range(4)] == start
    assert r.dp[L["DP_RBUSY"]] == 0


def test_a_step_with_a_fraction_adds_up_over_the_segment():
    r = Rig()
    r.servo(0x01)
    r.run(0.01)
    start = r.setpoint_now(0)
    r.push([2, 0, 0, 0], 8, fracs=(0x40, 0, 0, 0))        # 2.25 counts a tick ...
    r.push([-3, 0, 0, 0], 8, fracs=(0xC0, 0, 0, 0))       # ... and back: -2.25
    seen = []
    for _ in range(20):
        r.run(0.002)
        seen.append(r.setpoint_now(0) - start)
    up = seen[seen.index(2):][:8]
    assert up == [2, 4, 6, 9, 11, 13, 15, 18]             # 2.25 k, the fraction carried
    assert seen[-1] == 0


def test_an_axis_off_the_loop_keeps_its_setpoint_on_its_count():
    """Switching an axis on holds it where it stands (no jump)."""
    r = Rig()
    r.servo(0x01)
    r.run(0.01)
    r.push([60, 0, 0, 0], 100)                           # 30 deg/s for 0.2 s ...
    r.run(0.1)
    r.servo(0x00)                                         # ... off half way: J1 coasts to rest
    r.run(0.5)
    here = r.actual(0)
    assert here > 1000
    assert r.setpoint_now(0) == here                      # the setpoint is on the count
    r.servo(0x01)
    r.run(0.3)
    assert abs(r.actual(0) - here) <= 3 and r.dp[L["DP_FAULT"]] == 0


@pytest.mark.parametrize("axis,per_tick,bound", [
    (0, 133, 60),      # J1 at 60 deg/s: within 60 counts (0.05 deg)
    (1, 107, 60),      # J2 at 60 deg/s
    (2, 20, 60),       # Z at 50 mm/s: within 0.3 mm
])
def test_a_setpoint_moving_every_servo_tick_is_followed(axis, per_tick, bound):
    """D acts on the error's change, so a setpoint moving every tick (as the
    ring's interpolated ones do) is followed closely."""
    r = Rig()
    r.servo(1 << axis)
    r.run(0.05)
    worst = 0
    steps = [0, 0, 0, 0]
    steps[axis] = per_tick
    for k in range(60):                                    # 60 segments of 10 ms
        r.push(steps, 5)
        r.run(0.010)
        if k > 20:                                         # after the start's transient
            worst = max(worst, abs(r.ferr(axis)))
    assert worst < bound and r.dp[L["DP_FAULT"]] == 0


def test_a_limit_switch_on_an_axis_under_control_is_a_fault():
    """J1 driven past the end of its range (120 deg): its upper limit switch
    (2 deg further) trips a fault of kind 2."""
    r = Rig(initial=(2.05, 0, 0, 0))                      # 117.5 deg
    r.servo(0x01)
    r.run(0.01)
    r.push([30, 0, 0, 0], 250)                            # on at 13.5 deg/s, for 0.5 s
    r.run(0.6)
    assert r.dp[L["DP_FAULT"]] == 0x20 + 0 + 1            # limit switch, axis 0 (J1)
    assert r.dp[L["DP_SERVO"]] == 0 and not r.m.servo.io.amplifier(0)["enabled"]
    assert math.degrees(r.q[0]) >= 120 + 2                # it is there (and coasts on to the stop)
