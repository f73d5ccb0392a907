"""The bridge between the servo board's I/O block and the arm.

Every physics step (PHYSICS_DT on the master clock, each run when the
arm's state is next needed: `ServoBridge.catch_up`), per axis:
DAC code -> volts -> (amplifier enabled?) current -> motor torque -> through
the gear -> joint effort; the Z brake, when applied, holds the quill; then
MuJoCo steps, and the joint positions go back as motor-encoder counts
(16-bit quadrature counters, counting from where the arm stood at power-on,
as incremental encoders do) and as home and limit switches.
"""
from __future__ import annotations

import math

import numpy as np

from emulator import board as B
from emulator.chips import servo_io as SIO
from emulator.clock import MASTER_HZ

from . import params as P

try:
    import numba
except ImportError:          # pragma: no cover - numba is a dependency; the kernels run as Python without it
    numba = None

BRAKE_DAMPING = 1.0e5     # N s/m, integrated implicitly by MuJoCo
BRAKE_STIFFNESS = 1.0e6   # N/m about where the brake caught: 0.03 mm under the quill's weight



# Every physics step's arithmetic, per axis, in two kernels (compiled by
# numba, or plain Python without it: the same operations in the same order
# either way, so the same floats): before mj_step the brakes and the joint
# efforts from the I/O block's amplifier and DAC rows, after it the encoder
# counts and switches from the joints.  Per-axis constants come in DRIVE
# columns (`_drive_table`); a caught quill position is NaN while free.
(K_SLIDE, K_KT, K_AMP_GAIN, K_GEAR, K_VISCOUS, K_DYN_BRAKE, K_COUNTS, K_HOME, K_LOWEST, K_HIGHEST, K_QADR,
 K_VADR, K_ACT, K_Q0, NK) = range(15)
_AMP_ON, _AMP_BRAKE_OFF = B.AMP_ON, B.AMP_BRAKE_OFF
_SW_HOME, _SW_LOWER, _SW_UPPER = B.SW_HOME, B.SW_LOWER, B.SW_UPPER
_ROW_COUNT, _ROW_SWITCHES, _ROW_DAC, _ROW_AMP = SIO.ROW_COUNT, SIO.ROW_SWITCHES, SIO.ROW_DAC, SIO.ROW_AMP
_DAC_ZERO, _VOLTS_PER_LSB = SIO.DAC_ZERO, SIO.VOLTS_PER_LSB
_jit = numba.njit(cache=True) if numba is not None else (lambda f: f)


@_jit
def _before_step(k, regs, qpos, ctrl, damping, caught, dyn):
    """The brakes (Z's grip, the arm joints' dynamic brake), then every
    joint's effort: Drive.joint_effort of the DAC's volts while the
    amplifier is on, less the brake's grip on a caught quill."""
    n = k.shape[0]
    for i in range(n):
        amp = regs[_ROW_AMP, i]
        v = int(k[i, K_VADR])
        if k[i, K_SLIDE] != 0:
            braked = (amp & _AMP_BRAKE_OFF) == 0
            if braked and math.isnan(caught[i]):
                caught[i] = qpos[int(k[i, K_QADR])]
            elif not braked:
                caught[i] = math.nan
            damping[v] = BRAKE_DAMPING if braked else k[i, K_VISCOUS]
        else:
            off = 1 if (amp & _AMP_ON) == 0 else 0
            if off != dyn[i]:
                dyn[i] = off
                damping[v] = k[i, K_VISCOUS] + (k[i, K_DYN_BRAKE] if off else 0.0)
    for i in range(n):
        e = 0.0
        if regs[_ROW_AMP, i] & _AMP_ON:
            volts = (regs[_ROW_DAC, i] - _DAC_ZERO) * _VOLTS_PER_LSB
            motor_torque = k[i, K_KT] * k[i, K_AMP_GAIN] * volts
            if k[i, K_SLIDE] != 0:
                e = motor_torque * 2 * math.pi * k[i, K_GEAR]
            else:
                e = motor_torque * k[i, K_GEAR]
        if k[i, K_SLIDE] != 0 and not math.isnan(caught[i]):
            e -= BRAKE_STIFFNESS * (qpos[int(k[i, K_QADR])] - caught[i])      # the brake's grip
        ctrl[int(k[i, K_ACT])] = e


