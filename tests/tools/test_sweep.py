"""`scara86 sweep`: a matrix's cells run on a process pool, checked against
their baselines, written as results.jsonl and JUnit XML; the same cell
gives the same result; --resume runs only what is missing."""
import json
import subprocess
import sys
import xml.etree.ElementTree as ET

from tests.conftest import ROOT


MATRIX = """\
[sweep]
seconds = 1.5
baselines = "base"

[axes]
gains = { default = [], soft = [[1, 20, 2, 40]] }
"""


def sweep(cwd, *args):
    return subprocess.run([sys.executable, "-m", "scara86.tools.cli", "sweep", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def rows(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_sweep_checks_each_cell_against_its_baseline_and_says_which_figure_regressed(tmp_path):
    (tmp_path / "m.toml").write_text(MATRIX)
    r = sweep(tmp_path, "m.toml", "-j", "2", "--update-baselines")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "base").iterdir()) == ["gains=default.json", "gains=soft.json"]
    first = rows(tmp_path / "m.out" / "results.jsonl")
    r = sweep(tmp_path, "m.toml", "-j", "2")
    assert r.returncode == 0, r.stderr
    again = rows(tmp_path / "m.out" / "results.jsonl")
    assert [x["cell"] for x in again] == ["gains=default", "gains=soft"]
    assert all(x["status"] == "pass" for x in again)
    for a, b in zip(first, again):                     # the same cell, the same run
        assert a["signature"] == b["signature"] and a["figures"] == b["figures"] and a["outcome"] == b["outcome"]
    # (the gains are typed in and change the run)
    assert again[0]["signature"]["timing_hash"] != again[1]["signature"]["timing_hash"]
    # One baseline made stricter than its cell: that cell fails, naming the figure.
    base = tmp_path / "base" / "gains=soft.json"
    doc = json.loads(base.read_text())
    doc["figures"]["main.latency.max"]["value"] -= 40
    base.write_text(json.dumps(doc))
    r = sweep(tmp_path, "m.toml", "--resume")
    assert r.returncode == 1 and "0 to run" in r.stderr and "gains=soft: regressed: main.latency.max" in r.stderr
    suite = ET.parse(tmp_path / "m.out" / "junit.xml").getroot()
    assert suite.get("tests") == "2" and suite.get("failures") == "1"
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    assert cases["gains=default"].find("failure") is None
    msg = cases["gains=soft"].find("failure").get("message")
    assert msg.startswith("main.latency.max: ") and "against the baseline's" in msg
    assert rows(tmp_path / "m.out" / "results.jsonl")[0]["signature"] == again[0]["signature"]


def test_a_bad_matrix_or_option_is_exit_2_in_one_line(tmp_path):
    (tmp_path / "m.toml").write_text(MATRIX.replace("gains = {", "stiffness = { x = 1 }\ngains = {"))
    r = sweep(tmp_path, "m.toml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "m.toml:6: [axes] stiffness: unknown axis" in r.stderr
    (tmp_path / "m.toml").write_text(MATRIX)
    r = sweep(tmp_path, "m.toml", "--only", "nothing-like-this")
    assert r.returncode == 2 and "matches no cell" in r.stderr
    assert not (tmp_path / "m.out" / "results.jsonl").exists()


def test_the_example_matrix_fails_the_slow_servo_image_and_passes_the_committed_one(tmp_path):
    example = ROOT / "examples" / "sweep"
    r = sweep(example, "servo_gains.toml", "--only", "payload=none", "--out", str(tmp_path / "out"))
    assert r.returncode == 1, r.stderr
    suite = ET.parse(tmp_path / "out" / "junit.xml").getroot()
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    assert len(cases) == 6 and suite.get("failures") == "3"
    page = (tmp_path / "out" / "report.html").read_text()
    assert page.count("<img ") == 2 * 8 and "http" not in page        # (gains and servo_rom x 8 figures; offline)
    assert page.count("class='regressed'") == 3 and page.count("class='pass'") == 3
    for name, case in cases.items():
        failures = [f.get("message") for f in case.iter("failure")]
        if "servo_rom=slow" in name:
            assert any(m.startswith("servo.duration.max: ") for m in failures), (name, failures)
        else:
            assert failures == [], (name, failures)


def test_the_example_s_slow_servo_image_is_its_source_with_the_nops(tmp_path):
    from scara86.tools.servo_variants import slowed
    built = slowed(str(tmp_path / "slow.rom"), 50)
    assert open(built, "rb").read() == (ROOT / "examples" / "sweep" / "slow_servo.rom").read_bytes()


def test_an_interrupted_sweep_keeps_what_finished_and_resume_runs_only_the_rest(tmp_path):
    import signal
    import time
    text = MATRIX.replace('soft = [[1, 20, 2, 40]] }', 'soft = [[1, 20, 2, 40]], stiff = [[1, 44, 6, 110]] }')
    (tmp_path / "m.toml").write_text(text.replace('baselines = "base"\n', "").replace("seconds = 1.5", "seconds = 6.0"))
    whole = sweep(tmp_path, "m.toml", "-j", "1", "--out", "whole")
    assert whole.returncode == 0, whole.stderr
    p = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "sweep", "m.toml", "-j", "1", "--out", "cut"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    while "[1/3]" not in seen:                      # (the first cell done, the second under way)
        line = p.stderr.readline()
        assert line, seen
        seen += line
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130 and "interrupted: 1 of 3 cells kept" in err and "--resume" in err, err
    assert len(rows(tmp_path / "cut" / "results.jsonl")) == 1
    r = sweep(tmp_path, "m.toml", "-j", "1", "--out", "cut", "--resume")
    assert r.returncode == 0 and "3 cells, 2 to run" in r.stderr, r.stderr

    def same(path):
        return [{k: v for k, v in x.items() if k != "wall_s"} for x in rows(path)]
    assert same(tmp_path / "cut" / "results.jsonl") == same(tmp_path / "whole" / "results.jsonl")


def test_the_same_cells_through_a_local_ray_instance_give_the_local_engine_s_results(tmp_path):
    example = ROOT / "examples" / "sweep"
    only = "gains=default,payload=none"
    local = sweep(example, "servo_gains.toml", "--only", only, "--out", str(tmp_path / "local"))
    ray = sweep(example, "servo_gains.toml", "--only", only, "--out", str(tmp_path / "ray"), "--ray", "auto")
    assert local.returncode == ray.returncode == 1, ray.stderr[-2000:]     # (the slow image's cell fails)
    assert "on Ray (auto)" in ray.stderr

    def same(path):
        return [{k: v for k, v in x.items() if k != "wall_s"} for x in rows(path)]
    got = same(tmp_path / "ray" / "results.jsonl")
    assert len(got) == 2 and got == same(tmp_path / "local" / "results.jsonl")


def test_hostile_stores_and_folders_are_said_and_lose_nothing(tmp_path):
    (tmp_path / "m.toml").write_text(MATRIX)
    r = sweep(tmp_path, "m.toml", "--update-baselines")
    assert r.returncode == 0, r.stderr
    # a stored result cut short: said, and its cell runs again
    stored = sorted((tmp_path / "m.out" / "cells").iterdir())
    assert len(stored) == 2
    stored[0].write_text('{"figures": [')
    r = sweep(tmp_path, "m.toml", "--resume")
    assert r.returncode == 0 and "cannot be read" in r.stderr and "2 cells, 1 to run" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    # --out a file: exit 2, one line
    (tmp_path / "afile").write_text("x")
    r = sweep(tmp_path, "m.toml", "--out", "afile")
    assert r.returncode == 2 and "cannot make" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    # a baseline that is not one: said before anything runs
    (tmp_path / "base" / "gains=soft.json").write_text("nope")
    r = sweep(tmp_path, "m.toml", "--out", "other")
    assert r.returncode == 2 and "gains=soft.json: not JSON" in r.stderr and not (tmp_path / "other").exists()


FAULTS = """\
[sweep]
seconds = 2.5

[axes]
fault = { hung = "servo-hung 8085", amp = "amp-fault J1" }
fault_at = { t = 1.5 }
"""


def test_a_fault_axis_gives_the_fault_table_found_or_not(tmp_path):
    """A hung servo board is found by its heartbeat within a few ticks; an
    amplifier that trips while no axis is under control (the arm not homed)
    is nobody's to see: the table says NO rather than nothing."""
    (tmp_path / "f.toml").write_text(FAULTS)
    r = sweep(tmp_path, "f.toml", "-j", "2")
    assert r.returncode == 0, r.stderr
    by = {x["cell"]: x["outcome"]["fault"] for x in rows(tmp_path / "f.out" / "results.jsonl")}
    hung, amp = by["fault=hung,fault_at=t"], by["fault=amp,fault_at=t"]
    assert hung["detected"] and 10 <= hung["detect_ms"] <= 40 and hung["amps_off_ms"] >= hung["detect_ms"]
    assert hung["injected_s"] == 1.5 and "servo board not answering" in hung["message"]
    assert hung["logged"] == ["servo board not answering (its heartbeat stopped)"]
    assert not amp["detected"] and amp["detect_ms"] is None and amp["logged"] == []
    table = (tmp_path / "f.out" / "faults.md").read_text()
    assert "| `servo-hung 8085` | 1.5 | yes |" in table and "| `amp-fault J1` | 1.5 | NO |" in table
    assert "1 of 2 faults found" in table and "servo-hung 8085" in r.stdout
