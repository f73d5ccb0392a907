"""The arm model, its drives and the bridge to the servo I/O block."""
import math
import random

import pytest

from scara86.emulator.chips.servo_io import ServoIO
from scara86.emulator.clock import MASTER_HZ, Clock
from scara86.sim import params as P
from scara86.sim.arm import Arm
from scara86.sim.bridge import ServoBridge


def test_tip_follows_the_scara_geometry():
    rng = random.Random(1)
    for _ in range(20):
        q = (rng.uniform(-2, 2), rng.uniform(-2.4, 2.4), rng.uniform(0, 0.2), rng.uniform(-3, 3))
        arm = Arm(initial=q, blocks=0)
        x, y = arm.forward(q[0], q[1])
        t = arm.tool()
        assert t["x"] == pytest.approx(1000 * x, abs=1e-6)
        assert t["y"] == pytest.approx(1000 * y, abs=1e-6)
        assert t["z"] == pytest.approx(1000 * (P.QUILL_TOP - q[2]), abs=1e-6)


def test_reach_and_mechanical_ranges():
    arm = Arm(blocks=0)
    assert arm.tool()["x"] == pytest.approx(850)
    j1 = arm.model.joint("J1")
    assert j1.range[1] == pytest.approx(math.radians(124))          # the hard stop, past the switch


def test_drive_effort_from_dac_volts():
    j1, j2, z, j4 = P.DRIVES
    assert j1.joint_effort(10.0) == pytest.approx(0.25 * 1.0 * 10 * 100)     # 250 N m
    assert z.joint_effort(1.0) == pytest.approx(0.12 * 2 * math.pi * 50)     # N from the ball screw
    assert j1.counts_per_unit == pytest.approx(100 * 4000 / (2 * math.pi))
    assert z.counts_per_unit == pytest.approx(200_000)                       # 0.005 mm per count


def bridged(**kw):
    clock = Clock()
    io = ServoIO()
    arm = Arm(**kw)
    return clock, io, arm, ServoBridge(clock, io, arm)


def run(clock, seconds):
    clock.fire_due(clock.now + int(seconds * MASTER_HZ))


def test_physics_is_stepped_from_the_master_clock():
    clock, io, arm, br = bridged(blocks=0)
    run(clock, 0.010)
    assert br.steps == 20 and arm.time == pytest.approx(0.010)


def test_volts_turn_the_joint_and_the_encoder_counts_it():
    clock, io, arm, br = bridged(blocks=0)
    io.write(0x05, 0x03)                      # J1 amplifier on
    io.write(0x02, 0x00)
    io.write(0x03, 0x0A)                      # +2.5 V
    run(clock, 0.1)
    q = arm.q()[0]
    assert q > 0.01
    assert io.read(0x00) | io.read(0x01) << 8 == round(q * P.DRIVES[0].counts_per_unit) & 0xFFFF


@pytest.mark.parametrize("code", (0x000, 0x3A7, 0x800, 0x801, 0xC40, 0xFFF))
def test_the_bridge_applies_each_drives_effort_for_its_dac_code_exactly(code):
    # The bridge's kernel and Drive.joint_effort: the same floats, bit for bit
    # (the kernel keeps the formula's order of operations).
    from scara86.emulator.chips.servo_io import code_volts
    clock, io, arm, br = bridged(blocks=0)
    for axis in range(4):
        io.write(16 * axis + 0x05, 0x03)          # amplifier on, brake released
        io.write(16 * axis + 0x02, code & 0xFF)
        io.write(16 * axis + 0x03, code >> 8)
    br._step()
    assert br.efforts() == [d.joint_effort(code_volts(code)) for d in P.DRIVES]


def test_amplifier_off_means_no_torque():
    clock, io, arm, br = bridged(blocks=0)
    io.write(0x02, 0xFF)
    io.write(0x03, 0x0F)                      # +10 V, but the amplifier is off
    run(clock, 0.1)
    assert abs(arm.q()[0]) < 1e-6


def test_brake_holds_the_quill_until_released():
    clock, io, arm, br = bridged(blocks=0)
    run(clock, 0.2)
    assert arm.q()[2] < 0.0005                # held
    io.write(0x25, 0x02)                      # brake released, amplifier off: it drops
    run(clock, 0.2)
    assert arm.q()[2] > 0.02                  # falls against the screw's viscous drag


def test_home_and_limit_switches():
    clock, io, arm, br = bridged(initial=(math.radians(-10), math.radians(148), 0.0, 0.0), blocks=0)
    assert io.read(0x04) == 0                 # J1 below zero: home not made
    assert io.read(0x14) & 0b101 == 0b101     # J2 past +145 + 2 deg: home and upper limit
    assert io.read(0x24) & 1                  # Z at the top: home
    arm2 = Arm(initial=(math.radians(5), 0, 0.1, 0), blocks=0)
    io2 = ServoIO()
    ServoBridge(Clock(), io2, arm2)
    assert io2.read(0x04) & 1 and not io2.read(0x24) & 1


def test_encoders_count_from_the_power_on_pose():
    clock, io, arm, br = bridged(initial=(0.5, 0.0, 0.0, 0.0), blocks=0)
    assert io.read(0x00) == 0 and io.read(0x01) == 0


def test_blocks_rest_on_the_table():
    arm = Arm()
    arm.step(400)
    for x, y, z in arm.blocks_mm():
        assert z == pytest.approx(P.BLOCK * 500, abs=0.5)


