"""The robot language, part 1, on the real firmware: every command's
record (checked against docs/icode.md), the syntax errors, the tables,
and the CMOS store across a restart."""
import re

import pytest

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM, ROOT
from scara86.tools import icode

DOC = (ROOT / "docs" / "icode.md").read_text()
EXAMPLES = re.findall(r"^\| `([^`]+)` \| `([0-9A-F ]+)` \|$", DOC, re.M)


def run(lines, nvram=None):
    m = Machine(load(str(MAIN_ROM)), nvram_path=nvram, symbols=SymbolMap.beside(str(MAIN_ROM)))
    s = ConsoleSession(m)
    assert s.run_script(lines, 120 * MASTER_HZ), s.transcript[-400:]
    m.power_off()
    return s.transcript, m


@pytest.fixture(scope="module")
def example_program():
    transcript, m = run(["EDIT DEMO"] + [src for src, _ in EXAMPLES] + ["E"])
    return transcript, m, icode.dump(m.main, "DEMO")


def test_the_doc_has_every_command():
    tokens, _ = icode.tokens()
    assert len(tokens) == 32
    used = {src.split()[1] if src.split()[0].isdigit() else src.split()[0] for src, _ in EXAMPLES}
    assert {c.name for c in tokens.values()} == used


def test_every_example_record_is_byte_exact(example_program):
    transcript, m, dump = example_program
    assert "\n? " not in transcript.split("EDIT DEMO", 1)[1]        # not one line refused
    assert [d["source"] for d in dump] == [src for src, _ in EXAMPLES]
    for d, (src, expected) in zip(dump, EXAMPLES):
        assert d["bytes"] == expected, src
    assert f"DEMO saved: {len(EXAMPLES)} lines" in transcript


def test_for_record_is_the_papers_fig3(example_program):
    _, _, dump = example_program
    # FOR I = 1 TO 10: 09 08 F0 vv 00 01 00 0A 00, vv = I's index (0).
    assert dump[0]["bytes"] == "09 08 F0 00 00 01 00 0A 00"
    assert len(dump[1]["bytes"].split()) == 11                    # with STEP 2
    rec = bytes.fromhex(dump[2]["bytes"])                          # FOR K = A TO B
    store = icode.store_bytes(m_of(example_program))
    names = icode.names(store, "vars")
    assert int.from_bytes(rec[4:6], "big") == 65486 + names.index("A")
    assert int.from_bytes(rec[6:8], "big") == 65486 + names.index("B")


def m_of(example_program):
    return example_program[1].main


def test_a_labelled_lines_label_byte_is_its_label_table_index(example_program):
    _, m, dump = example_program
    image = icode.programs(icode.store_bytes(m.main))["DEMO"]
    labels = icode.label_table(image)
    for d in dump:
        first = d["source"].split()[0]
        rec = bytes.fromhex(d["bytes"])
        if first.isdigit():
            assert labels[rec[2]] == int(first)
        else:
            assert rec[2] == 0xF0


def test_variables_are_registered_with_a_null_value(example_program):
    _, m, _ = example_program
    store = icode.store_bytes(m.main)
    lay = icode.store_layout()
    names = icode.names(store, "vars")
    assert names[:8] == ["I", "J", "K", "A", "B", "DX", "DZ", "N"]
    for i in range(8):
        entry = store[lay["ST_VARS"] + i * lay["VAR_SIZE"]:][:lay["VAR_SIZE"]]
        assert entry[lay["VAR_SET"]] == 0 and entry[lay["VAR_VALUE"]:lay["VAR_VALUE"] + 2] == b"\0\0"


