"""`scara86` as its users run it."""
import json
import subprocess
import sys

import pytest

from tests.conftest import MAIN_ROM, ROOT, make_rom


def scara86(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "scara86.tools.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, input=stdin)


HOMING_S = 2.2


def homing(folder, instrument, name):
    """2.2 emulated seconds of boot (its self-test included) and ZERO-RETURN
    with an instrument (--trace or --vcd) writing folder/name; its path."""
    script = folder / "home.txt"
    script.write_text("ZERO-RETURN\n")
    path = folder / name
    r = scara86("boot", "--script", str(script), "--seconds", str(HOMING_S), "--nvram", "none", "--json",
                instrument, str(path))
    assert r.returncode == 1, r.stderr                  # stopped by --seconds, mid-homing
    return path


@pytest.fixture
def hello(tmp_path):
    p = tmp_path / "hello.txt"
    p.write_text("HELLO\n")
    return str(p)


def test_boot_script_json_shows_banner_and_error(hello):
    r = scara86("boot", "--script", hello, "--json", "--nvram", "none")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    console = out["console"]
    assert "SCARA86 robot controller" in console
    assert "> HELLO\n? unknown command: HELLO\n> " in console
    assert out["cycles"]["i8086"] > 0 and out["emulated_s"] > 0 and "wall_s" in out
    # Both CPUs ran for the same emulated time, each in its own clock.
    assert out["cycles"]["i8086"] / 5_000_000 == pytest.approx(out["emulated_s"], abs=1e-4)
    assert out["cycles"]["i8085"] / 3_072_000 == pytest.approx(out["emulated_s"], abs=1e-4)
    assert "Servo board: 8085 answered PING" in console
    assert out["idle"] is True and out["faults"] == []


def test_json_reports_the_arm_in_mujoco(hello):
    out = json.loads(scara86("boot", "--script", hello, "--json", "--nvram", "none").stdout)
    robot = out["robot"]
    # sim.arm.POWER_ON_POSE: J1 20, J2 -30, J4 10 deg, Z 30 mm; not homed yet.
    assert [round(j) for j in robot["joints_deg"]] == [20, -30, 10]
    assert robot["gripper"] == "open" and robot["homed"] is False
    assert abs(robot["z_mm"] - 30) < 0.05                   # the brake holds the quill
    assert len(robot["blocks_mm"]) == 9 and all(abs(b[2] - 15) < 0.5 for b in robot["blocks_mm"])


def test_without_the_servo_board_the_firmware_says_so(hello):
    out = json.loads(scara86("boot", "--script", hello, "--json", "--nvram", "none",
                             "--servo-rom", "none").stdout)
    assert "Servo board: no answer to PING" in out["console"] and "i8085" not in out["cycles"]


def test_corrupt_servo_rom_is_a_clear_error(tmp_path):
    img = bytearray(MAIN_ROM.with_name("servo.rom").read_bytes())
    img[0x40] ^= 1
    bad = tmp_path / "servo.rom"
    bad.write_bytes(img)
    r = scara86("boot", "--servo-rom", str(bad), "--script", "/dev/null", "--nvram", "none")
    assert r.returncode == 2 and "checksum error" in r.stderr and "Traceback" not in r.stderr
    bad.write_bytes(img[:100])
    r = scara86("boot", "--servo-rom", str(bad), "--script", "/dev/null", "--nvram", "none")
    assert r.returncode == 2 and "servo board's EPROM holds exactly 8192 bytes" in r.stderr


def test_two_runs_are_identical_but_for_wall_time(hello):
    a = json.loads(scara86("boot", "--script", hello, "--json", "--nvram", "none").stdout)
    b = json.loads(scara86("boot", "--script", hello, "--json", "--nvram", "none").stdout)
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b


def test_lines_are_typed_when_the_prompt_is_back(tmp_path):
    p = tmp_path / "s.txt"
    p.write_text("one\ntwo two\n\nthree\n")
    out = json.loads(scara86("boot", "--script", str(p), "--json", "--nvram", "none").stdout)
    c = out["console"]
    assert c.count("> ") == 5            # four lines typed, each at a fresh prompt, then the last prompt
    assert "> one\n? unknown command: ONE\n> two two\n? unknown command: TWO\n> \n> three\n" in c


def test_backspace_rubs_out(tmp_path):
    p = tmp_path / "s.txt"
    p.write_bytes(b"HEX\x08LO\n")
    out = json.loads(scara86("boot", "--script", str(p), "--json", "--nvram", "none").stdout)
    assert "? unknown command: HELO" in out["console"]
    assert "HEX\b \bLO" in out["console"]


def test_plain_transcript_and_seconds_limit(hello):
    r = scara86("boot", "--script", hello, "--nvram", "none", "--seconds", "0.05")
    assert r.returncode == 1                       # stopped before the script was done
    assert "before the script finished" in r.stderr


def test_stdin_pipe_acts_as_a_script():
    r = scara86("boot", "--nvram", "none", "--json", stdin="HELLO\n")
    assert "? unknown command: HELLO" in json.loads(r.stdout)["console"]


def test_truncated_rom_is_a_clear_error(tmp_path):
    bad = tmp_path / "short.rom"
    bad.write_bytes(MAIN_ROM.read_bytes()[:40000])
    r = scara86("boot", "--rom", str(bad), "--script", "/dev/null", "--nvram", "none")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "40000 bytes, truncated" in r.stderr


def test_corrupt_rom_is_a_clear_error(tmp_path):
    img = bytearray(MAIN_ROM.read_bytes())
    img[0x123] ^= 0x40
    bad = tmp_path / "flipped.rom"
    bad.write_bytes(img)
    r = scara86("boot", "--rom", str(bad), "--script", "/dev/null", "--nvram", "none")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "checksum error" in r.stderr


def test_rom_without_reset_jump_is_refused(tmp_path):
    img = bytearray(make_rom(b"\xf4"))
    img[0xFFF0] = 0x90
    bad = tmp_path / "noreset.rom"
    bad.write_bytes(img)
    r = scara86("boot", "--rom", str(bad), "--script", "/dev/null", "--nvram", "none")
    assert r.returncode == 2 and "reset address" in r.stderr


def test_intel_hex_rom_boots(tmp_path, hello):
    from intelhex import IntelHex
    ih = IntelHex()
    img = MAIN_ROM.read_bytes()                 # both banks, at their CPU addresses
    ih.frombytes(img[:0x10000], offset=0xD0000)
    ih.frombytes(img[0x10000:], offset=0xF0000)
    path = tmp_path / "main.hex"
    ih.write_hex_file(str(path))
    # (its symbol map beside it, as the build leaves one: without a map the
    # host can only guess that the firmware waits at its prompt from a halted,
    # quiet CPU -- and the power-on self-test halts, quiet, for its answers)
    (tmp_path / "main.map.json").write_bytes(MAIN_ROM.with_name("main.map.json").read_bytes())
    r = scara86("boot", "--rom", str(path), "--script", hello, "--json", "--nvram", "none")
    assert "? unknown command: HELLO" in json.loads(r.stdout)["console"]


def test_malformed_intel_hex_is_a_clear_error(tmp_path):
    path = tmp_path / "bad.hex"
    path.write_text(":10000000ZZ\n")
    r = scara86("boot", "--rom", str(path), "--script", "/dev/null", "--nvram", "none")
    assert r.returncode == 2 and "not valid Intel HEX" in r.stderr and "Traceback" not in r.stderr


def test_missing_script_is_a_clear_error():
    r = scara86("boot", "--script", "/nonexistent/s.txt", "--nvram", "none")
    assert r.returncode == 2 and "cannot read script" in r.stderr


def test_nvram_of_wrong_size_is_refused_untouched(tmp_path, hello):
    nv = tmp_path / "cmos.bin"
    nv.write_bytes(b"\1" * 10)
    r = scara86("boot", "--script", hello, "--nvram", str(nv))
    assert r.returncode == 2 and "10 bytes" in r.stderr
    assert nv.read_bytes() == b"\1" * 10


def test_nvram_file_is_written_at_power_off(tmp_path, hello):
    nv = tmp_path / "cmos.bin"
    r = scara86("boot", "--script", hello, "--nvram", str(nv))
    assert r.returncode == 0
    assert nv.stat().st_size == 0x8000


@pytest.fixture(scope="module")
def demo():
    r = scara86("demo", "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_demo_palletizes_nine_blocks_within_2_mm(demo):
    """The demo's program (examples/palletize.txt: FOR/NEXT and SHIFT, the
    cells computed, not taught) moves the 9 blocks from the feeder to the
    pallet; where they ended up is measured in MuJoCo."""
    import math
    from scara86.tools.demo import pallet_targets
    c = demo["console"]
    assert "ZERO-RETURN: all axes homed" in c and "RUN PALT: done, 1 time" in c
    robot = demo["robot"]
    assert robot["homed"] and robot["gripper"] == "open" and demo["faults"] == []
    for (x, y, z), (tx, ty) in zip(robot["blocks_mm"], pallet_targets()):
        assert math.hypot(x - tx, y - ty) < 2.0, (x, y, tx, ty)
        assert abs(z - 15.0) < 0.5                     # resting on the table, upright
    # and the arm is back at READY: the quill up, the elbow at 90 degrees
    assert abs(robot["joints_deg"][1] - 90) < 0.1 and abs(robot["z_mm"]) < 0.3


def test_demo_reports_where_each_block_ended_up(demo):
    from scara86.tools.demo import block_report
    rows = [ln for ln in block_report(demo["robot"]).splitlines() if ln.strip()[:1].isdigit()]
    assert len(rows) == 9 and all(ln.endswith(" mm") and float(ln.split()[-2]) < 2.0 for ln in rows)


@pytest.mark.parametrize("args, says", [
    (["boot", "--rom", "."], "a directory, not a ROM image"),
    (["boot", "--servo-rom", "."], "a directory, not a ROM image"),
    (["lint", "."], "a directory, not a ROM image"),
    (["boot", "--seconds", "nan"], "give a finite number of emulated seconds"),
    (["boot", "--seconds", "inf"], "give a finite number of emulated seconds"),
    (["servo-timing", "--seconds", "-1"], "give a finite number of emulated seconds"),
    (["boot", "--seconds", "1e308"], "at most 1e+08"),
    (["boot", "--gdb", "99999"], "a port is 0 (any free one) to 65535"),
    (["boot", "--gdb", "-1"], "a port is 0 (any free one) to 65535"),
    (["boot", "--record", ".", "--script", "/dev/null"], "--record .: is a directory"),
])
def test_bad_arguments_are_answered_without_a_traceback(args, says):
    r = scara86(*args, "--nvram", "none") if args[0] == "boot" else scara86(*args)
    assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_the_tools_get_their_own_command_lines(tmp_path):
    r = scara86("asm85", "--help")
    assert r.returncode == 0 and "usage: asm85" in r.stdout
    src = tmp_path / "t.asm"
    src.write_text("        MVI A,1\n        HLT\n")
    r = scara86("asm85", "-o", str(tmp_path / "t.bin"), str(src))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "t.bin").read_bytes() == bytes([0x3E, 0x01, 0x76])
    r = scara86("demo", "--help")
    assert "default none" in r.stdout and "scara86.nvram" not in r.stdout


def test_strict_stops_at_the_first_fault_and_shows_where(tmp_path):
    rom = tmp_path / "bad.rom"
    # MOV AL,1; OUT 0E0h,AL (no device there); MOV AL,2; OUT 0E2h,AL (nor there); HLT
    rom.write_bytes(make_rom(bytes([0xB0, 0x01, 0xE6, 0xE0, 0xB0, 0x02, 0xE6, 0xE2, 0xF4])))
    script = tmp_path / "s.txt"
    script.write_text("")
    args = ("boot", "--rom", str(rom), "--servo-rom", "none", "--nvram", "none", "--script", str(script),
            "--seconds", "0.5")
    loose = scara86(*args)
    assert "port 00E0h" in loose.stderr and "port 00E2h" in loose.stderr     # (both, without --strict)
    r = scara86(*args, "--strict")
    assert r.returncode == 1
    assert "--strict: stopped at the first fault: unknown-port at port 00E0h from F000:0002" in r.stderr
    assert "out 0xe0, al" in r.stderr and "port 00E2h" not in r.stderr   # stopped before the second
    ok = scara86("boot", "--script", str(script), "--nvram", "none", "--no-arm", "--strict", "--seconds", "2")
    assert ok.returncode == 0 and "--strict" not in ok.stderr


def test_an_instruction_the_8086_lacks_is_a_fault_and_strict_stops_before_it(tmp_path):
    rom = tmp_path / "186.rom"
    # MOV AL,1; PUSH 1234h (an 80186 form: on an 8086 68h is an alias of JS); HLT
    rom.write_bytes(make_rom(bytes([0xB0, 0x01, 0x68, 0x34, 0x12, 0xF4])))
    script = tmp_path / "s.txt"
    script.write_text("")
    args = ("boot", "--rom", str(rom), "--servo-rom", "none", "--nvram", "none", "--script", str(script),
            "--seconds", "0.2")
    loose = scara86(*args, "--json")
    faults = json.loads(loose.stdout)["faults"]
    assert len(faults) == 1 and faults[0].startswith("not-8086 at address F0002h")
    assert "push 0x1234: 80186 instruction" in faults[0]
    r = scara86(*args, "--strict")
    assert r.returncode == 1 and "--strict: stopped at the first fault: not-8086" in r.stderr


def test_strict_stops_at_a_servo_tick_over_its_period(tmp_path):
    from scara86.tools.asm85 import assemble
    # The 8155's timer at the real tick (6144 T-states), and a tick handler
    # that takes ~14,400 T-states: it is still running at the next edge.
    src = """
        ORG 0
        JMP START
        ORG 3CH
        JMP TICK
        ORG 40H
START:  LXI SP,2100H
        MVI A,LOW 6144
        OUT 24H
        MVI A,HIGH 6144 + 0C0H
        OUT 25H
        MVI A,0C0H
        OUT 20H
        MVI A,1BH
        SIM
        EI
IDLE:   HLT
        JMP IDLE
TICK:   LXI D,600
WAIT:   DCX D
        MOV A,D
        ORA E
        JNZ WAIT
        EI
        RET
"""
    servo = tmp_path / "slow.rom"
    servo.write_bytes(assemble(src).image(size=0x2000, base=0))
    script = tmp_path / "s.txt"
    script.write_text("")
    rom = tmp_path / "halt.rom"
    rom.write_bytes(make_rom(b"\xf4"))
    args = ("boot", "--rom", str(rom), "--servo-rom", str(servo), "--no-checksum", "--no-arm", "--nvram", "none",
            "--script", str(script), "--seconds", "0.5")
    r = scara86(*args, "--strict")
    assert r.returncode == 1, r.stderr
    assert "--strict: stopped at the first fault: servo-overrun at address 003Ch" in r.stderr
    assert "still running at the timer's next edge: over its period of 6144 T-states (RST7.5)" in r.stderr
    # The 8085's last instructions, from its own opcode table: the handler's wait loop.
    shown = r.stderr.split("the 8085's last 32 instructions:")[1].split("and the 8086's")[0]
    assert "DCX D" in shown and "ORA E" in shown and "JNZ " in shown
    # The same handler within its period (60 passes, ~1,440 T-states): no fault.
    servo.write_bytes(assemble(src.replace("LXI D,600", "LXI D,60")).image(size=0x2000, base=0))
    ok = scara86(*args, "--strict")
    assert ok.returncode == 0 and "--strict" not in ok.stderr, ok.stderr


def test_the_help_says_what_each_argument_and_directive_is():
    boot = " ".join(scara86("boot", "--help").stdout.split())
    for directive in ("@input N", "@estop", "@pendant KEY", "@part", "@wait S", "@expect TEXT", "@#"):
        assert directive in boot, directive
    assert "a blank line: a bare RETURN" in boot
    assert "in the directory it is run from: two runs there share it" in boot
    for cmd, says in (("lint", "image a main-board EPROM image"), ("icode", "name the program's name, as FDIR")):
        assert says in " ".join(scara86(cmd, "--help").stdout.split()), cmd


def test_a_blank_script_line_is_a_return_as_the_help_says(tmp_path):
    """(step mode waits for RETURN; an @# line is a comment, never typed)"""
    s = tmp_path / "s.txt"
    s.write_text("EDIT ST\nSIGNAL 1\nSIGNAL 2\nE\n@# the next line is typed: a RETURN\nRUN ST, S\n\n\n")
    r = scara86("boot", "--script", str(s), "--nvram", "none", "--servo-rom", "none", "--seconds", "20")
    assert "the next line" not in r.stdout
    assert "  1  SIGNAL 1\n" in r.stdout and "  2  SIGNAL 2\n" in r.stdout and "RUN ST: done" in r.stdout, r.stdout
