"""Nothing lost at the host: a killed emulator keeps every save made
before it was killed, a second emulator on the same CMOS file is refused,
and an NVRAM path that cannot be written is refused at start."""
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT
from tests.tools.test_cli import scara86


def start(tmp_path, lines, nvram):
    s = tmp_path / "s.txt"
    s.write_text("\n".join(lines) + "\n")
    return subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--script", str(s), "--nvram",
                             str(nvram),
                             "--no-arm", "--seconds", "300"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def wait_for(path, data: bytes, seconds=60):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if path.exists() and data in path.read_bytes():
            return
        time.sleep(0.1)
    raise AssertionError(f"{data!r} never reached {path}")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_while_the_console_waits_after_e_keeps_the_program(tmp_path, sig):
    nv = tmp_path / "cmos.nvram"
    p = start(tmp_path, ["EDIT KEEPS", "SIGNAL 1", "E", "@wait 200"], nv)
    try:
        wait_for(nv, b"KEEPS")                       # written at the prompt after E, not at exit
        p.send_signal(sig)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 128 + sig
    assert f"stopped by {sig.name}" in err and "Traceback" not in err
    r = scara86("boot", "--script", str(write(tmp_path, ["FDIR"])), "--nvram", str(nv), "--no-arm")
    assert r.returncode == 0 and "KEEPS" in r.stdout, r.stdout


def write(tmp_path, lines):
    s = tmp_path / "again.txt"
    s.write_text("\n".join(lines) + "\n")
    return s


def test_a_second_emulator_on_the_same_store_is_refused(tmp_path):
    nv = tmp_path / "cmos.nvram"
    p = start(tmp_path, ["@wait 200"], nv)
    try:
        wait_for(tmp_path / "cmos.nvram.lock", b"\n")
        r = scara86("boot", "--script", str(write(tmp_path, ["FDIR"])), "--nvram", str(nv), "--no-arm")
        assert r.returncode == 2 and f"is in use by another scara86 (pid {p.pid}: " in r.stderr, r.stderr
        assert "tools.cli boot" in r.stderr and "--nvram none" in r.stderr       # (which one, and what to do)
    finally:
        p.kill()
        p.communicate()


@pytest.mark.parametrize("where, says", [("missing/x.nvram", "does not exist"), (".", "is a directory")])
def test_an_nvram_path_that_cannot_be_written_is_refused_at_start(tmp_path, where, says):
    r = scara86("boot", "--script", str(write(tmp_path, ["FDIR"])), "--nvram", str(tmp_path / where), "--no-arm")
    assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
