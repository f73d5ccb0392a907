"""Motion, end to end: programs typed at the console, planned by MCOM-30
on the 8086, interpolated by the 8085's servo loop and measured on the arm
in MuJoCo."""
import math

import pytest

from scara86.emulator import board as B
from tests.firmware.cell import Cell, deviation_from_line

SERVO_TICK = 0.002


@pytest.fixture(scope="module")
def cell():
    c = Cell()
    c.script(["ZERO-RETURN", "LSET A = 500, 300, 50, 0", "LSET B = 600, -300, 80, 30",
              "LSET C = 300, 600, 20, -40", "LSET V = 650, 100, 40, 0", "LSET W = 550, -150, 40, 10"])
    c.program("TOA", ["MOVE A"])
    return c


def moving_span(samples, axis):
    """The first and last sample at which an axis' interpolated setpoint changes."""
    ch = [i for i in range(1, len(samples)) if samples[i].setpoint[axis] != samples[i - 1].setpoint[axis]]
    return samples[ch[0]].t, samples[ch[-1]].t


def test_moves_keeps_the_tool_on_the_straight_line(cell):
    cell.script(["RUN TOA"])
    cell.program("LINE", ["MOVES B"])
    cell.record()
    starved = cell.m.main.read_symbol("_seg_starved", 2)
    assert "RUN LINE: done" in cell.script(["RUN LINE"])
    # the 8086 kept ahead of the servo board all the way (the line's inverse
    # kinematics is the heaviest planning there is)
    assert cell.m.main.read_symbol("_seg_starved", 2) == starved
    pts = [s.tool for s in cell.samples]
    dev = deviation_from_line(pts, (500, 300), (600, -300))
    assert max(dev) < 0.5, max(dev)                                # MuJoCo's tool, the whole move
    end = pts[-1]
    assert math.hypot(end[0] - 600, end[1] + 300) < 0.5
    assert abs((150 - end[2]) - 80) < 0.3                          # z: 80 mm down (the tip 150 mm above at 0)
    assert abs(end[3] - 30) < 0.2                                  # roll
    # it was a real move at speed, not a creep
    speed = max(math.hypot(b.tool[0] - a.tool[0], b.tool[1] - a.tool[1]) / (b.t - a.t)
                for a, b in zip(cell.samples[::20], cell.samples[20::20]))
    assert speed > 250                                             # mm/s (100 %: 300)


def test_move_starts_and_stops_every_joint_together(cell):
    cell.script(["RUN TOA"])
    cell.run_for(0.5)                                              # at rest at A
    cell.program("JM", ["MOVE C"])
    cell.record()
    cell.script(["RUN JM"])
    spans = [moving_span(cell.samples, a) for a in range(4)]
    starts, stops = [s for s, _ in spans], [e for _, e in spans]
    assert max(starts) - min(starts) <= SERVO_TICK, spans
    assert max(stops) - min(stops) <= SERVO_TICK, spans
    assert min(stops) - max(starts) > 0.5                          # a real move
    # The arm itself, in MuJoCo: every joint has gone 0.1 % of its travel
    # within 20 ms of the others and is within 0.1 % of the end within 60 ms
    # of them (each joint's own servo lag: J2, the lightest gains, is last).
    s = cell.samples
    q0, q1 = s[0].q, s[-1].q
    left = [next(p.t for p in s if abs(p.q[a] - q0[a]) > 0.001 * abs(q1[a] - q0[a])) for a in range(4)]
    came = [next(p.t for p in s if abs(p.q[a] - q0[a]) > 0.999 * abs(q1[a] - q0[a])) for a in range(4)]
    assert max(left) - min(left) < 0.020 and max(came) - min(came) < 0.060, (left, came)
    # and in MuJoCo each joint ends where C puts it (J1, J2 from the same IK the test computes)
    x, y = 300, 600
    r = math.hypot(x, y)
    j2 = math.acos((r * r - 450 ** 2 - 400 ** 2) / (2 * 450 * 400))
    j1 = math.atan2(y, x) - math.atan2(400 * math.sin(j2), 450 + 400 * math.cos(j2))
    q = cell.arm.q()
    assert abs(math.degrees(q[0] - j1)) < 0.05 and abs(math.degrees(q[1] - j2)) < 0.05
    assert abs(1000 * q[2] - 20) < 0.2


