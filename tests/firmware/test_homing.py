"""ZERO-RETURN and HERE on both boards with the arm in MuJoCo: the homing
runs through the 8086, the dual-port RAM, the 8085's servo loop, the
bridge and the physics, and back through the encoders and switches."""
import json
import math
import subprocess
import sys

import pytest

from tests.conftest import ROOT


def boot(folder, text):
    script = folder / "home.txt"
    script.write_text(text)
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--script", str(script), "--json",
                        "--nvram", "none"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def homed_run(tmp_path_factory):
    return boot(tmp_path_factory.mktemp("h"), "HERE P\nZERO-RETURN\nHERE P\nLDIR\n")


@pytest.fixture(scope="module")
def moved_run(tmp_path_factory):
    """Homed, then moved to a pose with the elbow bent (HERE with it straight,
    as ZERO-RETURN leaves it, is refused: MOVE could not return there)."""
    return boot(tmp_path_factory.mktemp("m"), "ZERO-RETURN\nLSET A = 600, 300, 50, 0\nEDIT M\nMOVE A\nE\n"
                "RUN M\nHERE P\nLDIR\n")


def test_here_before_homing_is_refused(homed_run):
    c = homed_run["console"]
    assert c.index("? HERE: the arm is not homed (ZERO-RETURN first)") < c.index("ZERO-RETURN: all axes homed")


def test_zero_return_homes_every_axis_on_its_switch(homed_run):
    c = homed_run["console"]
    assert "ZERO-RETURN Z\nZERO-RETURN J1\nZERO-RETURN J2\nZERO-RETURN J4\nZERO-RETURN: all axes homed" in c
    robot = homed_run["robot"]
    assert robot["homed"] is True
    # The arm started at J1 20, J2 -30, J4 10 deg, Z 30 mm; now it stands on
    # its home edges (within a tenth of a degree; Z's edge is 1 mm from the top).
    assert all(abs(j) < 0.1 for j in robot["joints_deg"]), robot["joints_deg"]
    assert abs(robot["z_mm"] - 1.0) < 0.3
    assert homed_run["faults"] == []


def test_here_with_the_elbow_straight_after_homing_is_refused(homed_run):
    assert "? HERE: the arm stands at the edge of its reach" in homed_run["console"]


def test_here_reads_the_arm_where_mujoco_has_it(moved_run):
    line = [ln for ln in moved_run["console"].splitlines() if ln.startswith("P ") and " X " in ln][0]
    nums = [float(v) for v in line.replace("mm", " ").replace("deg", " ").split()[2:10:2]]   # X Y Z R (joints follow)
    x, y = nums[0], nums[1]
    tx, ty = moved_run["robot"]["tool_mm"][:2]
    assert math.hypot(x - tx, y - ty) < 0.5          # homing within a few encoder counts, FK 0.03 mm
