"""--save-state / --load-state as a user runs them: a run resumed from a
snapshot is the run that never stopped (report and I/O trace byte for
byte), with its script, its pending world events and the arm in motion;
a new script may take over from a saved state; bad files and options are
refused with what is wrong, before anything runs."""
import json

from scara86.emulator.romimage import checksum_fix
from tests.conftest import MAIN_ROM
from tests.tools.test_cli import scara86

SAVE_AT = 5.0
END = 9.0
# Homing across the snapshot (the arm moving, the servo loop mid-move), a
# timed input pending in the clock's queue when it is taken, and lines of
# the script still to type.
SCRIPT = ["ZERO-RETURN", "@input 3 on at 7.5", "@pendant SPEED", "LSET A = 400, 100, 50, 0", "MOVE A", "DELAY 1"]


def test_a_resumed_run_is_the_run_that_never_stopped(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("\n".join(SCRIPT) + "\n")
    state, t1, t2 = tmp_path / "run.state", tmp_path / "t1.jsonl", tmp_path / "t2.jsonl"
    a = scara86("boot", "--script", str(script), "--nvram", "none", "--seconds", str(END), "--json",
                "--trace", str(t1), "--save-state", str(state), "--at", str(SAVE_AT))
    assert a.returncode == 1, a.stderr                  # (stopped by --seconds, homing still going)
    ra = json.loads(a.stdout)
    saved = ra["state_saved"]
    assert saved["emulated_s"] == SAVE_AT and "state saved in" in a.stderr
    print(f"\nsnapshot at {saved['emulated_s']} s: {saved['bytes']} bytes, saved in {1000 * saved['seconds']:.1f} ms")

    b = scara86("boot", "--load-state", str(state), "--nvram", "none", "--seconds", str(END), "--json",
                "--trace", str(t2))
    assert b.returncode == 1, b.stderr
    rb = json.loads(b.stdout)
    print(f"loaded in {1000 * rb['state_loaded']['seconds']:.1f} ms")
    for key in ("console", "cycles", "busy_cycles", "instructions", "emulated_s", "idle", "faults", "io",
                "robot", "pendant", "variables", "locations"):
        assert ra[key] == rb[key], key
    assert ra["io"]["inputs"] == [3] and "ZERO-RETURN J1" in rb["console"]
    # The trace after the snapshot, record for record.
    tick = SAVE_AT * 1e9
    tail = [line for line in t1.read_text().splitlines(True) if json.loads(line)["t_ns"] >= tick]
    assert len(tail) > 100_000 and "".join(tail) == t2.read_text()


def test_a_new_script_takes_over_from_a_saved_state_and_the_store_goes_to_the_file(tmp_path):
    first = tmp_path / "first.txt"
    first.write_text("EDIT P\n10 DELAY 150\nE\n")             # (1.5 s)
    state = tmp_path / "p.state"
    a = scara86("boot", "--script", str(first), "--nvram", "none", "--save-state", str(state), "--json",
                "--trace", str(tmp_path / "t.jsonl"))             # (traced; the resumed run is not)
    assert a.returncode == 0, a.stderr
    at = json.loads(a.stdout)["state_saved"]["emulated_s"]        # (no --at: where the run ended)
    second = tmp_path / "second.txt"
    second.write_text("FDIR\nRUN P\n")
    nv = tmp_path / "cmos.bin"
    b = scara86("boot", "--load-state", str(state), "--script", str(second), "--nvram", str(nv), "--json")
    assert b.returncode == 0, b.stderr
    rb = json.loads(b.stdout)
    assert rb["console"].startswith(json.loads(a.stdout)["console"])     # what the console showed before
    assert "RUN P: done" in rb["console"] and rb["emulated_s"] > at + 1
    # The saved store is now the file's: a plain boot from it lists P.
    fdir = tmp_path / "fdir.txt"
    fdir.write_text("FDIR\n")
    c = scara86("boot", "--script", str(fdir), "--nvram", str(nv), "--no-arm", "--servo-rom", "none")
    assert c.returncode == 0 and "P " in c.stdout.split("> FDIR")[1], c.stdout


def test_bad_state_files_and_options_are_refused_before_anything_runs(tmp_path):
    hello = tmp_path / "h.txt"
    hello.write_text("FDIR\n")
    state = tmp_path / "h.state"
    base = ("--nvram", "none", "--no-arm")
    assert scara86("boot", "--script", str(hello), *base, "--save-state", str(state)).returncode == 0
    blob = bytearray(state.read_bytes())

    damaged = tmp_path / "damaged.state"
    blob2 = bytearray(blob)
    blob2[-10] ^= 0x40
    damaged.write_bytes(bytes(blob2))
    other = tmp_path / "other.rom"
    img = bytearray(MAIN_ROM.read_bytes())
    img[-0x8000] ^= 0xFF                     # (a byte of bank 1: its seal is the last byte)
    checksum_fix(img)
    other.write_bytes(bytes(img))
    junk = tmp_path / "junk.state"
    junk.write_text("hello\n")
    head = json.loads(blob.split(b"\n", 1)[0])
    cases = [
        (("--load-state", str(damaged)), "damaged"),
        (("--load-state", str(junk)), "not a scara86 state file"),
        (("--load-state", str(tmp_path)), "is a directory"),
        (("--load-state", str(state), "--rom", str(other)), "another main ROM"),
        (("--load-state", str(state), "--servo-rom", "none"), "another servo ROM"),
        (("--at", "3"), "give the file too"),
        (("--save-state", str(tmp_path)), "is a directory"),
        (("--save-state", str(tmp_path / "no" / "such" / "dir.state")), "cannot write there"),
        (("--load-state", str(state), "--record", str(tmp_path / "r.rec")), "cannot be combined"),
        (("--load-state", str(state), "--seconds", str(head["emulated_s"] / 2)), "counts from power-on"),
        (("--load-state", str(state), "--save-state", str(tmp_path / "x"), "--at", str(head["emulated_s"] / 2)),
         "already"),
    ]
    for extra, said in cases:
        r = scara86("boot", "--script", str(hello), *base, *extra)
        assert r.returncode == 2 and said in r.stderr, (extra, r.stderr)
        assert "Traceback" not in r.stderr
    assert state.read_bytes() == bytes(blob)             # nothing it was given was changed
    # An --at the run never reaches: said, and the run fails.
    r = scara86("boot", "--script", str(hello), *base, "--seconds", "3", "--save-state", str(tmp_path / "late.state"),
                "--at", "50")
    assert r.returncode == 1 and "before --at 50: no state saved" in r.stderr
    assert not (tmp_path / "late.state").exists()


def test_the_interactive_console_saves_at_its_end_and_goes_on_from_the_state(tmp_path):
    import os
    import pty
    import subprocess
    import sys
    from tests.conftest import ROOT
    from tests.tools.test_interactive import read_until
    state = tmp_path / "i.state"

    def console(*extra):
        master, slave = pty.openpty()
        p = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none", "--servo-rom",
                              "none",
                              *extra], stdin=slave, stdout=slave, stderr=slave, cwd=ROOT, close_fds=True)
        os.close(slave)
        return p, master
    p, master = console("--save-state", str(state))
    try:
        read_until(master, "> ")
        os.write(master, b"EDIT Q\r")
        read_until(master, "* ")
        os.write(master, b"10 DELAY 1\r")
        os.write(master, b"E\r")
        # (the prompt after "Q saved: 1 line, 119 bytes" -- the pendant's
        # status line, its self-test verdict, may come in between)
        if "> " not in read_until(master, "bytes\r\n").split("bytes\r\n")[-1]:
            read_until(master, "> ")
        os.write(master, b"\x1d")                       # Ctrl-]: leaves, and the state is saved
        read_until(master, "state saved in")
        assert p.wait(timeout=20) == 0
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)
    p, master = console("--load-state", str(state))
    try:
        read_until(master, "state loaded from")
        os.write(master, b"FDIR\r")
        shown = read_until(master, "bytes free")
        assert "Q     1 line" in shown
        os.write(master, b"\x1d")
        assert p.wait(timeout=20) == 0
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)
