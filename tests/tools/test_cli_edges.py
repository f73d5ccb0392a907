"""Odd inputs and stops at odd moments: each a line that says what, never
a traceback (issue 27 item 9)."""
import json
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT
from tests.tools.test_cli import scara86


def test_a_time_past_the_clock_s_range_in_a_script_is_one_line(tmp_path):
    s = tmp_path / "s.txt"
    s.write_text("@input 1 on at 1e300\n")
    r = scara86("boot", "--script", str(s), "--nvram", "none", "--no-arm")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "s.txt:1" in r.stderr and "at most 1e+08" in r.stderr, r.stderr


def test_a_run_that_reaches_seconds_before_its_script_ends_says_why_in_both(tmp_path):
    s = tmp_path / "s.txt"
    s.write_text("EDIT P\n10 DELAY 500\nE\nRUN P\n")
    r = scara86("boot", "--script", str(s), "--nvram", "none", "--no-arm", "--seconds", "1.5", "--json")
    assert r.returncode == 1
    rep = json.loads(r.stdout)
    assert "--seconds" in rep["stopped"] and "before the script finished" in rep["stopped"]
    assert "before the script finished" in r.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
# (starting up at two moments -- the later one mostly inside MuJoCo's import,
# where the stop once came out as an ImportError's traceback; with --debug:
# at its prompt)
@pytest.mark.parametrize("mode,wait", [([], 0.2), ([], 0.6), (["--debug"], 6.0)])
def test_a_stop_signal_while_starting_up_or_debugging_is_one_line_and_its_status(tmp_path, sig, mode, wait):
    s = tmp_path / "s.txt"
    s.write_text("FDIR\n")
    p = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--script", str(s), "--nvram", "none",
                          *mode], cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    time.sleep(wait)
    p.send_signal(sig)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 128 + sig, (p.returncode, err)
    assert "Traceback" not in err and f"stopped by {signal.Signals(sig).name}" in err, err
