"""scara86 servo-timing: the figures, the golden baselines, and a regression caught."""
import json
import subprocess
import sys

import pytest

from scara86.emulator import board as B
from scara86.emulator.machine import ANSWER_QUANTUM, QUANTUM
from tests.conftest import ROOT
from scara86.tools import servotiming as ST

BASELINES = ROOT / "tests" / "baselines"
SERVO_DIR = ROOT / "firmware" / "servo"


def timing(*args):
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "servo-timing", *map(str, args)],
                       capture_output=True, text=True, cwd=ROOT)
    return r


def baseline_run(name):
    """The arguments that reproduce a committed baseline's run."""
    doc = json.loads((BASELINES / f"{name}.json").read_text())
    run = doc["run"]
    args = ["--seconds", run["seconds"]]
    if run["script"]:
        args += ["--script", ROOT / run["script"]]
    return args


@pytest.fixture(scope="module")
def motion():
    """The demo's motion (homing, then the first picks: all four axes), checked
    against its golden baseline, as JSON."""
    r = timing(*baseline_run("motion"), "--baseline", BASELINES / "motion.json", "--json")
    return r


def test_the_committed_roms_hold_the_motion_baseline(motion):
    assert motion.returncode == 0, motion.stdout[-2000:] + motion.stderr
    out = json.loads(motion.stdout)
    assert out["regressions"] == []
    f = out["figures"]
    # Every servo tick measured, 2 ms apart on average, inside its period.
    assert f["servo.duration"]["count"] >= 12000
    assert f["servo.period"]["mean"] == pytest.approx(B.SERVO_TICK_COUNT, abs=0.05)
    assert f["servo.duration"]["max"] < B.SERVO_TICK_COUNT
    assert f["main.period"]["mean"] == pytest.approx(50_000, abs=1)        # 10 ms of 5 MHz clocks
    # The two figures docs/dpram.md states: a doorbell is seen by the 8085
    # within one instruction of the OUT (18 T-states, a CALL, at most), and the
    # IRQ3 that answers it reaches the 8086 within one of the short quanta an
    # answer is awaited in (20 us = 100 clocks) -- the PING's, halted: at
    # once; the self-test's (90 ms on, past the short quanta, the 8086
    # polling a count its IRQ3 handler keeps) at the 1 ms quantum's end.
    assert f["doorbell.seen"]["count"] >= 1 and f["doorbell.seen"]["max"] <= 18
    assert f["irq3.seen"]["count"] == 2 and f["irq3.seen"]["min"] <= ANSWER_QUANTUM // B.CPU8086.ticks
    assert f["irq3.seen"]["max"] <= QUANTUM // B.CPU8086.ticks


def test_the_same_run_twice_gives_identical_figures(motion):
    again = timing(*baseline_run("motion"), "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["figures"] == json.loads(motion.stdout)["figures"]


def test_the_committed_roms_hold_the_idle_baseline():
    r = timing(*baseline_run("idle"), "--baseline", BASELINES / "idle.json")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr
    assert "all 52 figures within" in r.stdout


@pytest.fixture(scope="module")
def slow_servo_rom(tmp_path_factory):
    """The servo ROM with 200 T-states more in its tick handler: 50 NOPs
    where TICK returns (tools/servo_variants.py)."""
    from scara86.tools.servo_variants import slowed
    return slowed(str(tmp_path_factory.mktemp("slow") / "slow.rom"), 50)


def test_a_slower_servo_handler_fails_the_baseline_naming_the_figure_and_excess(slow_servo_rom):
    r = timing(*baseline_run("idle"), "--servo-rom", slow_servo_rom, "--baseline", BASELINES / "idle.json")
    assert r.returncode == 1, r.stdout + r.stderr
    regressed = {line.split()[1].rstrip(":"): line for line in r.stdout.splitlines() if line.startswith("REGRESSED")}
    for k in ("min", "mean", "p99", "max"):
        assert f"servo.duration.{k}" in regressed, r.stdout
        assert ": +200 (tolerance" in regressed[f"servo.duration.{k}"], regressed[f"servo.duration.{k}"]
    assert not any(name.startswith("servo.latency") for name in regressed)
    # As JSON, for CI.
    r = timing(*baseline_run("idle"), "--servo-rom", slow_servo_rom, "--baseline", BASELINES / "idle.json", "--json")
    assert r.returncode == 1
    excess = {x["figure"]: x["excess"] for x in json.loads(r.stdout)["regressions"]}
    assert excess["servo.duration.max"] == 200


def test_bad_input_exits_2_with_what_and_where(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    r = timing("--seconds", 0.1, "--baseline", bad)
    assert r.returncode == 2 and "bad.json: not JSON (line 1" in r.stderr, r.stderr
    bad.write_text(json.dumps({"format": ST.BASELINE_FORMAT, "figures": {"servo.duration.max": {"value": "x"}}}))
    r = timing("--seconds", 0.1, "--baseline", bad)
    assert r.returncode == 2 and "'servo.duration.max' needs a numeric value" in r.stderr, r.stderr
    r = timing("--seconds", 0.1, "--baseline", tmp_path / "missing.json")
    assert r.returncode == 2 and "cannot read baseline" in r.stderr
    r = timing("--seconds", 0.1, "--script", tmp_path / "nope.txt")
    assert r.returncode == 2 and "cannot read script" in r.stderr
    (tmp_path / "bad.txt").write_text("ZERO-RETURN\n@wait soon\n")
    r = timing("--seconds", 0.1, "--script", tmp_path / "bad.txt")
    assert r.returncode == 2 and "bad.txt:2: 'soon' is not a number of seconds" in r.stderr, r.stderr
    r = timing("--seconds", "nan")
    assert r.returncode == 2 and "give a finite number of emulated seconds above 0" in r.stderr
    r = timing("--seconds", 0.1, "--servo-rom", "none")
    assert r.returncode == 2 and "needs the servo board" in r.stderr


def test_update_keeps_an_engineers_tolerances_and_plot_draws(tmp_path):
    b = tmp_path / "b.json"
    r = timing("--seconds", 0.5, "--baseline", b, "--update-baseline", "--plot", tmp_path / "t.png")
    assert r.returncode == 0, r.stderr
    doc = json.loads(b.read_text())
    doc["figures"]["servo.duration.max"]["tol"] = 123
    b.write_text(json.dumps(doc))
    r = timing("--seconds", 0.5, "--baseline", b, "--update-baseline")
    assert r.returncode == 0, r.stderr
    assert json.loads(b.read_text())["figures"]["servo.duration.max"]["tol"] == 123
    png = (tmp_path / "t.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_check_names_what_regressed_and_either_way_figures():
    figs = {name: {"count": 10, "min": 5, "mean": 6, "p99": 7, "max": 8} for name in ST.METRICS}
    figs.update({"ring.stands": {"count": 0}, "ring.underruns": {"count": 0}})
    base = ST.make_baseline(figs, {})
    assert ST.check(figs, base) == []
    figs["servo.period"]["mean"] = 4                  # faster is a regression too for a period
    figs["servo.duration"]["max"] = 5                 # shorter is fine for a duration
    bad = ST.check(figs, base)
    assert [b[0] for b in bad] == ["servo.period.mean"] and bad[0][4] == -2
