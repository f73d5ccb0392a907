"""ROM lint: the committed image is clean; 186/386/8087 code is caught."""
from scara86.emulator.romimage import load
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM, make_rom
from scara86.tools.lint import lint_image


def test_committed_image_lints_clean():
    findings, count = lint_image(load(str(MAIN_ROM)), SymbolMap.beside(str(MAIN_ROM)))
    assert findings == []
    assert count > 500                     # it really walked the firmware


def test_instructions_an_8086_lacks_are_reported():
    code = bytes([
        0x66, 0x89, 0xC0,        # mov eax, eax      (operand-size prefix)
        0x6A, 0x05,              # push 5            (80186)
        0xC1, 0xE0, 0x03,        # shl ax, 3         (80186)
        0x0F, 0xB6, 0xC0,        # movzx ax, al      (386 two-byte opcode)
        0xD9, 0xC0,              # fld st0           (8087)
        0x54,                    # push sp           (runs differently)
        0xF4, 0xEB, 0xFD,        # hlt; jmp back to it
    ])
    findings, _ = lint_image(make_rom(code))
    got = [(f.offset, f.severity) for f in findings]
    assert got == [(0, "error"), (3, "error"), (5, "error"), (8, "error"), (11, "error"), (13, "warning")]
    assert "F000:0000" in str(findings[0]) and "operand-size" in str(findings[0])


def test_lint_follows_branches_and_calls():
    # JMP to 10h; at 10h CALL 20h; HLT.  At 20h: 186 PUSHA; RET.
    img = bytearray(make_rom(bytes([0xEB, 0x0E])))
    img[0x10:0x16] = bytes([0xE8, 0x0D, 0x00, 0xF4, 0xEB, 0xFD])
    img[0x20:0x22] = bytes([0x60, 0xC3])
    findings, _ = lint_image(bytes(img))
    assert [f.offset for f in findings] == [0x20]
