"""The firmware in two EPROM banks (the board's revision B): the build's
gates and their limits, the image of both banks, and the tools reaching
code in bank 2 (tools/banks.py, tools/mkrom.py, emulator/romimage.py)."""
import json
import shutil
import subprocess
import sys

import pytest

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.debugger import Debugger
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import ROMError, banks, checksum_fix, load
from scara86.emulator.symbols import SymbolMap
from scara86.tools import banks as BK
from scara86.tools.fwcall import FirmwareCall
from scara86.tools.lint import lint_image
from tests.conftest import MAIN_ROM, ROOT

MAP = json.loads(MAIN_ROM.with_suffix(".map.json").read_text())


def firmware_copy(tmp_path):
    fw = tmp_path / "firmware"
    shutil.copytree(ROOT / "firmware", fw, ignore=shutil.ignore_patterns("build", "images"))
    (fw / "images").mkdir()
    for d in ("emulator", "tools", "sim", "scara86"):
        shutil.copytree(ROOT / d, tmp_path / d, ignore=shutil.ignore_patterns("__pycache__"))
    return fw


def make(fw, *args):
    return subprocess.run(["make", "-C", str(fw), f"PY={sys.executable}", *args], capture_output=True, text=True)


def test_the_build_says_each_banks_room_and_fails_with_the_bytes_over(tmp_path):
    fw = firmware_copy(tmp_path)
    r = make(fw)
    assert r.returncode == 0, r.stdout + r.stderr
    free = {}
    for line in r.stdout.splitlines():
        if line.startswith("mkrom: bank "):
            free[int(line.split()[2])] = int(line.split()[-2])
    assert set(free) == {1, 2} and sum(free.values()) >= 40 * 1024, r.stdout
    assert [b["free"] for b in MAP["banks"]] == [free[1], free[2]]
    # Nothing in bank 2, as before the revision: bank 1 no longer fits.
    r = make(fw, "BANK2_MODS=")
    assert r.returncode != 0
    said = [line for line in (r.stdout + r.stderr).splitlines() if "overflows by" in line]
    assert said and said[0].startswith("mkrom: bank 1 overflows by ") and int(said[0].split()[5]) > 0, r.stderr


def asm(tmp_path, name, text):
    (tmp_path / f"{name}.s").write_text(text)
    subprocess.run(["as86", "-0", "-o", f"{name}.o", f"{name}.s"], check=True, cwd=tmp_path)   # (short names only)
    return str(tmp_path / f"{name}.o")


def test_what_crosses_is_found_in_the_objects_and_bank_1_may_not_read_bank_2s_data(tmp_path):
    one = asm(tmp_path, "one", ".text\nexport _f\n.globl _g\n_f:\n\tcall _g\n\tret\n"
                               ".data\nexport _shared\n_shared: .word 1\n")
    two = asm(tmp_path, "two", ".text\nexport _g\n.globl _f\n.globl _shared\n_g:\n\tmov ax,[_shared]\n"
                               "\tcall _f\n\tret\n")
    leaf = asm(tmp_path, "leaf", ".text\nexport _leaf\n_leaf:\n\tret\n")
    plan = BK.Plan([one, leaf], [two], [leaf])
    assert (plan.to2, plan.to1, plan.data2) == (["_g"], ["_f"], [])
    assert "_shared" in plan.data1
    nosy = asm(tmp_path, "nosy", ".text\nexport _h\n.globl _own2\n_h:\n\tmov ax,[_own2]\n\tret\n")
    owner = asm(tmp_path, "owner", ".text\nexport _k\n_k:\n\tret\n.data\nexport _own2\n_own2: .word 2\n")
    with pytest.raises(BK.BankError, match=r"bank 1 reads data defined in bank 2 \(_own2\)"):
        BK.build(str(tmp_path), [nosy], [owner], "/usr/lib/bcc/libc.a")
    stateful = asm(tmp_path, "stateful", ".text\nexport _s\n_s:\n\tret\n.data\nexport _count\n_count: .word 0\n")
    with pytest.raises(BK.BankError, match="linked into both banks but exports data"):
        BK.Plan([one], [two], [stateful])


