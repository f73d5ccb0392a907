"""MLIB-C's kinematics, run on the emulated 8086 (fixed point, no floating
point), against a double-precision reference over the whole workspace."""
import math
import random

import pytest

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM
from scara86.tools.fwcall import FirmwareCall

L1, L2 = 450.0, 400.0
TARGET_MM = 0.05


@pytest.fixture(scope="module")
def fw():
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)))
    assert ConsoleSession(m).run_script([], 5 * MASTER_HZ)        # up, at the prompt
    return FirmwareCall(m)


def fk_ref(j1, j2):
    return L1 * math.cos(j1) + L2 * math.cos(j1 + j2), L1 * math.sin(j1) + L2 * math.sin(j1 + j2)


def workspace_points(n, seed):
    rng = random.Random(seed)
    pts = []
    for k in range(n):
        r = 50.05 + (849.9 - 50.05) * (k + rng.random()) / n          # every radius band
        t = rng.uniform(-math.pi, math.pi)
        pts.append((round(r * math.cos(t), 2), round(r * math.sin(t), 2)))
    return pts + [(850.0, 0.0), (0.0, -849.99), (50.01, 0.0), (-450.0, 400.0)]


def ik(fw, x, y, righty=True):
    fw.write_longs("_kin_pose", [round(x * 100), round(y * 100), 5000, 4500])
    status = fw("_mlib_ik", 1 if righty else 0) & 0xFFFF
    return status, fw.read_longs("_kin_joint", 4)


def test_inverse_kinematics_over_the_whole_workspace(fw):
    worst = 0.0
    for x, y in workspace_points(300, seed=1):
        for righty in (True, False):
            status, j = ik(fw, x, y, righty)
            assert status == 0, (x, y)
            j1, j2 = math.radians(j[0] * 1e-4), math.radians(j[1] * 1e-4)
            assert (j2 >= 0) == righty or abs(j2) < 1e-4
            xr, yr = fk_ref(j1, j2)
            worst = max(worst, math.hypot(xr - x, yr - y))
            assert j[2] == 5000                                      # Z passes through
            assert j[0] + j[1] + j[3] == 4500 * 100                  # roll = J1 + J2 + J4
    print(f"\nMLIB-C inverse kinematics: worst {worst:.4f} mm over 608 solutions")
    assert worst < TARGET_MM


def test_forward_kinematics_over_the_joint_space(fw):
    rng = random.Random(2)
    worst = 0.0
    for _ in range(300):
        j1, j2 = rng.uniform(-120, 120), rng.uniform(-145, 145)
        fw.write_longs("_kin_joint", [round(j1 * 1e4), round(j2 * 1e4), 1234, round(30 * 1e4)])
        fw("_mlib_fk")
        p = fw.read_longs("_kin_pose", 4)
        xr, yr = fk_ref(math.radians(round(j1 * 1e4) * 1e-4), math.radians(round(j2 * 1e4) * 1e-4))
        worst = max(worst, math.hypot(p[0] / 100 - xr, p[1] / 100 - yr))
        assert p[2] == 1234
    print(f"\nMLIB-C forward kinematics: worst {worst:.4f} mm over 300 poses")
    assert worst < TARGET_MM


def test_out_of_reach_is_refused(fw):
    for x, y in ((851, 0), (0, 900), (30, 30), (0, 0), (-1000, 2000)):
        status, _ = ik(fw, x, y)
        assert status == 0xFFFF, (x, y)


def test_the_arm_points_along_each_axis(fw):
    # J1 + phi is atan2(y, x): the four half-axes of the base frame.
    for (x, y), want in (((600, 0), 0), ((0, 600), 90), ((0, -600), -90)):
        status, j = ik(fw, x, y)
        j1, j2 = math.radians(j[0] * 1e-4), math.radians(j[1] * 1e-4)
        phi = math.atan2(L2 * math.sin(j2), L1 + L2 * math.cos(j2))
        assert math.degrees(j1 + phi) == pytest.approx(want, abs=0.001)
    status, j = ik(fw, -600, 0)
    j1, j2 = math.radians(j[0] * 1e-4), math.radians(j[1] * 1e-4)
    phi = math.atan2(L2 * math.sin(j2), L1 + L2 * math.cos(j2))
    assert abs(math.degrees(j1 + phi)) == pytest.approx(180, abs=0.001)