def test_program_speed_times_monitor_speed_scales_the_move(cell):
    durations = {}
    for pct in (100, 50):
        cell.script(["RUN TOA"])
        name = {100: "FULL", 50: "HALF"}[pct]
        cell.program(name, [f"SPEED {pct}", "MOVE C"])
        cell.record()
        cell.script([f"RUN {name}"])
        t0, t1 = moving_span(cell.samples, 0)
        durations[pct] = t1 - t0
    assert 1.7 < durations[50] / durations[100] < 2.3, durations
    cell.script(["SPEED 50", "RUN TOA"])
    cell.record()
    cell.script(["RUN HALF"])                                      # 50 % of 50 %
    t0, t1 = moving_span(cell.samples, 0)
    cell.script(["SPEED 100"])
    assert 1.7 < (t1 - t0) / durations[50] < 2.3


def test_movep_passes_the_via_points_without_stopping(cell):
    cell.script(["RUN TOA"])
    cell.program("VIA", ["VPNT V", "VPNT W", "MOVEP B"])
    cell.record()
    cell.script(["RUN VIA"])
    s = cell.samples
    for vx, vy in ((650, 100), (550, -150)):
        assert min(math.hypot(p.tool[0] - vx, p.tool[1] - vy) for p in s) < 2.0
    t0, t1 = moving_span(s, 0)
    inner = [p for p in s if t0 + 0.3 < p.t < t1 - 0.3]
    assert min(math.hypot(p.qdot[0], p.qdot[1]) for p in inner) > 0.05    # rad/s: never stopped
    assert math.hypot(s[-1].tool[0] - 600, s[-1].tool[1] + 300) < 0.5


def test_xmove_stops_when_its_input_comes_on(cell):
    cell.script(["RUN TOA"])
    cell.program("GUARD", ["XMOVE B, 3", "SIGNAL 1"])
    ppi = cell.m.main.ppi
    cell.s.type(b"RUN GUARD\r")
    cell.run_for(1.2)
    ppi.set_input("A", 0x04)                                      # input 3 on: something touched
    cell.record()
    t = cell.script([])
    ppi.set_input("A", 0x00)
    assert "RUN GUARD: done" in t
    end = cell.samples[-1].tool
    dev = deviation_from_line([end], (500, 300), (600, -300))[0]
    assert dev < 0.5 and math.hypot(end[0] - 600, end[1] + 300) > 100    # stopped on the line, short of B
    assert cell.m.main.ppi.output("B") & 1                        # and went on with the next line


def test_ctrl_c_brings_the_arm_to_a_smooth_stop(cell):
    cell.script(["RUN TOA"])
    cell.program("LONG", ["SPEED 30", "MOVE C", "SIGNAL 2"])
    cell.s.type(b"RUN LONG\r")
    cell.run_for(1.0)
    cell.record()
    cell.s.type(b"\x03")
    t = cell.script([])
    assert "RUN LONG aborted at line 2" in t
    assert not cell.m.main.ppi.output("B") & 2
    q = cell.arm.q()
    assert abs(math.degrees(q[1]) - 66.4) > 5                     # short of C's elbow
    # decelerated, not stopped dead: the setpoints' speed falls over more than 0.1 s
    s = cell.samples
    v = [abs(b.setpoint[0] - a.setpoint[0]) for a, b in zip(s[::4], s[4::4])]
    moving = [i for i, x in enumerate(v) if x > 0]
    assert (moving[-1] - moving[0]) * 4 * 0.0005 > 0.1
    assert max(v[moving[-1] - 5:]) < max(v) / 2


def test_getp_up_down_and_ready(cell):
    cell.script(["RUN TOA"])
    cell.program("UPD", ["DOWN 250", "GETP G", "UP 150", "GETP H", "READY"])
    cell.script(["RUN UPD"])
    t = cell.script(["LDIR"])
    g = [ln for ln in t.splitlines() if ln.startswith("G ")][0].split()
    h = [ln for ln in t.splitlines() if ln.startswith("H ")][0].split()
    assert abs(float(g[2]) - 500) < 0.5 and abs(float(g[5]) - 300) < 0.5
    assert abs(float(g[8]) - 75) < 0.3 and abs(float(h[8]) - 60) < 0.3    # 50 + 25 mm, then up 15
    q = cell.arm.q()
    assert abs(math.degrees(q[0])) < 0.05 and abs(math.degrees(q[1]) - 90) < 0.05
    assert abs(1000 * q[2]) < 0.3


