"""The MJCF of the arm and its work cell, written from `params.py`."""
from __future__ import annotations

from . import params as P


def _joint(d: P.Drive) -> str:
    stop = 2 * P.LIMIT_MARGIN[d.kind]
    axis = "0 0 1" if d.kind == "hinge" else "0 0 -1"       # the quill travels down
    return (f'<joint name="{d.name}" type="{d.kind}" axis="{axis}" limited="true" '
            f'range="{d.lower - stop:.6f} {d.upper + stop:.6f}" damping="{d.viscous}" '
            f'frictionloss="{d.coulomb}" armature="{d.armature:.6f}"/>')


# Where the infeed's blocks wait before upstream delivers them: out of the
# cell, held up against gravity (gravcomp) so that they touch nothing.
PART_STORE = (-1.5, -1.0, 2.5)


def _payload(kg: float) -> str:
    """A payload on the wrist: mass only (it touches nothing), at the flange."""
    if not kg:
        return ""
    return (f'<geom name="payload" type="box" size="0.015 0.015 0.005" pos="0 0 0.015" mass="{kg}" '
            'contype="0" conaffinity="0" rgba="0.8 0.5 0.1 1"/>')


def mjcf(blocks=9, parts=P.INFEED_PARTS, payload_kg: float = 0.0, drives=P.DRIVES,
         timestep: float = P.PHYSICS_DT) -> str:
    """The cell's MJCF; `payload_kg`: a mass carried on the wrist beside the
    gripper (a tool or a load, for a sweep's payload axis); `drives` and
    `timestep`: the joints' drives and the physics step (a sweep's friction
    and physics_dt axes).  The defaults are the model of every other run."""
    j1, j2, z, j4 = drives
    h = P.BASE_HEIGHT
    table_top = P.TABLE_HEIGHT
    tip_drop = h - table_top - P.QUILL_TOP              # from the arm plane to the tip at Z = 0
    half = P.BLOCK / 2
    fx, fy = P.FEEDER
    block_bodies = []
    for k in range(blocks):
        bx = fx + (k % 3) * P.FEEDER_PITCH
        by = fy + (k // 3) * P.FEEDER_PITCH
        block_bodies.append(
            f'<body name="block{k}" pos="{bx:.4f} {by:.4f} {table_top + half + 0.0005:.4f}">'
            f'<freejoint/><geom type="box" size="{half} {half} {half}" mass="{P.BLOCK_MASS}" '
            f'rgba="0.8 0.5 0.1 1" friction="1.0 0.01 0.001"/></body>')
    for k in range(parts):
        sx, sy, sz = PART_STORE
        block_bodies.append(
            f'<body name="part{k}" pos="{sx:.4f} {sy + 0.1 * k:.4f} {sz:.4f}" gravcomp="1">'
            f'<freejoint/><geom type="box" size="{half} {half} {half}" mass="{P.BLOCK_MASS}" '
            f'rgba="0.2 0.6 0.2 1" friction="1.0 0.01 0.001"/></body>')
    nx, ny = P.INFEED
    px, py = P.PALLET
    m = P.MASSES
    # The solver's settings, measured on the demo (docs/arm.md "Contacts"):
    # noslip iterations keep the placed blocks within 0.6 mm (without them
    # the worst is 0.62 mm, for a third less of mj_step); the dense Jacobian
    # gives the same run as the sparse one (nv = 84, mostly asleep) in
    # 12.5 us a step instead of 15.6.
    flange = (f'<geom name="flange" type="box" size="0.030 0.035 0.010" mass="{m["gripper"]}" '
              f'rgba="0.4 0.4 0.4 1"/>' + _payload(payload_kg))
    return f"""<mujoco model="scara86">
  <compiler angle="radian"/>
  <option timestep="{timestep}" gravity="0 0 -9.81" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="4" jacobian="dense"
          o_solref="0.002 1" o_solimp="0.95 0.99 0.001"><flag override="enable" sleep="enable"/></option>
  <worldbody>
    <light pos="0.5 0 2.5" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.7 0.7 0.7 1"/>
    <geom name="table" type="box" pos="0.55 0 {table_top / 2}" size="0.35 0.75 {table_top / 2}" rgba="0.5 0.4 0.3 1"/>
    <geom name="pallet" type="box" pos="{px + P.PALLET_PITCH:.4f} {py + P.PALLET_PITCH:.4f} {table_top + 0.0005}"
          size="0.09 0.09 0.0005" rgba="0.2 0.3 0.8 1" contype="0" conaffinity="0"/>
    <geom name="nest" type="box" pos="{nx:.4f} {ny:.4f} {table_top + 0.0005}"
          size="{half + 0.005} {half + 0.005} 0.0005" rgba="0.2 0.6 0.2 1" contype="0" conaffinity="0"/>
    <site name="part_eye" pos="{nx:.4f} {ny - P.PART_EYE_GAP:.4f} {table_top + half:.4f}" zaxis="0 1 0" size="0.004"/>
    <geom name="column" type="cylinder" pos="0 0 {h / 2}" size="0.12 {h / 2}" rgba="0.3 0.3 0.3 1"/>
    <body name="link1" pos="0 0 {h}">
      {_joint(j1)}
      <geom type="box" pos="{P.LINK1 / 2} 0 0.04" size="{P.LINK1 / 2 + 0.05} 0.07 0.04" mass="{m['link1']}"
            rgba="0.9 0.9 0.9 1"/>
      <body name="link2" pos="{P.LINK1} 0 0">
        {_joint(j2)}
        <geom type="box" pos="{P.LINK2 / 2} 0 -0.035" size="{P.LINK2 / 2 + 0.04} 0.055 0.03" mass="{m['link2']}"
              rgba="0.9 0.9 0.9 1"/>
        <body name="quill" pos="{P.LINK2} 0 0">
          {_joint(z)}
          <geom type="cylinder" pos="0 0 {-tip_drop / 2}" size="0.016 {tip_drop / 2 - 0.03}" mass="{m['quill']}"
                rgba="0.6 0.6 0.6 1" contype="0" conaffinity="0"/>
          <body name="wrist" pos="0 0 {-tip_drop + 0.060}">
            {_joint(j4)}
            {flange}
            <body name="finger_l" pos="0 0.025 -0.035">
              <joint name="grip_l" type="slide" axis="0 -1 0" limited="true" range="0 0.025" damping="5"/>
              <geom type="box" size="0.012 0.004 0.025" mass="0.05" friction="1.5 0.02 0.002" rgba="0.2 0.2 0.2 1"/>
            </body>
            <body name="finger_r" pos="0 -0.025 -0.035">
              <joint name="grip_r" type="slide" axis="0 1 0" limited="true" range="0 0.025" damping="5"/>
              <geom type="box" size="0.012 0.004 0.025" mass="0.05" friction="1.5 0.02 0.002" rgba="0.2 0.2 0.2 1"/>
            </body>
            <site name="tip" pos="0 0 -0.060" size="0.003"/>
          </body>
        </body>
      </body>
    </body>
    {''.join(block_bodies)}
  </worldbody>
  <actuator>
    <motor name="J1" joint="J1"/>
    <motor name="J2" joint="J2"/>
    <motor name="Z" joint="Z"/>
    <motor name="J4" joint="J4"/>
    <position name="grip_l" joint="grip_l" kp="400" forcerange="-20 20" forcelimited="true"/>
    <position name="grip_r" joint="grip_r" kp="400" forcerange="-20 20" forcelimited="true"/>
  </actuator>
  <sensor>
    <rangefinder name="part_sensor" site="part_eye"/>
  </sensor>
  <equality>
    <!-- the jaws are geared together (rack and pinion), so they close centred on the tool -->
    <joint joint1="grip_l" joint2="grip_r" polycoef="0 1 0 0 0" solref="0.002 1"/>
  </equality>
</mujoco>
"""