def test_resting_blocks_sleep_and_the_arm_never_does():
    # MuJoCo's sleeping: a block at rest costs nothing until something
    # touches it; the arm (actuated) stays awake however long it holds still,
    # so a small effort after a long rest moves it at once.
    arm = Arm()
    arm.step(4000)
    blocks = [arm.model.body(f"block{k}").id for k in range(arm.blocks)]
    assert not any(arm.data.body_awake[b] for b in blocks)
    link = arm.model.body("link1").id
    assert arm.data.body_awake[link]
    before = arm.q()[0]
    arm.set_efforts([5.0, 0, 0, 0])
    arm.step(20)
    assert arm.q()[0] > before + 1e-6


def _over_block0():
    """J1, J2 with the tool over the feeder's first block (elbow positive)."""
    fx, fy = P.FEEDER
    r = math.hypot(fx, fy)
    c2 = (r * r - P.LINK1 ** 2 - P.LINK2 ** 2) / (2 * P.LINK1 * P.LINK2)
    j2 = math.acos(c2)
    return math.atan2(fy, fx) - math.atan2(P.LINK2 * math.sin(j2), P.LINK1 + P.LINK2 * math.cos(j2)), j2


def test_gripper_holds_a_block_by_contact():
    # The tool over block 0, lowered around it; close; lift: the block comes along.
    fx, fy = P.FEEDER
    j1, j2 = _over_block0()
    block_top = 0.030
    dz = P.QUILL_TOP - block_top + 0.020      # fingertips 20 mm down the block's sides
    arm = Arm(initial=(j1, j2, 0.0, -(j1 + j2)), blocks=1)
    # Drive Z with a stiff PD in Python (this test is about the fingers).
    def move_z(target, steps):
        for _ in range(steps):
            q, v = arm.q()[2], arm.qdot()[2]
            arm.set_efforts([0, 0, 4000 * (target - q) - 200 * v - 3.1 * 9.81, 0])   # Z is positive down
            arm.step()
    move_z(dz, 2000)
    arm.set_gripper(True)
    move_z(dz, 600)
    move_z(0.0, 2000)
    x, y, z = arm.blocks_mm()[0]
    assert z > 50                              # lifted off the table
    assert math.hypot(x - 1000 * fx, y - 1000 * fy) < 5
    arm.set_gripper(False)
    move_z(0.0, 1500)
    assert arm.blocks_mm()[0][2] < 20          # let go: it fell


def test_a_gripped_block_barely_walks_along_the_jaws_as_the_arm_swings():
    # The contact settings' purpose (docs/arm.md "Contacts"): MuJoCo's soft
    # default contacts let a held block walk 4-6 mm along the jaws per radian
    # swung.  Grip block 0, lift it, swing J1 a radian out and back twice
    # under a stiff PD: the block, seen from the tool, moves under 0.4 mm
    # per swing and does not slide down the jaws.
    j1, j2 = _over_block0()
    arm = Arm(initial=(j1, j2, 0.0, -(j1 + j2)), blocks=1)
    target = [j1, j2, P.QUILL_TOP - 0.030 + 0.020, -(j1 + j2)]
    block, tip = arm.model.body("block0").id, arm._tip

    def hold(steps, j1_at=None):
        for i in range(steps):
            if j1_at:
                target[0] = j1_at(i)
            q, v = arm.q(), arm.qdot()
            arm.set_efforts([3000 * (target[0] - q[0]) - 150 * v[0], 3000 * (target[1] - q[1]) - 150 * v[1],
                             4000 * (target[2] - q[2]) - 200 * v[2] - 3.1 * 9.81, 300 * (target[3] - q[3]) - 10 * v[3]])
            arm.step()

    def seen_from_the_tool():
        d = arm.data
        return d.site_xmat[tip].reshape(3, 3).T @ (d.xpos[block] - d.site_xpos[tip]) * 1000

    hold(2000)
    arm.set_gripper(True)
    hold(600)
    target[2] = 0.0
    hold(2000)
    assert arm.blocks_mm()[0][2] > 50
    start = seen_from_the_tool()
    for swing in range(4):
        a, b = target[0], target[0] + (1.0 if swing % 2 == 0 else -1.0)
        hold(2000, lambda i: a + (b - a) * (1 - math.cos(math.pi * i / 2000)) / 2)
        hold(1000)
    walk = seen_from_the_tool() - start
    assert math.hypot(*walk) < 0.4 * 4
    assert abs(walk[2]) < 0.1                  # mm down the jaws over the four swings
    assert arm.blocks_mm()[0][2] > 50          # still held


def test_the_committed_feedforward_gains_are_what_mujoco_gives():
    """sim/params.py keeps the planner's feed-forward gains as data (the
    firmware build reads them without MuJoCo); they must be what the drives
    and MuJoCo's inertia give today."""
    from scara86.sim.arm import feedforward_gains
    from scara86.sim.params import FF_GAINS
    assert tuple(tuple(g) for g in feedforward_gains()) == FF_GAINS, \
        "the arm changed: put sim.arm.feedforward_gains() into sim/params.py FF_GAINS and rebuild the firmware"


def test_building_the_firmware_headers_imports_no_mujoco(tmp_path):
    import subprocess
    import sys
    from tests.conftest import ROOT
    code = ("import sys, tools.genheader as g; g.main([sys.argv[1]]); "
            "assert 'mujoco' not in sys.modules, 'genheader imported MuJoCo'")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "FF_GAINS" in (tmp_path / "board.h").read_text()