MALFORMED = [
    ("CLOSE X", 7, "expected the end of the line"),
    ("CLOSEI 1", 8, "expected the end of the line"),
    ("DELAY", 6, "expected a number or a variable"),
    ("DOWN 3000", 6, "the quill travels 0..200 mm"),
    ("FOR I 1 TO 10", 7, "expected '='"),
    ("FOR I = 1 TOO 10", 11, "expected TO"),
    ("FOR I = 1 TO 10 STP 2", 17, "expected STEP"),
    ("GAIN 5, 1, 1, 1", 6, "axes are 1..4"),
    ("GETP 1", 6, "expected a location name"),
    ("GOSUB X", 7, "expected a label"),
    ("GOTO", 5, "expected a label"),
    ("GOTO(A) 0", 9, "line numbers start at 1"),
    ("GOTO(I) 5", 9, "expected a name"),
    ("GOTO(B) 5", 5, "expected GOTO(A) or GOTO(I)"),
    ("IF I = 1 10", 10, "expected THEN"),
    ("IF I =< 1 THEN 10", 7, "expected a number or a variable"),
    ("IFSIG 9 THEN 10", 7, "external inputs are 1..8"),
    ("MOVE", 5, "expected a location name"),
    ("XMOVE PICK", 11, "expected ','"),
    ("XMOVE PICK, 12", 13, "external inputs are 1..8"),
    ("MOVEP 3", 7, "expected a location name"),
    ("MOVES A1", 8, "a name is letters only: no digits"),
    ("NEXT", 5, "expected a name"),
    ("OPEN 1", 6, "expected the end of the line"),
    ("OPENI X", 7, "expected the end of the line"),
    ("PAUSE 5", 7, "expected the end of the line"),
    ("READY NOW", 7, "expected the end of the line"),
    ("REMARKS HELLO", 1, "unknown command REMARKS"),
    ("RETURN 10", 8, "expected the end of the line"),
    ("SET PICK PLACE", 10, "expected '='"),
    ("SETI N = 5 % 2", 12, "expected +, -, *, / or the end of the line"),
    ("SHIFT PICK 10, 0, 0", 12, "expected BY"),
    ("SIGNAL 0", 8, "external outputs are 1..8"),
    ("SPEED 150", 7, "SPEED is 1..100 %"),
    ("STOP NOW", 6, "expected the end of the line"),
    ("UP -5", 4, "expected a number or a variable"),
    ("VPNT", 5, "expected a location name"),
    ("JUMP 10", 1, "unknown command JUMP"),
    # the paper's rules on names and numbers
    ("FOR ABCDEF = 1 TO 2", 5, "a name has at most 5 letters"),
    ("FOR I2 = 1 TO 2", 6, "a name is letters only: no digits"),
    ("DELAY 65486", 7, "integers are 0..65485"),
    ("SETI N = 99999", 10, "integers are 0..65485"),
    ("FOR TO = 1 TO 2", 5, "expected a name, not the keyword TO"),
]


@pytest.fixture(scope="module")
def malformed_session():
    lines = ["EDIT BAD", "MOVE PICK"] + [src for src, _, _ in MALFORMED] + ["L", "E"]
    return run(lines)