@pytest.mark.parametrize("n", [0, 1, 2, 3, 15, 16, 17, 99, 1_000_000, 1_156_000_000, 2**30, 4_000_000_000])
def test_isqrt32_rounds_to_the_nearest(fw, n):
    assert fw("_isqrt32", n & 0xFFFF, n >> 16) == math.isqrt(n) + (n - math.isqrt(n) ** 2 > math.isqrt(n))


@pytest.mark.parametrize("a,b", [(1, 2), (1, 3), (5, 1000), (12345, 67890), (2**29, 2**29 + 5)])
def test_frac20_divides_with_20_fraction_bits(fw, a, b):
    assert fw("_frac20", a & 0xFFFF, a >> 16, b & 0xFFFF, b >> 16) == (a << 20) // b


def test_ik_takes_a_bounded_number_of_clocks(fw):
    ik(fw, 300.0, 200.0)
    clocks = fw.cycles
    print(f"\nMLIB-C inverse kinematics: {clocks} 8086 clocks ({clocks / 5000:.2f} ms at 5 MHz)")
    assert clocks < 5_000_000 // 100                                  # a 10 ms motion tick's budget


# ---- path planning ----------------------------------------------------------

def plan(fw, d, vmax, amax):
    base = fw.syms.linear("_edit_buf")                       # scratch in the data segment
    off = int(fw.syms.entries["_edit_buf"]["addr"].split(":")[1], 16)
    data = b"".join((v & 0xFFFFFFFF).to_bytes(4, "little") for v in list(d) + list(vmax) + list(amax))
    fw.cpu.uc.mem_write(base, data)
    status = fw("_mlib_plan", off, off + 16, off + 32, 4) & 0xFFFF
    T = int.from_bytes(fw.board.read_symbol("_plan_T", 2), "little")
    Ta = int.from_bytes(fw.board.read_symbol("_plan_Ta", 2), "little")
    return status, T, Ta


def positions(fw, d, T):
    out = []
    for k in range(T + 1):
        if k == T:
            out.append(list(d))
            continue
        f = fw("_mlib_profile", k) & 0xFFFF
        out.append([_signed32(fw("_mulfrac", di & 0xFFFF, (di >> 16) & 0xFFFF, f)) for di in d])
    return out


def _signed32(v):
    v &= 0xFFFFFFFF
    return v - (1 << 32) if v & 0x80000000 else v


@pytest.mark.parametrize("d", [
    (40000, -12000, 3000, 0),          # a long move: J1 leads
    (-300, 250, 0, 100),               # a short one: triangle-ish
    (0, 0, 20000, 0),                  # Z alone
])
def test_trapezoidal_moves_start_and_stop_together_within_limits(fw, d):
    vmax, amax = (667, 533, 400, 333), (67, 53, 40, 33)
    status, T, Ta = plan(fw, d, vmax, amax)
    assert status == 0 and T >= 2 * Ta >= 2
    pos = positions(fw, d, T)
    for i in range(4):
        track = [p[i] for p in pos]
        assert track[0] == 0 and track[-1] == d[i]                    # from start to target
        steps = [b - a for a, b in zip(track, track[1:])]
        assert all(s * (1 if d[i] >= 0 else -1) >= 0 for s in steps)   # never backwards
        assert max(abs(s) for s in steps) <= vmax[i] + 1               # speed limit
        accel = [b - a for a, b in zip(steps, steps[1:])]
        assert max(abs(a) for a in accel) <= amax[i] + 2              # acceleration limit
        if d[i]:
            moving = [k for k, s in enumerate(steps) if s]
            assert moving[0] <= 1 and moving[-1] >= T - 2              # all joints the whole move
    # the slowest joint sets the time: at top speed for most of it (a short
    # move still takes the full acceleration and deceleration)
    lead = max(range(4), key=lambda i: abs(d[i]) / vmax[i])
    assert T <= max(2 * Ta, abs(d[lead]) / vmax[lead] + Ta + 2)


def test_plan_refuses_bad_limits(fw):
    assert plan(fw, (100, 0, 0, 0), (0, 1, 1, 1), (1, 1, 1, 1))[0] == 0xFFFF
