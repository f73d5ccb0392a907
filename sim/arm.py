"""The arm in MuJoCo: joint efforts in, joint positions and the tool out.
It knows nothing of the firmware: `bridge.py` gives it torques."""
from __future__ import annotations

import dataclasses

import math

import mujoco
import numpy as np

from scara86.emulator import board as B

from . import params as P
from .model import mjcf

AXES = ("J1", "J2", "Z", "J4")
# Where the arm stands when the controller is switched on (J1, J2 rad, Z m,
# J4 rad): anywhere, as far as the incremental encoders know; ZERO-RETURN
# finds the zeros.
POWER_ON_POSE = (math.radians(20), math.radians(-30), 0.030, math.radians(10))
GRIP_OPEN = 0.0         # finger travel from the open stop (m)
GRIP_CLOSED = 0.025     # commanded past the block: the fingers stop on it and squeeze


def _int_domains(m) -> dict:
    """MjData's integer fields that a snapshot restores, and the values each
    may hold: they index MuJoCo's own arrays (bodies, dofs, trees), so a
    value outside would have it read or write outside them.  (MuJoCo 4's
    sleeping trees: an awake tree counts down below 0, a sleeping one names
    the next tree of its cycle.)"""
    nb, nv, nt = m.nbody - 1, m.nv - 1, m.ntree - 1
    return {"body_awake": (-1, 1), "body_awake_ind": (0, nb), "parent_awake_ind": (0, nb),
            "dof_awake_ind": (0, nv), "dof_island": (-1, nv), "tree_island": (-1, nt), "tree_awake": (0, 1),
            "tree_asleep": (-(1 << 31), nt), "map_dof2idof": (-1, nv), "map_idof2dof": (-1, nv),
            "map_itree2tree": (-1, nt)}


def _fixed_fields(model, fresh) -> tuple:
    """The MjData fields a snapshot holds: the fixed-size ones (their size
    is the model's, not a step's) of floats and flags, and the integers of
    `_int_domains`; the others (the solver's statistics, the sparse layouts
    and arena rows a step makes again) are left as the data has them.
    `fresh`: an MjData no step has run on, whose arena is empty -- so what
    has a size in it is the model's."""
    ints = _int_domains(model)
    out = []
    for name in dir(fresh):
        v = getattr(fresh, name) if not name.startswith("_") else None
        if isinstance(v, np.ndarray) and v.size and (v.dtype.kind in "fb" or name in ints):
            out.append(name)
    return tuple(out)


MAX_PAYLOAD_KG = 5.0      # what the sweep's payload axis allows (the drives' model is not sized past it)
FRICTION_RANGE = (0.25, 4.0)          # the friction factor a sweep may set
PHYSICS_DT_RANGE = (0.0001, 0.002)    # s: the physics steps a sweep may set (a convergence check)