def test_close_waits_for_the_next_motion(cell):
    """CLOSE closes the gripper as the next motion starts; OPENI at once."""
    cell.script(["RUN TOA"])
    seen = []
    watch = lambda br: seen.append((bool(cell.m.main.ppi.output("B") & 0x08), br.arm.gripper_closed))   # noqa: E731
    cell.m.bridge.observers.append(watch)
    cell.program("GR", ["SIGNAL -4", "CLOSE", "DELAY 50", "SIGNAL 4", "UP 10", "OPENI"])
    cell.script(["RUN GR"])
    cell.m.bridge.observers.remove(watch)
    signal = [i for i, (sig, _) in enumerate(seen) if sig][0]
    closed = [i for i, (_, c) in enumerate(seen) if c]
    assert closed and closed[0] > signal                          # not before SIGNAL 4: at UP
    assert not seen[-1][1]                                         # OPENI: open again


def test_close_belongs_to_a_motion_that_starts_not_one_refused(cell):
    """CLOSE, then a DOWN the quill's range refuses: the gripper stays open
    (it used to close as the refused motion was set up)."""
    cell.script(["RUN TOA"])
    cell.program("CR", ["OPENI", "CLOSE", "DOWN 2000"])
    t = cell.script(["RUN CR"])
    assert "? line 3: DOWN:" in t, t
    cell.run_for(0.2)
    assert not cell.arm.gripper_closed and not cell.m.servo.io.amp[B.GRIP_SLOT] & B.AMP_ON
    cell.program("CR2", ["UP 10"])                  # the CLOSE still waits for a motion that starts
    cell.script(["RUN CR2"])
    cell.run_for(0.2)
    assert not cell.arm.gripper_closed              # a new run starts with nothing pending


def test_unreachable_and_beyond_limit_poses_are_refused_before_moving(cell):
    cell.script(["RUN TOA"])
    t = cell.script(["LSET FAR = 900, 0, 50, 0", "LSET EDGE = 850, 0, 50, 0", "LSET PQ = 200, 600, 50, 0"])
    assert "? LSET: x, y out of reach" in t                     # refused where it is typed
    cell.program("REACH", ["SIGNAL 5", "SHIFT EDGE BY 5, 0, 0", "MOVE EDGE"])   # 850.5 mm: just beyond
    cell.program("LIMIT", ["MOVE PQ"])
    cell.program("DEEP", ["DOWN 2000"])
    cell.script(["LSET NEAR = 300, 200, 50, 0", "LSET OTHER = -250, 200, 50, 0"])
    cell.program("HOLE", ["MOVE NEAR", "MOVES OTHER"])
    cell.run_for(0.5)                                              # settled at A
    before = cell.arm.q()
    cell.record()
    t = cell.script(["RUN REACH"])
    assert "? line 3: MOVE: out of the arm's reach: EDGE" in t
    t = cell.script(["ULIMIT 1, 30", "RUN LIMIT"])
    assert "? line 1: MOVE: J1 would be above its upper soft limit: PQ" in t   # J1 32.6 or 110.6 deg
    t = cell.script(["ULIMIT 1, 120", "RUN DEEP"])
    assert "? line 1: DOWN: Z would be above its upper soft limit" in t
    after = cell.arm.q()
    # the arm did not move: not one setpoint changed, and MuJoCo's joints agree
    # (but for the servo's hold: the wrist hunts a few counts against its friction)
    assert all(p.setpoint == cell.samples[0].setpoint for p in cell.samples)
    assert max(abs(a - b) for a, b in zip(before, after)) < 5e-4
    # Both ends are fine, but the line passes 200 mm from J1's axis, where the
    # elbow would have to fold beyond its 145 degrees: refused before it
    # starts, and said so (not "J2 would be above its upper soft limit").
    t = cell.script(["RUN HOLE"])
    assert "? line 2: MOVES: the line passes 200 mm from J1: J2 cannot fold so far: OTHER" in t
    cell.run_for(0.3)
    x, y = cell.arm.tool()["x"], cell.arm.tool()["y"]
    assert math.hypot(x - 300, y - 200) < 0.5                      # it stands at NEAR


