"""TEACH: the arm jogged from the teach pendant, poses RECORDed into a
program that then runs through them -- measured in MuJoCo, the way a
person at the cell would check it."""
import math

import pytest

from tests.firmware.cell import Cell

TEACH_READY = "to the monitor\n"          # the end of TEACH's greeting: keys count from here


@pytest.fixture(scope="module")
def cell():
    c = Cell()
    c.script(["ZERO-RETURN"], 60)
    return c


def teach(c, *lines, seconds=60):
    """TEACH with `lines` (pendant directives) and EXIT; the console's text."""
    return c.script(list(lines) + ["@pendant EXIT", "@expect TEACH: back to the monitor"], seconds)


def dist(a, b):
    return math.dist(a[:3], b[:3])


def test_here_with_the_elbow_straight_is_refused_not_stored(cell):
    out = cell.script(["HERE EDGE", "LDIR"])          # right after ZERO-RETURN: J2 at 0, 850 mm out
    assert "? HERE: the arm stands at the edge of its reach" in out and "EDGE " not in out.split("LDIR")[1]


def test_a_program_taught_with_the_pendant_alone_runs_through_its_poses(cell):
    c = cell
    taught = {}                                      # name -> the tool in MuJoCo when it was RECORDed

    def watch(bridge):
        text = c.s.transcript
        k = text.rfind("RECORD ")
        if k >= 0 and text.endswith("\n") and " added to " in text[k:]:
            name = text[k + 7:].split(":")[0]
            if name not in taught:
                t = bridge.arm.tool()
                taught[name] = (t["x"], t["y"], t["z"])
    c.m.bridge.observers.append(watch)
    out = teach(c, "TEACH PICK", f"@expect {TEACH_READY}", "@pendant SPEED",       # MED
                "@pendant 2", "@pendant + hold 3", "@pendant RECORD",             # elbow bent: PICKA
                "@pendant 1", "@pendant - hold 1.5", "@pendant 3", "@pendant + hold 1",
                "@pendant RECORD",                                                  # turned, lower: PICKB
                "@pendant MODE", "@pendant 1", "@pendant - hold 2", "@pendant RECORD")   # straight in -x: PICKC
    c.m.bridge.observers.remove(watch)
    assert "RECORD PICKA: MOVE PICKA added to PICK" in out
    assert "RECORD PICKB: MOVE PICKB added to PICK" in out
    assert "RECORD PICKC: MOVES PICKC added to PICK" in out and "PICK saved: 3 lines" in out
    assert sorted(taught) == ["PICKA", "PICKB", "PICKC"]
    a, b, cc = (taught[n] for n in ("PICKA", "PICKB", "PICKC"))
    assert dist(a, b) > 50 and dist(b, cc) > 20 and abs(a[2] - b[2]) > 10    # three different poses
    listing = c.script(["EDIT PICK", "L", "Q"])
    assert "1  MOVE PICKA" in listing and "2  MOVE PICKB" in listing and "3  MOVES PICKC" in listing

    c.record(every=4)
    out = c.script(["RUN PICK"], 60)
    assert "RUN PICK: done" in out
    path = [s.tool for s in c.samples]
    c.samples = None
    for name, pose in taught.items():
        nearest = min(dist(p, pose) for p in path)
        print(f"\n{name}: taught at {tuple(round(v, 2) for v in pose)}, RUN passes within {nearest:.3f} mm")
        assert nearest < 0.5, name


def test_world_jog_along_x_keeps_the_tool_on_a_straight_line(cell):
    c = cell
    c.script(["LSET JW = 450, 350, 100, 0", "EDIT JW", "MOVE JW", "E", "RUN JW"], 30)   # well inside the reach
    c.run_for(0.5)
    c.record(every=8)
    teach(c, "TEACH", f"@expect {TEACH_READY}", "@pendant MODE", "@pendant 1",
          "@pendant SPEED", "@pendant + hold 3")
    path = [s.tool for s in c.samples]
    c.samples = None
    x0, y0, z0 = path[0][:3]
    moved = max(p[0] for p in path) - x0
    off = max(math.hypot(p[1] - y0, p[2] - z0) for p in path)
    print(f"\nworld jog +x: {moved:.1f} mm along x, at most {off:.3f} mm off the line")
    assert moved > 60                                 # 3 s at MED (25 mm/s)
    assert off < 0.5


def test_a_jog_into_a_soft_limit_stops_at_it_and_says_so(cell):
    c = cell
    z0 = 1000 * c.arm.q()[2]
    limit = round(z0) + 40
    c.script([f"ULIMIT 3, {limit}"])
    out = teach(c, "TEACH", f"@expect {TEACH_READY}", "@pendant 3",
                "@pendant SPEED", "@pendant SPEED", "@pendant + hold 3")
    z = 1000 * c.arm.q()[2]
    print(f"\nZ jogged down at HIGH (75 mm/s) from {z0:.2f} mm into its upper soft limit "
          f"({limit} mm): stood at {z:.2f} mm")
    assert "TEACH: Z at its upper soft limit; the jog stopped" in out
    assert limit - 1.0 < z <= limit + 0.05
    assert c.m.pendant.rows[1].startswith("MONITOR")   # (EXIT: the display back to the monitor's)
    # Limits moved under the arm: it is outside, and may be jogged back in, not further out.
    c.script([f"ULIMIT 3, {limit - 20}"])
    out = teach(c, "TEACH", f"@expect {TEACH_READY}", "@pendant 3", "@pendant + hold 0.5",
                "@pendant - hold 1")
    z2 = 1000 * c.arm.q()[2]
    assert out.count("Z at its upper soft limit") == 1 and z2 < z - 5
    c.script(["ULIMIT 3, 200"])


def test_delete_takes_the_last_record_back(cell):
    c = cell
    out = teach(c, "TEACH DEL", f"@expect {TEACH_READY}", "@pendant 1",
                "@pendant + hold 0.5", "@pendant RECORD", "@pendant + hold 0.5", "@pendant RECORD",
                "@pendant DELETE")
    assert "RECORD DELA" in out and "RECORD DELB" in out
    assert "DELETE DELB: the location and its line taken back" in out and "DEL saved: 1 line," in out
    ldir = c.script(["LDIR"])
    assert "DELA" in ldir and "DELB" not in ldir


def test_an_e_stop_mid_jog_ends_teach_mode_and_keeps_what_was_taught(cell):
    c = cell
    out = c.script(["TEACH ES", f"@expect {TEACH_READY}", "@pendant SPEED", "@pendant 1",
                    "@pendant + hold 0.5", "@pendant RECORD", "@expect RECORD ESA", "@pendant - hold 3",
                    "@wait 0.5", "@estop on", "@expect back to the monitor", "@estop off"], 30)
    assert "! E-stop: the chain is open; amplifiers off, brake on" in out
    assert "ES saved: 1 line," in out
    assert c.m.pendant.rows[1].startswith("E-STOP")
    out = c.script(["ZERO-RETURN", "FDIR", "LDIR"], 60)
    assert "all axes homed" in out and "ES " in out and "ESA" in out


def test_teach_refuses_without_homing_and_a_bad_name():
    c = Cell()
    out = c.script(["TEACH", "TEACH AB1", "TEACH ABCDEF"], 10)
    assert "? TEACH: the arm is not homed (ZERO-RETURN first)" in out
    assert out.count("? TEACH [prog]: at most one program name") == 2
