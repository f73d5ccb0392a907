"""The arm's numbers, in one place: geometry (board.md), drives and the work
cell.  `model.py` writes the MJCF from these; `bridge.py` turns volts into
torques and angles into encoder counts with the same figures.

Masses and motor constants are those of a real arm of this size (a 1980s
Toshiba/Adept-class SCARA with 850 mm reach): 200-400 W DC servo motors,
harmonic drives on the arm joints, a ball screw on the quill.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Drive:
    name: str
    kind: str              # "hinge" (radians) or "slide" (metres)
    gear: float            # motor turns per joint turn (hinge) or per metre (slide)
    kt: float              # motor torque constant, N m / A
    amp_gain: float        # amplifier: A per DAC volt
    rotor_inertia: float   # kg m^2 at the motor
    viscous: float         # N m s / rad at the joint (N s / m for the slide)
    coulomb: float         # N m (N) at the joint
    lower: float           # mechanical range (rad or m)
    upper: float
    counts_per_rev: int = 4000   # 1000-line encoder, quadrature
    winding_ohm: float = 1.0     # the motor's armature resistance (with the amplifier's brake resistor)

    @property
    def counts_per_unit(self) -> float:
        """Encoder counts per radian (hinge) or per metre (slide) of the joint."""
        if self.kind == "hinge":
            return self.gear * self.counts_per_rev / (2 * math.pi)
        return self.gear * self.counts_per_rev

    @property
    def armature(self) -> float:
        """The rotor's inertia seen at the joint (kg m^2, or kg for the slide)."""
        if self.kind == "hinge":
            return self.rotor_inertia * self.gear ** 2
        return self.rotor_inertia * (2 * math.pi * self.gear) ** 2

    @property
    def dynamic_brake(self) -> float:
        """The drag while the amplifier is disabled: it shorts the motor's
        windings through its brake resistor (as servo amplifiers do), so the
        motor brakes with kt^2 / R per rad/s of its speed -- at the joint, x
        gear^2 (N m s / rad; N s / m for the slide)."""
        per_motor = self.kt ** 2 / self.winding_ohm
        if self.kind == "hinge":
            return per_motor * self.gear ** 2
        return per_motor * (2 * math.pi * self.gear) ** 2

    def counts_change_bound(self, tick_s: float) -> int:
        """The most an encoder's counts a tick can change from one tick to
        the next (counts per tick, per tick) that this drive can make: its
        full-scale effort on its own rotor alone, no link to move (so no
        load can make it more), with gravity's pull on the slide, and a
        count either way for each reading's rounding.  More than this is
        not the joint moving: the servo ROM's encoder check (docs/faults.md)."""
        g = 9.81 if self.kind == "slide" else 0.0
        accel = abs(self.joint_effort(10.0)) / self.armature + g
        return math.ceil(accel * tick_s ** 2 * self.counts_per_unit) + 2

    def joint_effort(self, volts: float) -> float:
        """Joint torque (N m) or force (N) for a DAC voltage, amplifier on."""
        motor_torque = self.kt * self.amp_gain * volts
        if self.kind == "hinge":
            return motor_torque * self.gear
        return motor_torque * 2 * math.pi * self.gear


DEG = math.pi / 180
BALL_SCREW_LEAD = 0.020    # 20 mm per motor turn

DRIVES = (
    # J1 shoulder: harmonic drive 1:100, 400 W class motor
    Drive("J1", "hinge", 100, kt=0.25, amp_gain=1.0, rotor_inertia=1.2e-4, viscous=8.0,
          coulomb=2.0, lower=-120 * DEG, upper=120 * DEG, winding_ohm=1.0),
    # J2 elbow: 1:80, 200 W class
    Drive("J2", "hinge", 80, kt=0.18, amp_gain=1.0, rotor_inertia=6e-5, viscous=4.0,
          coulomb=1.0, lower=-145 * DEG, upper=145 * DEG, winding_ohm=1.5),
    # Z quill: ball screw, 20 mm per turn -> 50 motor turns per metre; 0..200 mm down
    Drive("Z", "slide", 1 / BALL_SCREW_LEAD, kt=0.12, amp_gain=1.0, rotor_inertia=2e-5,
          viscous=200.0, coulomb=5.0, lower=0.0, upper=0.200, winding_ohm=2.0),
    # J4 wrist roll: 1:50, 100 W class
    Drive("J4", "hinge", 50, kt=0.08, amp_gain=0.5, rotor_inertia=1e-5, viscous=0.5,
          coulomb=0.1, lower=-180 * DEG, upper=180 * DEG, winding_ohm=3.0),
)

LINK1 = 0.450              # m, J1 to J2
LINK2 = 0.400              # m, J2 to the quill
BASE_HEIGHT = 0.600        # m, J1's arm plane above the floor
QUILL_TOP = 0.150          # m, the tool tip's height above the table at Z = 0
TABLE_HEIGHT = 0.300       # m, the work surface above the floor
MASSES = {"link1": 14.0, "link2": 9.0, "quill": 2.5, "gripper": 0.6}

# Home and limit switches: a cam makes the home switch at and above the
# joint's zero (for Z: within 1 mm of the top).  The limit switches are
# made 2 degrees (2 mm) beyond the ends of the axis' range, and the hard
# stops sit 2 degrees (2 mm) further out, so a switch trips first.
HOME_SWITCH = {"J1": 0.0, "J2": 0.0, "Z": 0.001, "J4": 0.0}
LIMIT_MARGIN = {"hinge": 2 * DEG, "slide": 0.002}

PHYSICS_DT = 0.0005        # s: 2 kHz physics, stepped from the master clock

# The work cell: 9 blocks on a feeder (3 x 3 at 60 mm pitch, wide enough for
# the open fingers to pass between them), a 3 x 3 pallet at 50 mm pitch.
BLOCK = 0.030              # m, cube edge
BLOCK_MASS = 0.05
FEEDER = (0.350, -0.450)   # m, x, y of the feeder's first block (base frame)
FEEDER_PITCH = 0.060
PALLET = (0.550, 0.150)    # m, the pallet's first cell
PALLET_PITCH = 0.050
# The infeed nest (sim/cell.py): where a block from upstream arrives (an
# upstream machine drops it in), with a light barrier across it at half a
# block's height: the part sensor, on external input board.PART_SENSOR_INPUT.
INFEED = (0.600, -0.300)   # m, the nest's centre
INFEED_PARTS = 4           # blocks upstream has to deliver in a run
PART_EYE_GAP = 0.050       # m, from the light barrier's eye to the nest's centre
PART_EYE_RANGE = 0.080     # m: something nearer than this interrupts the beam

# The servo gains tuned for this arm (docs/dpram.md, an axis' block): Kp,
# Kd, Ki shift, bias x 4 DAC steps (Z: -41, about the quill's weight).  The
# firmware writes them at power-on (tools/genheader.py puts them in
# board.h); GAIN changes them.
DEFAULT_GAINS = ((34, 93, 6, 0), (12, 32, 6, 0), (8, 16, 6, -41), (3, 8, 6, 0))

# The planner's feed-forward gains per axis (KV, KA, KC: docs/dpram.md),
# as `sim.arm.feedforward_gains()` computes them from the drives above and
# MuJoCo's inertia at the ready posture.  Kept here as data so that building
# the firmware (genheader puts them in board.h) needs no MuJoCo and the
# EPROM's bytes do not depend on its version; tests/sim/test_arm.py
# recomputes them through MuJoCo and fails when they drift.
FF_GAINS = ((132, 9569, 16), (143, 5142, 14), (695, 1799, 27), (206, 1050, 10))
