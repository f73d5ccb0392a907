"""From the CLI alone: scripts that turn inputs on, open the E-stop chain,
wait and expect, and the I/O, variables and locations in --json."""
import json
import math

import pytest

from tests.tools.test_cli import scara86


def run(tmp_path, lines, *extra):
    s = tmp_path / "s.txt"
    s.write_text("\n".join(lines) + "\n")
    return scara86("boot", "--script", str(s), "--nvram", "none", "--json", *extra)


HOME = ["ZERO-RETURN", "LSET A = 500, 300, 50, 0", "LSET B = 300, 500, 50, 0"]


def test_xmove_stops_when_its_input_comes_on_at_a_scripted_time(tmp_path):
    prog = ["EDIT XM", "MOVE A", "SIGNAL 1", "XMOVE B, 3", "SIGNAL 2", "E"]
    free = run(tmp_path, HOME + prog + ["RUN XM"], "--seconds", "80")
    assert free.returncode == 0, free.stderr
    out = json.loads(free.stdout)
    t1 = next(h["t"] for h in out["io"]["history"] if h["outputs"] == [1])        # MOVE A done
    t2 = next(h["t"] for h in out["io"]["history"] if h["outputs"] == [1, 2])     # XMOVE done
    x, y = out["robot"]["tool_mm"][:2]
    assert math.hypot(x - 300, y - 500) < 1.0                                      # it went all the way
    # Now input 3 comes on half way into the XMOVE's time.
    at = t1 + (t2 - t1) / 2
    stopped = run(tmp_path, HOME + prog + ["RUN XM", f"@input 3 on at {at:.3f}"], "--seconds", "80")
    assert stopped.returncode == 0, stopped.stderr
    out = json.loads(stopped.stdout)
    x, y = out["robot"]["tool_mm"][:2]
    assert math.hypot(x - 300, y - 500) > 50 and math.hypot(x - 500, y - 300) > 20   # stopped on the way
    assert out["io"]["inputs"] == [3]
    t2s = next(h["t"] for h in out["io"]["history"] if h["outputs"] == [1, 2])
    assert at < t2s < t2                                                           # and went on with the program


def test_ifsig_waits_for_a_scripted_input_and_signal_changes_are_timed(tmp_path):
    prog = ["EDIT W", "10 IFSIG 1 THEN 20", "GOTO 10", "20 SIGNAL 4", "DELAY 25", "SIGNAL -4", "E"]
    r = run(tmp_path, prog + ["RUN W", "@input 1 on at 3.0"], "--seconds", "20")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    on = next(h for h in out["io"]["history"] if h["outputs"] == [4])
    off = next(h for h in out["io"]["history"] if h["t"] > on["t"] and h["outputs"] == [])
    assert 3.0 <= on["t"] < 3.05                                # only after the input came on
    assert off["t"] - on["t"] == pytest.approx(0.25, abs=0.02)  # DELAY 25
    assert "RUN W: done" in out["console"]


def test_wait_and_expect(tmp_path):
    r = run(tmp_path, ["@wait 2.5", "HELLO", "@expect unknown command: HELLO"])
    out = json.loads(r.stdout)
    assert r.returncode == 0 and out["emulated_s"] >= 2.5
    r = run(tmp_path, ["HELLO", "@expect RUN X: done"], "--seconds", "3")
    assert r.returncode == 1
    assert "s.txt:2: @expect 'RUN X: done': not shown by the console" in r.stderr
    assert json.loads(r.stdout)["unmet"] == "@expect RUN X: done (line 2)"


def test_a_malformed_directive_is_refused_before_the_run(tmp_path):
    r = run(tmp_path, ["ZERO-RETURN", "@input 12 on"])
    assert r.returncode == 2 and "s.txt:2: @input N on|off [at T]: N is an external input, 1..8" in r.stderr
    assert not r.stdout


def test_estop_in_mid_move_from_the_script_and_the_recovery(tmp_path):
    prog = ["EDIT TOA", "MOVE A", "MOVE B", "E"]
    r = run(tmp_path, HOME + prog + ["FDIR", "LDIR", "RUN TOA", "@wait 0.5", "@estop on", "@expect E-stop",
                                     "ZERO-RETURN", "@expect ZERO-RETURN: the E-stop", "@estop off", "@wait 0.2",
                                     "ZERO-RETURN", "@expect all axes homed", "FDIR", "LDIR", "RUN TOA"],
            "--seconds", "120")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    c = out["console"]
    before, after = (part.split("> RUN TOA")[0] for part in c.split("> FDIR")[1:3])
    assert before == after and "TOA" in before and "A " in before      # programs and locations intact
    assert "? line 1: E-stop: the chain is open; amplifiers off, brake on" in c, c[-600:]
    assert "? ZERO-RETURN: the E-stop chain is open" in c
    assert c.count("ZERO-RETURN: all axes homed") == 2 and c.rstrip().endswith("RUN TOA: done, 1 time\n>")
    assert out["io"]["estop"] == "closed"


def test_json_has_the_variables_and_locations(tmp_path):
    prog = ["EDIT V", "SETI K = 7", "SETI N = K * 3", "SET P = A", "E"]
    r = run(tmp_path, ["LSET A = 500, 300, 50, 12.5"] + prog + ["RUN V"], "--seconds", "30")
    out = json.loads(r.stdout)
    assert {"name": "K", "value": 7} in out["variables"] and {"name": "N", "value": 21} in out["variables"]
    locs = {e["name"]: e["pose_mm"] for e in out["locations"]}
    assert locs["A"] == [500.0, 300.0, 50.0, 12.5]
    assert locs["P"] == locs["A"]


def test_ifsig_waits_for_the_part_sensor_and_the_block_is_picked_after_it_arrives(tmp_path):
    prog = ["LSET NEST = 600, -300, 100, 0", "EDIT PK", "OPENI", "MOVE NEST",
            "10 IFSIG 8 THEN 20", "GOTO 10",                       # input 8: the infeed's part sensor
            "20 SIGNAL 1", "DOWN 400", "CLOSEI", "DELAY 30", "UP 400", "E"]
    r = run(tmp_path, HOME[:1] + prog + ["RUN PK", "@wait 3", "@part"], "--seconds", "40")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    infeed = out["robot"]["infeed"]
    [arrived] = infeed["arrivals_s"]
    went = next(h["t"] for h in out["io"]["history"] if h["outputs"] == [1])
    assert 0 < went - arrived < 0.2                              # it waited for the block, then went on
    x, y, z = infeed["blocks_mm"][0]
    assert z > 30 and math.hypot(x - 600, y + 300) < 3           # lifted out of the nest, in the gripper
    assert infeed["part_sensor"] == "off" and out["robot"]["gripper"] == "closed"
    assert "RUN PK: done" in out["console"]


def test_part_needs_the_simulated_arm_and_a_block_left(tmp_path):
    r = run(tmp_path, ["@part", "@part", "@part", "@part", "@part"], "--seconds", "2")
    assert r.returncode == 1
    assert "s.txt:5: @part: upstream has no block left to deliver (it had 4)" in r.stderr
