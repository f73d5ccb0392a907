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

from scara86.emulator import board as B
from scara86.emulator import native as shared
from scara86.emulator.timebase import MASTER_HZ

from . import params as P

# The physics step's arithmetic (the kernels, their constants' columns) and
# the whole step as native code: stepper.py.
from .stepper import (BRAKE_DAMPING, BRAKE_STIFFNESS, K_ACT, K_AMP_GAIN, K_COUNTS, K_DYN_BRAKE,  # noqa: E402,F401
                      K_GEAR, K_HIGHEST, K_HOME, K_KT, K_LOWEST, K_Q0, K_QADR, K_SLIDE, K_VADR, K_VISCOUS, NK,
                      after_step, before_step)
from . import stepper as S  # noqa: E402


class _Observers(list):
    """The bridge's observers: a change tells the bridge (the native steps
    run only while none is there but the work cell's)."""

    def __init__(self, items, changed):
        super().__init__(items)
        self._changed = changed

    def append(self, x):
        super().append(x)
        self._changed()

    def extend(self, xs):
        super().extend(xs)
        self._changed()

    def insert(self, i, x):
        super().insert(i, x)
        self._changed()

    def remove(self, x):
        super().remove(x)
        self._changed()

    def pop(self, i=-1):
        out = super().pop(i)
        self._changed()
        return out

    def clear(self):
        super().clear()
        self._changed()

    def __setitem__(self, i, x):
        super().__setitem__(i, x)
        self._changed()

    def __delitem__(self, i):
        super().__delitem__(i)
        self._changed()

    def __iadd__(self, xs):
        self.extend(xs)
        return self