def test_motion_before_zero_return_is_refused_and_the_arm_stays():
    c = Cell()
    c.script(["LSET A = 500, 300, 50, 0"])
    c.program("EARLY", ["MOVE A"])
    before = c.arm.q()
    t = c.script(["RUN EARLY"])
    assert "? line 1: MOVE: the arm is not homed (ZERO-RETURN first)" in t
    c.run_for(0.5)
    assert max(abs(a - b) for a, b in zip(before, c.arm.q())) < 1e-4


def test_a_block_in_the_way_trips_a_following_error_reported_at_the_console():
    c = Cell(blocks=9)
    c.script(["ZERO-RETURN", "LSET OVER = 410, -390, 100, 0"])
    c.program("CRASH", ["MOVE OVER", "CLOSEI", "DELAY 30", "DOWN 450", "SIGNAL 6"])
    c.record(every=4)
    t = c.script(["RUN CRASH"])
    assert "servo fault on Z: following error; amplifiers off" in t
    assert "? line 4:" in t and not c.m.main.ppi.output("B") & 0x20
    io = c.m.servo.io
    assert all(not io.amplifier(i)["enabled"] for i in range(4))
    z = [s.q[2] for s in c.samples]
    assert 1000 * max(z) < 125                                    # stopped on the block's top (at 120 mm)
    c.run_for(0.5)
    assert abs(c.arm.qdot()[0]) < 1e-3 and abs(c.arm.qdot()[1]) < 1e-3
    t = c.script(["RUN CRASH"])
    assert "MOVE: the arm is not homed (ZERO-RETURN first)" in t   # until it is homed again


def test_a_fault_while_the_console_waits_is_told_at_once():
    """Somebody leans on the homed arm while it stands at the prompt: the
    following error trips, and the console says so without being asked."""
    c = Cell()
    c.script(["ZERO-RETURN"])
    dof = c.arm._vadr[0]
    c.arm.data.qfrc_applied[dof] = 900.0                  # N m on J1: more than its drive has
    start = len(c.s.transcript)
    c.run_for(1.0)
    c.arm.data.qfrc_applied[dof] = 0.0
    assert "! servo fault on J1: following error; amplifiers off" in c.s.transcript[start:]
    assert "MOVE: the arm is not homed" in c.script(["LSET A = 500, 300, 50, 0", "EDIT T", "MOVE A", "E",
                                                     "RUN T"])


def test_a_move_is_the_same_cycle_for_cycle_every_time():
    """Both boards and MuJoCo, twice from power-on: the same clocks, the same
    setpoints tick for tick, the same arm to the last bit."""
    runs = []
    for _ in range(2):
        c = Cell()
        c.script(["ZERO-RETURN", "LSET A = 500, 300, 50, 0"])
        c.program("TOA", ["MOVE A"])
        c.record(every=8)
        c.script(["RUN TOA"])
        runs.append((c.m.cycles(), c.m.main.cpu.busy_cycles, c.s.transcript,
                     [(p.t, p.setpoint, p.q) for p in c.samples]))
    assert runs[0] == runs[1]


def test_t_and_ts_teach_the_arms_pose_into_the_program(cell):
    cell.script(["RUN TOA"])
    cell.run_for(0.3)
    t = cell.script(["EDIT TEACH", "T TA", "TS TB", "TS TOOLONG", "L", "E", "LDIR"])
    assert "TA taught" in t and "TB taught" in t and "? TS loc: one location name" in t
    assert "  1  MOVE TA\n  2  MOVES TB\n" in t
    rows = [ln for ln in t.splitlines() if ln.startswith("TA ") and " X " in ln]
    assert rows, t
    row = rows[0].split()
    tool = cell.arm.tool()
    assert abs(float(row[2]) - tool["x"]) < 0.1 and abs(float(row[5]) - tool["y"]) < 0.1