@pytest.mark.parametrize("src,col,msg", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_line_says_what_and_where(malformed_session, src, col, msg):
    transcript, _ = malformed_session
    block = transcript.split(f"* {src}\n", 1)[1].split("\n")
    assert block[0] == f"? {src}"
    assert block[1].startswith("? " + " " * (col - 1) + f"^ column {col}: {msg}"), block[1]


def test_malformed_lines_store_nothing(malformed_session):
    transcript, m = malformed_session
    dump = icode.dump(m.main, "BAD")
    assert [d["source"] for d in dump] == ["MOVE PICK"]
    assert "BAD saved: 1 line," in transcript
    store = icode.store_bytes(m.main)
    # FOR I2, FOR ABCDEF, SETI N ... registered nothing: no variable at all.
    assert [n for n in icode.names(store, "vars") if n] == []
    assert [n for n in icode.names(store, "locs") if n] == ["PICK"]


def test_a_51st_variable_is_refused():
    names = [a + b for a in "PQRSTUV" for b in "ABCDEFGH"][:50]
    lines = ["EDIT VARS"] + [f"SETI {n} = 1" for n in names] + ["SETI ZZ = 1", "E"]
    transcript, m = run(lines)
    assert "the variable table is full (50): ZZ" in transcript
    assert len(icode.dump(m.main, "VARS")) == 50


def test_a_duplicate_label_is_refused():
    transcript, _ = run(["EDIT LAB", "10 OPEN", "10 CLOSE", "E"])
    assert "^ column 1: that label is already on line 1" in transcript


def test_saved_program_survives_a_restart(tmp_path):
    nv = str(tmp_path / "cmos.bin")
    first, _ = run(["EDIT PICK", "FOR I = 1 TO 3", "10 MOVE PICK", "NEXT I", "E"], nv)
    assert "PICK saved: 3 lines" in first
    second, m = run(["FDIR", "EDIT PICK", "L", "Q"], nv)
    assert "CMOS store: kept, 1 program" in second
    assert re.search(r"PICK\s+3 lines\s+\d+ bytes", second)
    assert "  1  FOR I = 1 TO 3\n  2  10 MOVE PICK\n  3  NEXT I\n" in second
    assert icode.dump(m.main, "PICK")[0]["bytes"] == "09 08 F0 00 00 01 00 03 00"


def test_quit_discards_and_fdel_removes(tmp_path):
    nv = str(tmp_path / "cmos.bin")
    run(["EDIT PICK", "OPEN", "E", "EDIT PLACE", "CLOSE", "E"], nv)
    t, m = run(["EDIT PICK", "CLOSE", "STOP", "Q", "EDIT PICK", "L", "Q"], nv)
    assert "Quit: PICK left as it was" in t
    assert t.split("EDIT PICK\n")[2].count("\n  1  OPEN\n") == 1 and "  2  " not in t.split("EDIT PICK\n")[2]
    t, m = run(["FDEL PICK", "FDIR", "FDEL PICK"], nv)
    assert "PICK deleted" in t and "? FDEL: no program PICK" in t
    fdir = t.split("> FDIR\n")[1]
    assert "PLACE" in fdir and "PICK" not in fdir.split(">")[0]
    assert icode.dump(m.main, "PLACE")[0]["bytes"] == "04 01 F0 00"   # compacted, intact


def test_initial_asks_and_clears_only_after_y(tmp_path):
    nv = str(tmp_path / "cmos.bin")
    run(["EDIT PICK", "OPEN", "E", "LSET HOME = 400, 0, 0, 0", "SPEED 30"], nv)
    t, _ = run(["INITIAL", "N", "FDIR"], nv)
    assert "INITIAL cancelled: nothing erased" in t and "PICK" in t.split("> FDIR")[1]
    t, _ = run(["INITIAL", "Y", "FDIR", "LDIR", "SPEED"], nv)
    assert "INITIAL: store erased, default limits restored" in t
    after = t.split("> FDIR")[1]
    assert "no programs" in after and "no locations" in after and "SPEED 100 %" in after


def test_editor_delete_insert_list():
    t, m = run(["EDIT ED", "OPEN", "CLOSE", "STOP", "D 2", "I 1", "READY", "L", "L 2,3", "D 5", "E"])
    assert "  1  READY\n  2  OPEN\n  3  STOP\n" in t
    assert "? D n[,m]: lines 1..3" in t
    assert [d["source"] for d in icode.dump(m.main, "ED")] == ["READY", "OPEN", "STOP"]


def test_monitor_location_and_limit_commands():
    t, _ = run(["LSET PICK = 300.5, -100, 50, 90", "LSET FAR = 900, 0, 0, 0", "LSET BAD = 300, 0, 250, 0",
                "LSET P1 = 300, 0, 0, 0", "LDIR", "LDELETE PICK", "LDIR", "LDELETE PICK",
                "LLIMIT 1, -90", "ULIMIT 3, 150.5", "ULIMIT 1, -100", "LLIMIT 5, 0", "LLIMIT 2, -200",
                "SPEED 0", "SPEED 40", "SPEED"])
    assert "PICK set" in t
    assert "PICK  X  300.50 mm  Y -100.00 mm  Z   50.00 mm  R   90.00 deg" in t
    assert "? LSET: x, y out of reach" in t
    assert "? LSET: z is the quill's travel, 0..200 mm" in t
    assert "? LSET loc = x, y, z, r: a name is letters only: no digits" in t
    assert "PICK deleted" in t and "? LDELETE: no location PICK" in t
    assert "1 J1  lower  -90.00 deg  upper  120.00 deg" in t
    assert "3 Z   lower    0.00 mm  upper  150.50 mm" in t
    assert "? ULIMIT: the lower limit must stay below the upper" in t
    assert "? LLIMIT axis, value: axis is 1..4" in t
    assert "? LLIMIT: beyond the axis' mechanical range (-145.00..145.00)" in t
    assert "? SPEED n: n is 1..100" in t and t.count("SPEED 40 %") == 2


def test_commands_that_need_the_servo_system_say_so():
    t, _ = run(["HERE P", "TEACH", "ZERO-RETURN", "EDIT T", "T PICK", "TS PICK", "Q"])
    assert "? HERE: the arm is not homed (ZERO-RETURN first)" in t
    assert "? ZERO-RETURN: no servo board (it did not answer at power-on)" in t
    assert "? TEACH: the arm is not homed (ZERO-RETURN first)" in t
    assert "? T: the arm is not homed (ZERO-RETURN first)" in t
    assert "? TS: the arm is not homed (ZERO-RETURN first)" in t


def test_icode_command_prints_a_decoded_table(tmp_path):
    import subprocess
    import sys
    nv = str(tmp_path / "cmos.bin")
    run(["EDIT PICK", "FOR I = 1 TO 10", "10 MOVE PICK", "E"], nv)
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "icode", "PICK", "--nvram", nv],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "09 08 F0 00 00 01 00 0A 00" in r.stdout and re.search(r"FOR\s+I 1 10", r.stdout)
    assert re.search(r"10 MOVE\s+PICK", r.stdout)