def test_an_image_of_both_banks_in_either_form_and_a_bad_second_bank_said(tmp_path):
    img = load(str(MAIN_ROM))
    assert len(img) == 0x20000 and img[:2] == b"B2"           # bank 2 first, its header
    one, two = banks(img)
    assert one[0xFFF0] == 0xEA and two == bytes(img[:0x10000])
    from intelhex import IntelHex
    ih = IntelHex()
    for k, b in enumerate(two):
        ih[0xD0000 + k] = b
    for k, b in enumerate(one):
        ih[0xF0000 + k] = b
    ih.write_hex_file(str(tmp_path / "both.hex"))
    assert load(str(tmp_path / "both.hex")) == img
    bad = bytearray(img)
    bad[0x1234] ^= 0xFF                                        # a byte of bank 2
    (tmp_path / "bad.rom").write_bytes(bad)
    with pytest.raises(ROMError, match=r"bank 2, D0000h\): checksum error"):
        load(str(tmp_path / "bad.rom"))
    (tmp_path / "short.rom").write_bytes(bytes(img[:0x18000]))
    with pytest.raises(ROMError, match="or 131072 for both banks"):
        load(str(tmp_path / "short.rom"))
    # Bank 1 alone of a firmware whose map has code in bank 2: refused before anything runs.
    alone = bytearray(one)
    checksum_fix(alone)
    (tmp_path / "alone.rom").write_bytes(alone)
    shutil.copy(MAIN_ROM.with_suffix(".map.json"), tmp_path / "alone.map.json")
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--rom", str(tmp_path / "alone.rom"),
                        "--nvram", "none", "--seconds", "1"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "one EPROM bank (64 KB), but its map puts code in bank 2" in r.stderr, r.stderr
    # ... and with bank 2 from a file of its own (two EPROMs read out apart), it boots.
    (tmp_path / "bank2.rom").write_bytes(two)
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--rom", str(tmp_path / "alone.rom"),
                        "--rom2", str(tmp_path / "bank2.rom"), "--nvram", "none", "--json", "--seconds", "1"],
                       capture_output=True, text=True, timeout=120)
    assert "Servo board: 8085 answered PING" in json.loads(r.stdout)["console"], r.stderr
    (tmp_path / "bank2.rom").write_bytes(bytes([two[0] ^ 1]) + two[1:])
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--rom", str(tmp_path / "alone.rom"),
                        "--rom2", str(tmp_path / "bank2.rom"), "--nvram", "none", "--seconds", "1"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "bank2.rom: checksum error" in r.stderr, r.stderr


def test_the_tools_reach_bank_2_and_a_backtrace_crosses_its_gates():
    assert MAP["symbols"]["_mcom_zero_return"]["addr"].startswith("D000:")
    assert MAP["symbols"]["_mcom_zero_return@gate1"]["addr"].startswith("F000:")
    findings, count = lint_image(load(str(MAIN_ROM)), SymbolMap.beside(str(MAIN_ROM)))
    one, _ = banks(load(str(MAIN_ROM)))
    _, count1 = lint_image(one, None)
    assert findings == [] and count > count1 + 4000            # bank 2's code walked too
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)))
    assert ConsoleSession(m).run_script([], 5 * MASTER_HZ)
    fw = FirmwareCall(m)

    def digit(name, c):
        return fw(name, ord(c)) & 0xFFFF                       # (an int: AX; DX is the gate's)
    assert digit("_is_digit@gate2", "7") == digit("_is_digit", "7") != 0      # bank 2's way into bank 1
    assert digit("_is_digit@gate2", "x") == 0
    # A breakpoint by name in bank 2, reached from bank 1; the backtrace
    # walks through the gate into bank 1's frames.
    from scara86.emulator.romimage import load_servo
    from scara86.sim.arm import Arm, POWER_ON_POSE
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm(initial=POWER_ON_POSE))
    d = Debugger(m)
    entry = d.break_at("_axis_block")
    assert entry >> 16 == 0xD
    stop = d.cont(until_s=5.0)
    assert stop is not None and stop.kind == "breakpoint" and stop.detail == "_axis_block", stop
    # (the first time: the servo's start-up, MCOM-30's, called by MAIN at boot)
    frames = d.backtrace()
    assert [name.split("+")[0] for _, name in frames] == ["_axis_block", "_servo_init", "_main", "_start"], frames
    assert [a >> 16 for a, _ in frames] == [0xD, 0xD, 0xF, 0xF]


def test_gdb_breaks_in_bank_2_by_name_and_its_backtrace_crosses_the_gate(tmp_path):
    from tests.tools.test_gdbstub import _gdb_batch
    out = _gdb_batch(tmp_path, ["break axis_block", "continue", "bt"],
                     before=["set osabi none", f"file {MAIN_ROM.with_suffix('.elf')}"])
    frames = [line.split(" in ")[1].split()[0] for line in out.splitlines() if line.startswith("#")]
    assert frames == ["axis_block", "servo_init", "gate2_ret", "main"], out
