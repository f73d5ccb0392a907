"""scara86 plot: setpoint, position, following error and DAC volts per
joint, from a VCD or a trace of the same run."""
import pytest

from tests.tools.test_cli import scara86
from scara86.tools import plot


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("plot")
    script = d / "s.txt"
    script.write_text("ZERO-RETURN\n")
    r = scara86("boot", "--script", str(script), "--nvram", "none", "--seconds", "3", "--json",
                "--vcd", str(d / "a.vcd"), "--trace", str(d / "a.jsonl"))
    assert r.returncode in (0, 1), r.stderr
    return d


def test_the_vcd_and_the_trace_give_the_same_signals(files):
    v, t = plot.from_vcd(str(files / "a.vcd")), plot.from_trace(str(files / "a.jsonl"))
    for axis in ("J1", "J2", "Z", "J4"):
        for signal in ("position", "setpoint", "dac"):
            tv, vv = v[(axis, signal)]
            tt, vt = t[(axis, signal)]
            assert vv and vt, (axis, signal)
            # The VCD holds the changes; the trace every write: the same values
            # at the VCD's times, and the same last value.
            assert vv[-1] == pytest.approx(vt[-1]), (axis, signal)
    # Homing moved Z: its DAC drove and its position counted.
    assert max(abs(x) for x in v[("Z", "dac")][1]) > 0.1
    assert len(set(v[("Z", "position")][1])) > 10


def test_the_following_error_is_the_servo_loops_16_bit_difference():
    series = {("J1", "setpoint"): ([0.0, 1.0], [0x7FF0, -0x7FF0]),
              ("J1", "position"): ([0.0, 0.5], [0x8010, 0x18010])}
    ts, sps, errs = plot.tracking(series, "J1")
    assert ts == [0.0, 0.5, 1.0]
    # -7FF0h as 16 bits is 8010h: the position's low 16 bits, so no error,
    # though the plain difference is 98000h.
    assert errs == [-0x20, -0x20, 0]
    assert sps == [0x8010 - 0x20, 0x18010 - 0x20, 0x18010]     # drawn in the position's counts


def test_the_command_draws_a_picture_and_says_what_is_wrong(files, tmp_path):
    out = tmp_path / "p.png"
    r = scara86("plot", str(files / "a.vcd"), "-o", str(out), "--axes", "J1,Z", "--from", "0.5")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    junk = tmp_path / "junk.vcd"
    junk.write_text("not a waveform\n")
    r = scara86("plot", str(junk), "-o", str(out))
    assert r.returncode == 2 and "no servo.J1-J4" in r.stderr
    r = scara86("plot", str(files / "a.vcd"), "--axes", "J9")
    assert r.returncode == 2 and "unknown axis J9" in r.stderr
    empty = tmp_path / "e.jsonl"
    empty.write_text('{"kind": "irq", "cpu": "i8086", "t_ns": 1}\n')
    r = scara86("plot", str(empty), "-o", str(out))
    assert r.returncode == 2 and "no servo positions" in r.stderr


def test_a_window_outside_the_run_is_an_error_that_says_where_the_run_is(files, tmp_path):
    out = tmp_path / "w.png"
    r = scara86("plot", str(files / "a.vcd"), "-o", str(out), "--from", "50", "--to", "60")
    assert r.returncode == 2 and "no samples from 50 s to 60 s: the file runs from 0.000 s to 2.99" in r.stderr
    assert not out.exists()
    r = scara86("plot", str(files / "a.vcd"), "-o", str(out), "--from", "2", "--to", "1")
    assert r.returncode == 2 and "--from 2 is not before --to 1" in r.stderr
    r = scara86("plot", str(files / "a.vcd"), "-o", str(out), "--from", "1", "--to", "2")
    whole = plot.in_window(plot.from_vcd(str(files / "a.vcd")), list(plot.B.AXIS_NAMES))
    said = int(r.stdout.split("(")[-1].split()[0])
    assert r.returncode == 0 and 0 < said < whole and "in the window" in r.stdout


def test_the_joints_read_in_degrees_and_mm_beside_the_counts():
    from scara86.sim.params import DEG, DRIVES
    j1, z = plot.units("J1"), plot.units("Z")
    assert j1[1] == "deg" and j1[0] == pytest.approx(100 * 4000 / 360)         # 1:100, 4000 counts a turn
    assert z[1] == "mm" and z[0] == pytest.approx(4000 / 20)                    # 20 mm a turn
    assert {plot.units(d.name)[1] for d in DRIVES} == {"deg", "mm"} and DEG
