"""One source for every number: the board's in emulator/board.py, the arm's
in sim/params.py, generated into board.h / board.inc / servo.inc / arm.h /
arm.inc for the firmware.  Each row: a number that was once copied by hand,
the pattern of its copies, and the only files allowed to hold it."""
import re

import pytest

from tests.conftest import ROOT

SOURCES = [p for d in ("emulator", "sim", "tools", "firmware/main", "firmware/servo")
           for p in (ROOT / d).rglob("*") if p.suffix in (".py", ".c", ".h", ".s", ".asm")]
FIRMWARE = (".c", ".h", ".s", ".asm")

# (what, where it is defined, pattern of a copy, the file kinds searched, files allowed)
LITERALS = [
    # (what, pattern of a copy, the file kinds searched (None: all), files allowed, a copy it catches)
    ("following-error limit 4000 (board.FLIMIT_DEFAULT; 4000 is also the encoder's counts per turn)",
     r"\b4000\b", None, {"emulator/board.py", "sim/params.py"}, "dp_poke(DP_FLIMIT, 4000 & 0xFF);"),
    ("link lengths 450 / 400 mm and what follows from them (arm.h ARM_LINK*)",
     r"\b(450|400|850|22500|42500|5625)L?\b", FIRMWARE, set(), "#define KL1 22500L"),
    ("link lengths in Python (sim/params.py LINK1, LINK2)", r"^\s*LINK[12]\s*=", (".py",), {"sim/params.py"},
     "LINK1 = 0.450"),
    ("mechanical ranges (sim/params.py; arm.h ARM_LIMITS)", r"\b(12000|14500|18000|20000)L\b", FIRMWARE, set(),
     "-12000L, 12000L,"),
    ("mechanical ranges in Python", r"\b(120|145|180) \* DEG\b", (".py",), {"sim/params.py"}, "lower=-120 * DEG"),
    ("hand-reduced counts per unit (arm.h ARM_CPU_NUM / ARM_CPU_DEN)",
     r"1111\.1|888\.9|555\.6|/ 9;|/ 45;|/ 18;|\* 45 / 4|\* 18;", FIRMWARE, set(), "return (j + 4) / 9;"),
    ("Z's home (arm.h ARM_Z_HOME)", r"#define\s+Z_HOME|Z_HOME\s+100", FIRMWARE, set(), "#define Z_HOME 100L"),
    ("servo I/O slot registers as offsets (board.SERVO_IO_REGS; servo.inc SIO_*)",
     r"SERVO_IO\s*\+\s*(\d+|[0-9A-F]+H)\b", FIRMWARE, set(), "STA     SERVO_IO + 45H"),
    ("amplifier bits as literals (board.AMP_ON, AMP_BRAKE_OFF)", r"\bamp\[[^\]]*\]\s*&\s*\d", (".py",), set(),
     "braked = not self.io.amp[i] & 2"),
    ("the gripper's slot (board.GRIP_SLOT)", r"GRIPPER_SLOT\s*=", None, set(), "GRIPPER_SLOT = 4"),
    ("the axis block's stride 16 (board.DPRAM_AXIS AX_SIZE)", r"\b16 \* N\b|DP_AXIS\s*\+\s*16\b", None, set(),
     "LDA     DP_AXIS + 16 * N + AX_KP"),
    ("NAXES (board.NAXES)", r"NAXES\s+EQU|#define\s+NAXES", FIRMWARE, set(), "NAXES   EQU     4"),
    ("the DAC's zero and scale (board.DAC_ZERO, DAC_MAX, DAC_VOLTS_PER_STEP)",
     r"0x800\b|\b2048\b|\b07FFH\b|\b0F801H\b|ADI\s+08H|MVI\s+A,08H", (".py", ".asm"), {"emulator/board.py"},
     "VOLTS_PER_LSB = 10.0 / 2048"),
    ("the 8259A's EOI command 20h (board.PIC_EOI)", r"#0x20\b", (".s",), set(), "mov\tal,#0x20"),
    ("the master clock's rate (timebase.MASTER_HZ)", r"3_?840_?000_?000", None, {"emulator/timebase.py"},
     "self.tick = round(arm.dt * 3_840_000_000)"),
    ("Unicorn's access codes (unicorn.UC_MEM_*_UNMAPPED)", r"\{19: |access == 2[01]\b", (".py",), set(),
     'kind = {19: "read", 20: "write"}'),
    ("the EPROM's base in the 8086 core (board.MAIN_MEMORY)", r"0xF0000\b", (".py",),
     {"emulator/board.py", "emulator/romimage.py"}, "(addr < 0xF0000 and blk.code != ...)"),
    ("bank 2's place (board.MAIN_MEMORY's rom2)", r"0xD000\b|0xD0000\b", (".py",), {"emulator/board.py"},
     "seg == 0xD000"),
]


@pytest.mark.parametrize("what, pattern, kinds, allowed, copy", LITERALS,
                         ids=[row[0].split(" (")[0] for row in LITERALS])
def test_a_number_has_one_definition(what, pattern, kinds, allowed, copy):
    rx = re.compile(pattern, re.M)
    assert rx.search(copy), f"the pattern for {what} no longer catches {copy!r}"
    found = []
    for path in SOURCES:
        rel = path.relative_to(ROOT).as_posix()
        if (kinds and path.suffix not in kinds) or rel in allowed or "/build/" in rel:
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if rx.search(line):
                found.append(f"{rel}:{n}: {line.strip()}")
    assert not found, f"{what}: copied by hand in\n" + "\n".join(found)