def test_a_servo_board_that_hangs_in_mid_move_ends_the_run_with_a_message():
    """The 8085 stops dead (halted with interrupts off: a crashed servo
    board): the 8086 finds its tick count standing (the heartbeat, within
    a few of its ticks), opens the E-stop chain and says so, instead of
    hanging."""
    c = Cell()
    c.script(["ZERO-RETURN", "LSET A = 500, 300, 50, 0"])
    c.program("TOA", ["MOVE A", "SIGNAL 7"])
    c.s.type(b"RUN TOA\r")
    c.run_for(0.5)
    core = c.m.servo.core
    core.ie, core.masks, core.halted = False, 0x07, True
    t = c.script([], seconds=5)
    assert "? line 1: servo board not answering (its heartbeat stopped); amplifiers off" in t
    assert not c.m.main.ppi.output("B") & 0x40 and not c.m.main.estop.closed


def test_the_e_stop_chain_stops_the_arm_and_a_zero_return_recovers():
    """The chain opens in mid-move: IRQ4 on the main board (the brake line
    low at once), TRAP on the servo board (every amplifier off); the run
    ends naming the line, the console says E-stop, ZERO-RETURN is refused
    while the chain is open; once it closes, the servo board starts afresh,
    ZERO-RETURN homes, and the programs and locations are as they were."""
    c = Cell()
    c.script(["ZERO-RETURN", "LSET A = 500, 300, 50, 0", "LSET B = 300, 500, 50, 0"])
    c.program("TOB", ["MOVE A", "SIGNAL 1", "MOVE B"])
    before = c.script(["FDIR", "LDIR"])
    c.s.type(b"RUN TOB\r")
    while not c.m.main.ppi.output("B") & 1 and c.now < 60:
        c.run_for(0.01)                             # until MOVE A is done
    c.run_for(0.5)                                  # into MOVE B, the arm at speed
    tool0 = c.arm.tool()
    start = len(c.s.transcript)
    c.m.main.estop.set_closed(False)
    c.run_for(2.0)
    tool1 = c.arm.tool()
    c.run_for(1.0)
    tool2 = c.arm.tool()
    t = c.s.transcript[start:]
    assert "? line 3: E-stop: the chain is open; amplifiers off, brake on" in t, t
    assert all(not c.m.servo.io.amplifier(i)["enabled"] for i in range(4))
    assert not c.m.main.ppi.output("C") & B.PPI_C_BRAKE
    # The amplifiers' dynamic brakes stop the arm within a few mm of where
    # the chain opened, 0.5 s into MOVE B at 100 % (it coasted ~130 mm without).
    coast = math.hypot(tool1["x"] - tool0["x"], tool1["y"] - tool0["y"])
    print(f"E-stop: the tool stopped {coast:.2f} mm from where the chain opened")
    assert coast < 10, coast
    assert math.hypot(tool2["x"] - tool1["x"], tool2["y"] - tool1["y"]) < 0.5
    t = c.script(["ZERO-RETURN"])
    assert "? ZERO-RETURN: the E-stop chain is open" in t
    c.m.main.estop.set_closed(True)
    c.run_for(0.1)
    t = c.script(["ZERO-RETURN", "FDIR", "LDIR"], seconds=120)
    assert "ZERO-RETURN: all axes homed" in t
    after = t[t.index("FDIR"):].strip().rstrip(">").strip()
    assert after == before[before.index("FDIR"):].strip().rstrip(">").strip()
    assert "TOB" in after and "A " in after and "B " in after


def test_a_limit_switch_fault_is_told_as_such():
    """J1 parked at 118.5 deg and pushed on past its range: the limit switch
    (at 122) trips before the following error does, and the console says
    which."""
    c = Cell()
    c.script(["ZERO-RETURN", "LSET EDGE = -463.73, 708.51, 50, 128.5"])
    c.program("PARK", ["MOVE EDGE"])
    c.script(["RUN PARK"])
    assert abs(math.degrees(c.arm.q()[0]) - 118.5) < 0.05
    dof = c.arm._vadr[0]
    start = len(c.s.transcript)
    c.arm.data.qfrc_applied[dof] = 400.0
    c.run_for(1.0)
    c.arm.data.qfrc_applied[dof] = 0.0
    assert "! servo fault on J1: limit switch; amplifiers off" in c.s.transcript[start:]
    assert c.m.servo.dpram[B.DPRAM_LAYOUT["DP_FAULT"]] == 0x20 + 0 + 1   # kind 2, axis J1