class ServoBridge:
    # (watch: the servo board's array, wired by the machine; _ph: addresses,
    # made again here -- its schedule is saved by snapshot_extra)
    # (and the drives and their table: the build's figures, not state)
    SNAPSHOT_SKIP = ("watch", "_ph", "_observers", "_cell", "_refs", "drives", "_k")

    def __init__(self, clock, servo_io, arm, drives=P.DRIVES, native: bool | None = None):
        self.clock = clock
        self.io = servo_io
        self.arm = arm
        self.drives = drives
        self.q0 = arm.q()                        # the encoders count from here
        self._caught = np.full(len(drives), math.nan)   # where the Z brake caught the quill (NaN: free)
        self._dyn = np.zeros(len(drives), np.int64)     # the dynamic brake on (amplifier disabled)
        self._k = self._drive_table()
        # The parts broken on purpose (stepper.py's F_ columns; emulator/inject.py fills it).
        self.broken = np.zeros((len(drives), S.NF), np.int64)
        # The steps' context (stepper.py): the schedule, and what the native
        # steps work on.  They run on the native path only (the reference
        # path steps in Python, the run the native steps must give).
        if native is None:
            native = shared.enabled()
        self.native = bool(native and S.advance is not None)
        self._ph = np.zeros(S.NPH, np.int64)
        self._ph[S.EYE] = -1
        self._cell = None
        self._observers = _Observers([], self._observers_changed)   # called with the bridge after every physics step
        self._point()
        self._brake_and_drive()
        self.tick = round(arm.dt * MASTER_HZ)
        self._ph[S.TICK] = self.tick
        self.steps = 0
        self._publish()
        # The steps are not events on the clock (they would end a quantum
        # every half millisecond): each keeps its own time, and is run when
        # something needs the arm's state from then on -- the 8085 touching
        # the I/O block, the 8086 reading the part sensor, an event, the end
        # of a quantum (`catch_up`).  The next one's tick is also where the
        # 8085's native loop looks (`watch`: an array and its index), and
        # the loop runs the steps itself (`watch_native`).
        self.next_step = clock.now + self.tick
        self.watch = None
        if clock.before_fire is None:
            clock.before_fire = self.catch_up      # (the clock brings the arm up to each event, and to its end)

    # The schedule lives in the steps' context (the native steps move it).
    next_step = property(lambda self: int(self._ph[S.NEXT]),
                         lambda self, v: self._ph.__setitem__(S.NEXT, v))
    steps = property(lambda self: int(self._ph[S.STEPS]),
                     lambda self, v: self._ph.__setitem__(S.STEPS, v))

    @property
    def observers(self) -> list:
        return self._observers

    @observers.setter
    def observers(self, items) -> None:
        self._observers = _Observers(items, self._observers_changed)
        self._observers_changed()

    def attach_cell(self, cell) -> None:
        """The work cell's observer (its part sensor), which the native
        steps stand in for: they stop at a step that changes the beam."""
        self._cell = cell
        self._ph[S.EYE] = cell.arm._eye
        self._observers.append(cell.observe)

    def _observers_changed(self) -> None:
        obs = self._observers
        cell = self._cell
        only_cell = not obs or (cell is not None and len(obs) == 1 and obs[0] == cell.observe)
        self._ph[S.FAST] = 1 if (self.native and only_cell) else 0

    def _point(self) -> None:
        """The addresses of what the native steps work on (MuJoCo's arrays
        stay where they are for the model's life; a snapshot's load writes
        into these same arrays)."""
        ph, arm = self._ph, self.arm
        d, m = arm.data, arm.model
        arrays = {S.KTAB: self._k, S.REGS: self.io.regs, S.QPOS: d.qpos, S.CTRL: d.ctrl, S.DAMP: m.dof_damping,
                  S.CAUGHT: self._caught, S.DYN: self._dyn, S.SENSOR: d.sensordata,
                  S.FTAB: self.broken}
        for slot, a in arrays.items():
            if not a.flags.c_contiguous:
                raise ValueError("the physics step's arrays must be contiguous")
            ph[slot] = a.ctypes.data
        ph[S.NAXES] = len(self.drives)
        ph[S.NROWS], ph[S.NCOLS] = self.io.regs.shape
        ph[S.NQ], ph[S.NU], ph[S.NV], ph[S.NSENSOR] = d.qpos.size, d.ctrl.size, m.dof_damping.size, d.sensordata.size
        if self.native:
            ph[S.FN], ph[S.MODEL], ph[S.DATA] = S.mj_step_address(), m._address, d._address
        self._refs = arrays                      # (kept: the addresses are theirs)

    def _flags(self) -> None:
        """What Python keeps that the native steps compare with."""
        ph = self._ph
        ph[S.GRIPPED] = 1 if self.arm.gripper_closed else 0
        ph[S.PART] = 1 if (self._cell is not None and self._cell.part) else 0
        if self._refs[S.REGS] is not self.io.regs or self._refs[S.FTAB] is not self.broken:
            self._point()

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

    def drag_ended(self, axis: int) -> None:
        """An overload's drag is gone: the next step writes the joint's
        damping afresh (before_step does when it sees its mark change)."""
        self._dyn[axis] = -1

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
        before_step(self._k, self.broken, self.io.regs, arm.data.qpos, arm.data.ctrl, arm.model.dof_damping,
                    self._caught, self._dyn)

    def catch_up(self, tick: int) -> None:
        """Every physics step due at or before master tick `tick`, each at
        its own time (the clock shows it while the step's observers run):
        natively where it may (stepper.advance), else here in Python."""
        ph = self._ph
        if ph[S.STOPPED] == S.BEAM_CHANGED:
            self._beam_changed()                  # (a step the 8085's loop ran: its observer first)
            if ph[S.NEXT] > tick:
                self.publish_next()
                return
        if ph[S.NEXT] > tick:
            return
        self._flags()
        clock = self.clock
        now = clock.now
        while ph[S.NEXT] <= tick:
            if ph[S.FAST]:
                if S.advance(ph, tick) != S.NOT_YET:
                    break
                if ph[S.STOPPED] == S.BEAM_CHANGED:
                    self._beam_changed()
                    continue
                ph[S.STOPPED] = S.GO_ON           # (the valve switched: this step in Python)
            clock.now = int(ph[S.NEXT])
            self._step()
            ph[S.NEXT] += self.tick
        clock.now = now
        self.publish_next()

    def _beam_changed(self) -> None:
        """A native step changed the part sensor's beam: the observers, at that
        step's time."""
        ph = self._ph
        ph[S.STOPPED] = S.GO_ON
        clock = self.clock
        now = clock.now
        clock.now = int(ph[S.AT])
        for watch in self._observers:
            watch(self)
        clock.now = now
        self._flags()

    def publish_next(self) -> None:
        """The next step's tick where the 8085's native loop looks (`watch`)."""
        if self.watch is not None:
            self.watch[0][self.watch[1]] = self.next_step

    def native_steps(self) -> tuple:
        """(stepper.STEP, the context's address) for the 8085's native loop to
        run the steps itself, or (0, 0): it hands them to `catch_up`."""
        if not self.native:
            return 0, 0
        return S.STEP, self._ph.ctypes.data

    def _step(self) -> None:
        self._brake_and_drive()
        closed = bool(self.io.regs[shared.ROW_AMP, B.GRIP_SLOT] & B.AMP_ON)   # the valve, from the servo board
        if closed != self.arm.gripper_closed:
            self.arm.set_gripper(closed)
        self.arm.step()
        self._ph[S.STEPS] += 1
        self._publish()
        for watch in self._observers:
            watch(self)
        self._flags()

    def _publish(self) -> None:
        after_step(self._k, self.broken, self.io.regs, self.arm.data.qpos)

    # The schedule is in the steps' context, which is not saved whole (it
    # holds addresses): these are.
    def snapshot_extra(self) -> dict:
        ph = self._ph
        return {"next_step": int(ph[S.NEXT]), "steps": int(ph[S.STEPS]), "stopped": int(ph[S.STOPPED]),
                "at": int(ph[S.AT])}

    @staticmethod
    def snapshot_check(saved) -> None:
        if not isinstance(saved, dict) or sorted(saved) != ["at", "next_step", "steps", "stopped"] or not all(
                type(v) is int and 0 <= v < 1 << 62 for v in saved.values()):
            raise ValueError("the physics' schedule is not four whole numbers (next_step, steps, stopped, at)")
        if saved["stopped"] not in (S.GO_ON, S.GRIP_SWITCHED, S.BEAM_CHANGED):
            raise ValueError(f"the physics' stop mark {saved['stopped']} is none the steps set")

    def restore_extra(self, saved: dict) -> None:
        ph = self._ph
        ph[S.NEXT], ph[S.STEPS], ph[S.STOPPED], ph[S.AT] = (saved["next_step"], saved["steps"], saved["stopped"],
                                                            saved["at"])
        self._point()
        self._flags()
        self.publish_next()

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