def test_ldelete_frees_the_slot_unless_a_stored_program_names_it():
    """50 LSET + 50 LDELETE used to leave the table full: the slot is free
    again once no stored program names the location (MCOM-20's sweep)."""
    names = [f"L{chr(65 + k // 26)}{chr(65 + k % 26)}" for k in range(50)]
    lines = [f"LSET {n} = 500, 300, 50, 0" for n in names] + [f"LDELETE {n}" for n in names]
    t, m = run(lines + ["LSET NEW = 400, 0, 50, 0", "LDIR"])
    assert "table is full" not in t and "NEW set" in t
    assert [e["name"] for e in icode.locations(icode.store_bytes(m.main))] == ["NEW"]
    # A location a stored program names keeps its slot, listed as not set;
    # once the program goes, so does the name.
    t, m = run(["LSET A = 500, 300, 50, 0", "EDIT P", "MOVE A", "E", "LDELETE A", "LDIR", "FDEL P", "LDIR"])
    first = t.split("> LDIR")[1]
    assert "A     (named in a program, not yet set)" in first
    assert "no locations" in t.split("> LDIR")[2]


def test_names_of_discarded_lines_and_deleted_programs_are_freed():
    t, m = run(["EDIT R", "SETI ZZ = 1", "MOVE QQ", "Q", "EDIT S", "SETI KK = 2", "E", "FDEL S"])
    store = icode.store_bytes(m.main)
    assert icode.variables(store) == [] and icode.locations(store) == []
    t, m = run(["EDIT S", "SETI KK = 2", "MOVE QQ", "E"])
    store = icode.store_bytes(m.main)
    assert [v["name"] for v in icode.variables(store)] == ["KK"]
    assert [v["name"] for v in icode.locations(store)] == ["QQ"]


def test_ldir_shows_the_joints_beside_the_pose():
    t, _ = run(["LSET C = 400, 0, 50, 0", "LDIR"])
    row = next(r for r in t.splitlines() if r.startswith("C ") and "J1" in r)
    j = re.search(r"J1\s+(-?[\d.]+) deg\s+J2\s+(-?[\d.]+) deg\s+Z\s+(-?[\d.]+) mm\s+J4\s+(-?[\d.]+) deg", row)
    assert j, row
    import math
    j2 = math.degrees(math.acos((400 ** 2 - 450 ** 2 - 400 ** 2) / (2 * 450 * 400)))
    assert abs(float(j.group(2)) - j2) < 0.05                         # the right-handed elbow
    j1 = -math.degrees(math.atan2(400 * math.sin(math.radians(j2)), 450 + 400 * math.cos(math.radians(j2))))
    assert abs(float(j.group(1)) - j1) < 0.05
    assert abs(float(j.group(1)) + float(j.group(2)) + float(j.group(4))) < 0.05   # roll 0


def test_a_deleted_lines_label_is_freed_at_e_unless_a_record_names_it():
    t, m = run(["EDIT P", "100 SIGNAL 1", "200 SIGNAL 2", "300 SIGNAL 3", "GOTO 300", "D 1", "D 1", "E"])
    img = icode.programs(icode.store_bytes(m.main))["P"]
    assert sorted(n for n in icode.label_table(img) if n != 0xFFFF) == [300]   # 100, 200 gone; 300 kept


def test_a_for_line_quit_or_deleted_leaves_its_variable_s_value():
    """Issue 27: typing FOR K cleared K's stored value even when the edit was
    quit with Q or the program deleted; the clearing now takes effect as the
    program runs (docs/language.md)."""
    transcript, m = run(["EDIT P", "10 SETI K = 7", "E", "RUN P",
                         "EDIT Q", "10 FOR K = 1 TO 3", "20 NEXT K", "Q",
                         "EDIT R", "10 FOR K = 1 TO 3", "20 NEXT K", "E", "FDEL R",
                         "EDIT S", "10 SETI J = K", "E", "RUN S"])
    values = {v["name"]: v["value"] for v in icode.variables(icode.store_bytes(m.main))}
    assert values["K"] == 7 and values["J"] == 7, transcript[-600:]
    assert "RUN S: done" in transcript and "no value yet" not in transcript


def test_a_for_program_run_clears_its_variable_first_as_the_paper_says():
    transcript, m = run(["EDIT P", "10 SETI K = 7", "E", "RUN P",
                         "EDIT R", "10 SETI J = K", "20 FOR K = 1 TO 2", "30 NEXT K", "E", "RUN R"])
    assert "? line 1: no value yet in variable K" in transcript, transcript[-400:]
