"""The bridge between the servo board's I/O block and the arm.

Every physics step (PHYSICS_DT on the master clock), per axis:
DAC code -> volts -> (amplifier enabled?) current -> motor torque -> through
the gear -> joint effort; the Z brake, when applied, holds the quill; then
MuJoCo steps, and the joint positions go back as motor-encoder counts
(16-bit quadrature counters, counting from where the arm stood at power-on,
as incremental encoders do) and as home and limit switches.
"""
from __future__ import annotations

from emulator import board as B
from emulator.chips.servo_io import code_volts
from emulator.clock import MASTER_HZ

from . import params as P

BRAKE_DAMPING = 1.0e5     # N s/m, integrated implicitly by MuJoCo
BRAKE_STIFFNESS = 1.0e6   # N/m about where the brake caught: 0.03 mm under the quill's weight


class ServoBridge:
    def __init__(self, clock, servo_io, arm, drives=P.DRIVES):
        self.clock = clock
        self.io = servo_io
        self.arm = arm
        self.drives = drives
        self.q0 = arm.q()                        # the encoders count from here
        self.steps = 0
        self._caught = [None] * len(drives)
        self._dyn = [False] * len(drives)            # the dynamic brake on (amplifier disabled)
        self.observers = []                      # called with the bridge after every physics step
        # Per axis, what every step needs (computed once: the same floats).
        self._sensing = [(i, d.kind == "slide", d.counts_per_unit, P.HOME_SWITCH[d.name],
                          d.lower - P.LIMIT_MARGIN[d.kind], d.upper + P.LIMIT_MARGIN[d.kind])
                         for i, d in enumerate(drives)]
        self._brake()
        self.tick = round(arm.dt * MASTER_HZ)
        self._publish()
        clock.schedule(clock.now + self.tick, self._step)

    def efforts(self, q=None, outputs=None) -> list:
        out = []
        if q is None:
            q = self.arm.q()
        dac, amp = outputs or self.io.outputs()
        for i, d in enumerate(self.drives):
            e = d.joint_effort(code_volts(dac[i])) if amp[i] & B.AMP_ON else 0.0
            if d.kind == "slide" and self._caught[i] is not None:
                e -= BRAKE_STIFFNESS * (q[i] - self._caught[i])      # the brake's grip
            out.append(e)
        return out

    def _brake(self, q=None, amp=None) -> None:
        """The Z brake, applied whenever the amplifier byte does not release it:
        it catches the quill where it is and holds it there.  And on the arm's
        joints the amplifier's dynamic brake while it is disabled (the shorted
        windings' drag, `Drive.dynamic_brake`)."""
        if q is None:
            q = self.arm.q()
        if amp is None:
            amp = self.io.outputs()[1]
        for i, d in enumerate(self.drives):
            if d.kind == "hinge":
                off = not amp[i] & B.AMP_ON
                if off != self._dyn[i]:
                    self._dyn[i] = off
                    self.arm.set_damping(i, d.viscous + (d.dynamic_brake if off else 0.0))
            if d.kind == "slide":
                braked = not amp[i] & B.AMP_BRAKE_OFF
                if braked and self._caught[i] is None:
                    self._caught[i] = q[i]
                elif not braked:
                    self._caught[i] = None
                self.arm.set_damping(i, BRAKE_DAMPING if braked else d.viscous)

    def _step(self) -> None:
        q = self.arm.q()
        outputs = self.io.outputs()
        amp = outputs[1]
        self._brake(q, amp)
        closed = bool(amp[B.GRIP_SLOT] & B.AMP_ON)   # the valve, from the servo board
        if closed != self.arm.gripper_closed:
            self.arm.set_gripper(closed)
        self.arm.set_efforts(self.efforts(q, outputs))
        self.arm.step()
        self.steps += 1
        self._publish()
        for watch in self.observers:
            watch(self)
        self.clock.schedule(self.clock.now + self.tick, self._step)

    def _publish(self) -> None:
        q = self.arm.q()
        q0 = self.q0
        put = self.io.set_axis_inputs
        for i, slide, counts_per_unit, home_at, lowest, highest in self._sensing:
            qi = q[i]
            put(i, round((qi - q0[i]) * counts_per_unit), qi <= home_at if slide else qi >= home_at,
                qi < lowest, qi > highest)

    def state(self) -> dict:
        """The `robot` object of `scara86 boot --json`."""
        import math
        q = self.arm.q()
        tool = self.arm.tool()
        return {
            "joints_deg": [round(math.degrees(q[0]), 3), round(math.degrees(q[1]), 3), round(math.degrees(q[3]), 3)],
            "z_mm": round(1000 * q[2], 3),
            "tool_mm": [round(tool["x"], 3), round(tool["y"], 3), round(tool["z"], 3), round(tool["roll"], 3)],
            "gripper": "closed" if self.arm.gripper_closed else "open",
            "homed": False,                          # the firmware's, filled in by the CLI
            "blocks_mm": self.arm.blocks_mm(),
        }