class Arm:
    # The model's fields a run changes (set_damping: the brakes; drop_part:
    # a block let go of): a snapshot keeps them with MjData's.
    MODEL_STATE = ("dof_damping", "body_gravcomp")
    # The model's numbering (what indexes MuJoCo's arrays) is the build's,
    # never a state file's.
    SNAPSHOT_SKIP = ("_eye", "_qadr", "_vadr", "_act", "_grip", "_tip", "blocks", "parts", "_fields", "drives")

    def __init__(self, initial=(0.0, 0.0, 0.0, 0.0), blocks=9, parts=P.INFEED_PARTS, payload_kg: float = 0.0,
                 friction: float = 1.0, physics_dt: float = P.PHYSICS_DT):
        """`payload_kg` on the wrist; `friction` scales every joint's viscous
        and Coulomb friction; `physics_dt` the physics step (s).  The
        defaults are the arm of sim/params.py (a sweep varies them)."""
        if not 0 <= payload_kg <= MAX_PAYLOAD_KG:
            raise ValueError(f"a payload of {payload_kg} kg: the arm carries 0 to {MAX_PAYLOAD_KG} kg")
        if not FRICTION_RANGE[0] <= friction <= FRICTION_RANGE[1]:
            raise ValueError(f"a friction factor of {friction}: {FRICTION_RANGE[0]} to {FRICTION_RANGE[1]}")
        if not PHYSICS_DT_RANGE[0] <= physics_dt <= PHYSICS_DT_RANGE[1]:
            raise ValueError(f"a physics step of {physics_dt} s: {PHYSICS_DT_RANGE[0]} to {PHYSICS_DT_RANGE[1]} s")
        # (the drives the bridge turns volts into torques with: the same as the model's joints)
        self.drives = P.DRIVES if friction == 1.0 else tuple(
            dataclasses.replace(d, viscous=d.viscous * friction, coulomb=d.coulomb * friction) for d in P.DRIVES)
        self.model = mujoco.MjModel.from_xml_string(mjcf(blocks, parts, payload_kg, self.drives, physics_dt))
        self.data = mujoco.MjData(self.model)
        self._fields = _fixed_fields(self.model, self.data)
        self.blocks = blocks
        self.parts = parts
        self._eye = self.model.sensor_adr[self.model.sensor("part_sensor").id]
        self._qadr = [self.model.jnt_qposadr[self.model.joint(n).id] for n in AXES]
        self._vadr = [self.model.jnt_dofadr[self.model.joint(n).id] for n in AXES]
        self._act = [self.model.actuator(n).id for n in AXES]
        self._grip = [self.model.actuator(n).id for n in ("grip_l", "grip_r")]
        self._tip = self.model.site("tip").id
        for adr, q in zip(self._qadr, initial):
            self.data.qpos[adr] = q
        self.gripper_closed = False
        mujoco.mj_forward(self.model, self.data)

    @property
    def dt(self) -> float:
        return self.model.opt.timestep

    @property
    def time(self) -> float:
        return self.data.time

    def q(self) -> list:
        return [float(self.data.qpos[a]) for a in self._qadr]

    def qdot(self) -> list:
        return [float(self.data.qvel[a]) for a in self._vadr]

    def set_efforts(self, efforts) -> None:
        for a, e in zip(self._act, efforts):
            self.data.ctrl[a] = e

    def set_gripper(self, closed: bool) -> None:
        self.gripper_closed = bool(closed)
        for a in self._grip:
            self.data.ctrl[a] = GRIP_CLOSED if closed else GRIP_OPEN

    def set_damping(self, axis: int, damping: float) -> None:
        """Joint damping, integrated implicitly by MuJoCo (stable however stiff):
        how the bridge applies the Z brake."""
        self.model.dof_damping[self._vadr[axis]] = damping

    # MjData's counts of what is awake (resting blocks sleep: the model's
    # <flag sleep>): MuJoCo's pickling of MjData leaves them out (4.1), and
    # a restored state with a sleeping tree not counted so is a fatal error
    # at the next step.
    AWAKE_COUNTS = ("ntree_awake", "nbody_awake", "nparent_awake", "nv_awake")

    # A snapshot holds MjData's fixed-size fields (what the last step left:
    # its state, the solver's warm start, what the sensors read), not the
    # arena a step makes again (contacts, constraint rows).
    def snapshot_extra(self) -> dict:
        d = self.data
        return {"time": float(d.time), "data": {f: getattr(d, f).copy() for f in self._fields},
                "model": {f: getattr(self.model, f).copy() for f in self.MODEL_STATE},
                "awake": {f: int(getattr(d, f)) for f in self.AWAKE_COUNTS}}

    def snapshot_check(self, saved) -> None:
        """Raises ValueError unless `saved` fits this arm: every field of the
        schema, shaped as here, and the integers MuJoCo indexes its own
        arrays with inside those arrays."""
        if not isinstance(saved, dict) or sorted(saved) != ["awake", "data", "model", "time"]:
            raise ValueError("the arm's state is not {time, data, model, awake}")
        if not isinstance(saved["time"], float):
            raise ValueError(f"the arm's time is {saved['time']!r}")
        d, m = self.data, self.model
        for part, have, names in (("data", d, self._fields), ("model", m, self.MODEL_STATE)):
            got = saved[part]
            if not isinstance(got, dict) or sorted(got) != sorted(names):
                extra = sorted(set(got) ^ set(names)) if isinstance(got, dict) else got
                raise ValueError(f"the arm's {part} fields differ from MuJoCo's here ({extra!r:.120})")
            for f in names:
                a, cur = got[f], getattr(have, f)
                if not isinstance(a, np.ndarray) or a.dtype != cur.dtype or a.shape != cur.shape:
                    raise ValueError(f"MjData.{f} is not a {cur.dtype} array of shape {cur.shape}")
        domains = _int_domains(m)
        for f, (lo, hi) in domains.items():
            a = saved["data"].get(f, np.zeros(0))
            if a.size and (a.min() < lo or a.max() > hi):
                raise ValueError(f"MjData.{f} holds values outside {lo}..{hi}")
        asleep = saved["data"].get("tree_asleep", np.zeros(0, np.int32))
        for i, nxt in enumerate(asleep.tolist()):        # (a sleeping tree is in a cycle of sleeping trees)
            seen = 0
            while nxt >= 0 and nxt != i and seen <= m.ntree:
                nxt, seen = int(asleep[nxt]), seen + 1
            if nxt != i and asleep[i] >= 0:
                raise ValueError(f"MjData.tree_asleep: tree {i} sleeps outside a cycle of sleeping trees")
        bounds = {"ntree_awake": m.ntree, "nbody_awake": m.nbody, "nparent_awake": m.nbody, "nv_awake": m.nv}
        got = saved["awake"]
        if not isinstance(got, dict) or sorted(got) != sorted(bounds) or not all(
                type(got[f]) is int and 0 <= got[f] <= n for f, n in bounds.items()):
            raise ValueError(f"the arm's awake counts {got!r:.120} do not fit the model")

    def restore_extra(self, saved: dict) -> None:
        d = self.data
        d.time = saved["time"]
        for f, a in saved["data"].items():
            getattr(d, f)[...] = a
        for f, a in saved["model"].items():
            getattr(self.model, f)[...] = a
        for f, v in saved["awake"].items():
            setattr(d, f, v)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)

    def tool(self) -> dict:
        """The tool tip in the base frame: x, y, z in mm above the table, roll in degrees."""
        x, y, z = (float(v) for v in self.data.site_xpos[self._tip])
        q = self.q()
        roll = math.degrees(q[0] + q[1] + q[3])
        return {"x": 1000 * x, "y": 1000 * y, "z": 1000 * (z - P.TABLE_HEIGHT), "roll": roll}

    def blocks_mm(self) -> list:
        out = []
        for k in range(self.blocks):
            pos = self.data.xpos[self.model.body(f"block{k}").id]
            out.append([round(1000 * float(pos[0]), 2), round(1000 * float(pos[1]), 2),
                        round(1000 * float(pos[2] - P.TABLE_HEIGHT), 2)])
        return out

    def part_range(self) -> float:
        """The part sensor's light barrier: how far its beam gets (m), -1 if
        nothing is in its way (MuJoCo's rangefinder)."""
        return float(self.data.sensordata[self._eye])

    def drop_part(self, k: int, x: float, y: float) -> None:
        """Upstream drops infeed block k into the nest at x, y (m): from 2 mm
        above the table, at rest, under gravity from now on."""
        body = self.model.body(f"part{k}")
        jnt = self.model.body_jntadr[body.id]
        qa, va = self.model.jnt_qposadr[jnt], self.model.jnt_dofadr[jnt]
        self.data.qpos[qa:qa + 7] = (x, y, P.TABLE_HEIGHT + P.BLOCK / 2 + 0.002, 1, 0, 0, 0)
        self.data.qvel[va:va + 6] = 0
        self.model.body_gravcomp[body.id] = 0.0

    def parts_mm(self, delivered: int) -> list:
        """Where the first `delivered` infeed blocks are (mm, z above the table)."""
        out = []
        for k in range(delivered):
            pos = self.data.xpos[self.model.body(f"part{k}").id]
            out.append([round(1000 * float(pos[0]), 2), round(1000 * float(pos[1]), 2),
                        round(1000 * float(pos[2] - P.TABLE_HEIGHT), 2)])
        return out

    def forward(self, j1, j2) -> tuple:
        """The tip's x, y (m) from the two arm joints: the kinematics the
        firmware's MLIB-C must match."""
        return (P.LINK1 * math.cos(j1) + P.LINK2 * math.cos(j1 + j2),
                P.LINK1 * math.sin(j1) + P.LINK2 * math.sin(j1 + j2))