@_jit
def _after_step(k, regs, qpos):
    """Encoder counts (16-bit, from where the arm stood at power-on) and
    the home and limit switches, from the joints."""
    for i in range(k.shape[0]):
        q = qpos[int(k[i, K_QADR])]
        regs[_ROW_COUNT, i] = round((q - k[i, K_Q0]) * k[i, K_COUNTS]) & 0xFFFF
        home = q <= k[i, K_HOME] if k[i, K_SLIDE] != 0 else q >= k[i, K_HOME]
        regs[_ROW_SWITCHES, i] = ((_SW_HOME if home else 0) | (_SW_LOWER if q < k[i, K_LOWEST] else 0)
                                  | (_SW_UPPER if q > k[i, K_HIGHEST] else 0))


class ServoBridge:
    SNAPSHOT_SKIP = ("watch",)       # (the servo board's array: the machine wires it)

    def __init__(self, clock, servo_io, arm, drives=P.DRIVES):
        self.clock = clock
        self.io = servo_io
        self.arm = arm
        self.drives = drives
        self.q0 = arm.q()                        # the encoders count from here
        self.steps = 0
        self._caught = np.full(len(drives), math.nan)   # where the Z brake caught the quill (NaN: free)
        self._dyn = np.zeros(len(drives), np.int64)     # the dynamic brake on (amplifier disabled)
        self.observers = []                      # called with the bridge after every physics step
        self._k = self._drive_table()
        self._brake_and_drive()
        self.tick = round(arm.dt * MASTER_HZ)
        self._publish()
        # The steps are not events on the clock (they would end a quantum
        # every half millisecond): each keeps its own time, and is run when
        # something needs the arm's state from then on -- the 8085 touching
        # the I/O block, the 8086 reading the part sensor, an event, the end
        # of a quantum (`catch_up`).  The next one's tick is also where the
        # 8085's native loop looks (`watch`: an array and its index).
        self.next_step = clock.now + self.tick
        self.watch = None
        if clock.before_fire is None:
            clock.before_fire = self.catch_up      # (the clock brings the arm up to each event, and to its end)

    def _drive_table(self) -> np.ndarray:
        """The kernels' per-axis constants (the drives', the arm's addresses)."""
        arm = self.arm
        k = np.zeros((len(self.drives), NK))
        for i, d in enumerate(self.drives):
            margin = P.LIMIT_MARGIN[d.kind]
            k[i, K_SLIDE] = d.kind == "slide"
            k[i, K_KT], k[i, K_AMP_GAIN], k[i, K_GEAR] = d.kt, d.amp_gain, d.gear
            k[i, K_VISCOUS], k[i, K_DYN_BRAKE], k[i, K_COUNTS] = d.viscous, d.dynamic_brake, d.counts_per_unit
            k[i, K_HOME], k[i, K_LOWEST], k[i, K_HIGHEST] = P.HOME_SWITCH[d.name], d.lower - margin, d.upper + margin
            k[i, K_QADR], k[i, K_VADR], k[i, K_ACT] = arm._qadr[i], arm._vadr[i], arm._act[i]
            k[i, K_Q0] = self.q0[i]
        return k

    def efforts(self) -> list:
        """The joint efforts the last step applied (N m, N for the slide)."""
        ctrl = self.arm.data.ctrl
        return [float(ctrl[int(a)]) for a in self._k[:, K_ACT]]

    def _brake_and_drive(self) -> None:
        """The Z brake, applied whenever the amplifier byte does not release it:
        it catches the quill where it is and holds it there.  And on the arm's
        joints the amplifier's dynamic brake while it is disabled (the shorted
        windings' drag, `Drive.dynamic_brake`).  Then the efforts."""
        arm = self.arm
        _before_step(self._k, self.io.regs, arm.data.qpos, arm.data.ctrl, arm.model.dof_damping,
                     self._caught, self._dyn)

    def catch_up(self, tick: int) -> None:
        """Every physics step due at or before master tick `tick`, each at
        its own time (the clock shows it while the step's observers run)."""
        if self.next_step > tick:
            return
        clock = self.clock
        now = clock.now
        while self.next_step <= tick:
            clock.now = self.next_step
            self._step()
            self.next_step += self.tick
        clock.now = now
        self.publish_next()

    def publish_next(self) -> None:
        """The next step's tick where the 8085's native loop looks (`watch`)."""
        if self.watch is not None:
            self.watch[0][self.watch[1]] = self.next_step

    def _step(self) -> None:
        self._brake_and_drive()
        closed = bool(self.io.regs[SIO.ROW_AMP, B.GRIP_SLOT] & B.AMP_ON)   # the valve, from the servo board
        if closed != self.arm.gripper_closed:
            self.arm.set_gripper(closed)
        self.arm.step()
        self.steps += 1
        self._publish()
        for watch in self.observers:
            watch(self)

    def _publish(self) -> None:
        _after_step(self._k, self.io.regs, self.arm.data.qpos)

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
