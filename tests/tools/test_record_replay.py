"""--record keeps every input with its emulated time; --replay runs it
again: the same transcript, cycle counts and I/O trace, byte for byte."""
import json

from scara86.emulator.romimage import checksum_fix
from tests.conftest import MAIN_ROM
from tests.tools.test_cli import scara86


def test_a_replay_is_the_run_it_was_recorded_from(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("\n".join(["EDIT W", "10 IFSIG 2 THEN 20", "GOTO 10", "20 SIGNAL 1", "E", "RUN W",
                                 "@input 2 on at 2.5", "@pendant SPEED", "@estop on at 3.2", "@wait 0.3",
                                 "@estop off", "FDIR"]) + "\n")
    rec, t1, t2 = tmp_path / "run.rec", tmp_path / "t1.jsonl", tmp_path / "t2.jsonl"
    a = scara86("boot", "--script", str(script), "--nvram", "none", "--record", str(rec), "--trace", str(t1), "--json")
    assert a.returncode == 0, a.stderr
    kinds = [json.loads(line).get("kind") for line in rec.read_text().splitlines()[1:]]
    assert {"console", "input", "pendant", "estop", "end"} <= set(kinds)
    b = scara86("boot", "--replay", str(rec), "--trace", str(t2), "--json")
    assert b.returncode == 0, b.stderr
    ra, rb = json.loads(a.stdout), json.loads(b.stdout)
    for key in ("console", "cycles", "busy_cycles", "instructions", "emulated_s", "io", "robot", "pendant"):
        assert ra[key] == rb[key], key
    assert "RUN W: done" in rb["console"] and t1.read_bytes() == t2.read_bytes()


def test_a_replay_refuses_other_images_and_broken_files(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("FDIR\n")
    rec = tmp_path / "run.rec"
    assert scara86("boot", "--script", str(script), "--nvram", "none", "--no-arm", "--record", str(rec)).returncode == 0
    other = tmp_path / "other.rom"
    img = bytearray(MAIN_ROM.read_bytes())
    img[-0x8000] ^= 0xFF                     # one byte of bank 1 changed (and its seal fixed): another image
    checksum_fix(img)
    other.write_bytes(bytes(img))
    r = scara86("boot", "--replay", str(rec), "--rom", str(other))
    assert r.returncode == 2 and "recorded with another main ROM" in r.stderr
    (tmp_path / "cut.rec").write_text(rec.read_text().rsplit("\n", 2)[0] + "\n")
    r = scara86("boot", "--replay", str(tmp_path / "cut.rec"))
    assert r.returncode == 2 and "has no end" in r.stderr
    (tmp_path / "junk.rec").write_text("hello\n")
    r = scara86("boot", "--replay", str(tmp_path / "junk.rec"))
    assert r.returncode == 2 and "not a scara86 recording" in r.stderr