# The servo loop's period and the planner's segment (board.md): the units of
# the feed-forward gains below.
SERVO_TICK = 0.002
SEGMENT = 0.010
DAC_VOLTS_PER_STEP = B.DAC_VOLTS_PER_STEP


def feedforward_gains(posture=(0.0, math.pi / 2, 0.0, 0.0)):
    """Per axis, what the planner adds to the servo output for a segment
    (DAC steps): KV x v / 65536 for the viscous drag, KA x dv / 65536 for
    the inertia and KC x sign(v) for the Coulomb friction, with v the setpoint's
    step (1/256 count per servo tick) and dv its change from the last
    segment.  From the drives' figures and the arm's inertia as MuJoCo
    has it at `posture` (the ready posture: J1's inertia varies with the
    elbow; the loop takes up the rest)."""
    arm = Arm(initial=posture, blocks=0, parts=0)
    m = np.zeros((arm.model.nv, arm.model.nv))
    mujoco.mj_fullM(arm.model, arm.data, m)
    out = []
    for i, d in enumerate(P.DRIVES):
        per_step = d.joint_effort(DAC_VOLTS_PER_STEP)            # N m (N) per DAC step
        cpu = d.counts_per_unit
        inertia = m[arm._vadr[i], arm._vadr[i]]
        speed = 1 / (256 * cpu * SERVO_TICK)                     # unit/s per v unit
        accel = speed / SEGMENT                                   # unit/s^2 per dv unit
        out.append((round(65536 * d.viscous * speed / per_step), round(65536 * inertia * accel / per_step),
                    round(d.coulomb / per_step)))
    return out
