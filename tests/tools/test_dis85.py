"""dis85, the inverse of asm85: the servo ROM disassembled and assembled
again is the same image, byte for byte; its symbol map names the places."""
from tests.conftest import MAIN_ROM
from tests.tools.test_cli import scara86
from scara86.tools.asm85 import assemble
from scara86.tools.dis85 import disassemble, load_symbols

SERVO_ROM = MAIN_ROM.with_name("servo.rom")
SERVO_MAP = MAIN_ROM.with_name("servo.map.json")


def test_the_servo_rom_comes_back_byte_for_byte_with_and_without_its_map():
    img = SERVO_ROM.read_bytes()
    for symbols in (load_symbols(str(SERVO_MAP)), None):
        src = disassemble(img, symbols)
        assert assemble(src).image(size=len(img), base=0) == img


def test_the_map_gives_labels_and_names():
    src = disassemble(SERVO_ROM.read_bytes(), load_symbols(str(SERVO_MAP)))
    lines = src.splitlines()
    assert "TICK:" in lines and "START:" in lines
    assert any(line.split(";")[0].split() == ["JMP", "TICK"] and "; 003C" in line for line in lines)   # RST 7.5
    assert any(line.startswith("        DS      ") and "erased" in line for line in lines)        # the unused EPROM


def test_every_opcode_and_a_cut_instruction(tmp_path):
    # every opcode at an instruction's start (each with two zero bytes: its
    # operands, or NOPs), then a JMP cut short by the image's end
    img = b"".join(bytes([op, 0, 0]) for op in range(256)) + bytes([0xC3, 0x34])
    src = disassemble(img)
    assert assemble(src).image(size=len(img), base=0) == img
    assert "DB      0C3H, 34H" in src
    for word in ("ARHL", "DSUB", "RDEL", "LDHI", "LDSI", "RSTV", "SHLX", "LHLX", "JNK", "JK", "RIM", "SIM"):
        assert f"        {word}" in src, word


def test_the_command_line(tmp_path):
    out = tmp_path / "servo.asm"
    r = scara86("dis85", str(SERVO_ROM), "--map", str(SERVO_MAP), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "TICK:" in out.read_text()
    assert scara86("dis85", "--help").returncode == 0
    r = scara86("dis85", str(tmp_path))
    assert r.returncode == 2 and "is a directory" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "bad.json").write_text("[1, 2]")
    r = scara86("dis85", str(SERVO_ROM), "--map", str(tmp_path / "bad.json"))
    assert r.returncode == 2 and "not an asm85 symbol map" in r.stderr and "Traceback" not in r.stderr


def test_data_the_map_names_is_written_as_data_and_comes_back(tmp_path):
    from scara86.tools.dis85 import load_map
    src = tmp_path / "hi.asm"
    src.write_text("""        ORG 0
        LXI H, WELCOM
        CALL SHOW
        HLT
WELCOM  DB 'HI', 0
TABLE:  DW 0C3C3H, 1234H
SHOW:   MOV A, M
        RET
""")
    img, mp = tmp_path / "hi.bin", tmp_path / "hi.map.json"
    r = scara86("asm85", str(src), "-o", str(img), "--map", str(mp))
    assert r.returncode == 0, r.stderr
    symbols, data = load_map(str(mp))
    assert data == [(7, 7)]                                       # 'HI',0 and the two words
    text = disassemble(img.read_bytes(), symbols, 0, data)
    assert "WELCOM:" in text.splitlines() and "TABLE:" in text.splitlines()
    assert any(line.split(";")[0].split() == ["DB", "'HI',", "00H"] for line in text.splitlines())
    assert "JMP" not in text                    # C3 C3 in the table is not a jump
    assert assemble(text).image() == img.read_bytes()
    # without the map's spans the same bytes are decoded as code
    assert "JMP" in disassemble(img.read_bytes(), symbols, 0)
