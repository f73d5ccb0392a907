"""asm85: syntax, expressions, directives, errors, outputs, and a routine
whose T-states match a hand count from the data sheet."""
import json
import subprocess
import sys

import pytest

from scara86.emulator.cpu.i8085 import I8085
from scara86.emulator.cpu.i8085_ops import OPS
from tests.conftest import ROOT
from scara86.tools.asm85 import AsmError, assemble


def code(src):
    r = assemble(src)
    return r.image()


def test_every_opcode_assembles_from_its_mnemonic():
    for op in OPS:
        text = op.mnemonic.replace("d16", "1234H").replace("a16", "1234H")
        text = text.replace("d8", "56H").replace("p8", "56H")
        img = code(f" {text}")
        assert img[0] == op.code, op.mnemonic
        assert len(img) == op.size
        if op.size == 3:
            assert img[1:] == b"\x34\x12"
        elif op.size == 2:
            assert img[1] == 0x56


def test_numbers_and_expressions():
    src = """
    ORG 10H
X   EQU 0FFH - 1010B - 17O + 'A' - 100
    DB X, HIGH 1234H, LOW(1234H), 7 * 3 / 2, -1, (2 + 3) * 4, 'a'
    DW $, X + 1
"""
    r = assemble(src)
    assert r.symbols["X"] == 255 - 10 - 15 + 65 - 100
    assert r.image() == bytes([0xC3, 0x12, 0x34, 10, 0xFF, 20, 0x61]) + \
        (0x17).to_bytes(2, "little") + (0xC4).to_bytes(2, "little")


def test_labels_forward_references_set_and_ds():
    r = assemble("""
        ORG 2000H
START:  JMP LATER
N       SET 1
        DB N
N       SET N + 1
        DB N
BUF:    DS 3
LATER:  LXI H,BUF
        END
        DB 99      ; after END: ignored
""")
    assert r.symbols["LATER"] == 0x2000 + 3 + 2 + 3
    img = r.image()
    assert img[:3] == bytes([0xC3, 0x08, 0x20]) and img[3:5] == b"\x01\x02"
    assert img[8:11] == bytes([0x21, 0x05, 0x20]) and len(img) == 11


def test_strings_in_db():
    assert code(" DB 'it''s', 0") == b"it's\x00"
    assert code(" DB 'a;b'  ; a comment") == b"a;b"


def test_rst_and_register_pairs():
    assert code(" RST 5\n PUSH PSW\n POP B\n LXI SP,0") == bytes([0xEF, 0xF5, 0xC1, 0x31, 0, 0])


@pytest.mark.parametrize("src,message", [
    (" FOO A", "1: error: unknown mnemonic FOO"),
    (" MOV A", "operands do not fit"),
    (" MVI A,300", "does not fit in a byte"),
    (" JMP NOWHERE", "undefined symbol NOWHERE"),
    ("X: NOP\nX: NOP", "2: error: X is defined twice"),
    (" RST 9", "must be 0-7"),
    (" DB 1 +", "missing operand"),
    (" LXI H,(1", "missing ')'"),
    (" ORG 10H\n NOP\n ORG 10H\n NOP", "overlaps code already at 0010h"),
    ("X EQU 1\nX SET 2", "SET cannot change it"),
    (" MVI A,12G", "unexpected"),
    ("X EQU NOPE + 1", "undefined symbol NOPE"),
])
def test_errors_name_line_and_problem(src, message):
    with pytest.raises(AsmError) as e:
        assemble(src, "prog.asm")
    assert message in str(e.value) and "prog.asm:" in str(e.value)


def test_command_line_outputs(tmp_path):
    src = tmp_path / "p.asm"
    src.write_text(" ORG 0\nGO: MVI A,1\n JNZ GO\n INCLUDE 'inc.asm'\n")
    (tmp_path / "inc.asm").write_text("EXTRA: HLT\n")
    out = tmp_path / "p.bin"
    r = subprocess.run([sys.executable, "-m", "scara86.tools.asm85", str(src), "-o", str(out), "--hex",
                        str(tmp_path / "p.hex"), "--lst", str(tmp_path / "p.lst"), "--map",
                        str(tmp_path / "p.map.json"), "--size", "16"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == bytes([0x3E, 1, 0xC2, 0, 0, 0x76]) + b"\0" * 10     # padded with 00h
    r = subprocess.run([sys.executable, "-m", "scara86.tools.asm85", str(src), "-o", str(out), "--size", "16",
                        "--fill", "0xFF"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0 and out.read_bytes()[6:] == b"\xff" * 10                  # an EPROM's
    lst = (tmp_path / "p.lst").read_text()
    assert "0002  C2 00 00      7/10" in lst and "EXTRA" in lst
    assert json.loads((tmp_path / "p.map.json").read_text())["symbols"]["EXTRA"]["addr"] == "0005"
    assert (tmp_path / "p.hex").read_text().startswith(":06000000")


def test_command_line_error_exit(tmp_path):
    src = tmp_path / "bad.asm"
    src.write_text(" NOP\n MOV Q,A\n")
    r = subprocess.run([sys.executable, "-m", "scara86.tools.asm85", str(src), "-o", str(tmp_path / "x")],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 1 and "bad.asm:2: error:" in r.stderr


def run_mul16(bc, de):
    r = assemble(f"""
        ORG 0
        LXI SP,8000H
        LXI B,{bc}
        LXI D,{de}
CALLAT: CALL MUL16
DONE:   HLT
        INCLUDE 'mul16.asm'
""", str(ROOT / "firmware" / "servo" / "main.asm"))
    c = I8085()
    c.write_memory(0, r.image(base=0))
    while c.pc != r.symbols["CALLAT"]:
        c.step()
    t0 = c.t
    while c.pc != r.symbols["DONE"]:
        c.step()
    return c.h << 8 | c.l, c.t - t0


@pytest.mark.parametrize("bc,de", [(0x1234, 0x00FF), (3, 5), (0xFFFF, 0xFFFF), (1000, 0)])
def test_mul16_t_states_match_the_hand_count(bc, de):
    product, t = run_mul16(bc, de)
    assert product == (bc * de) & 0xFFFF
    k = bin(de).count("1")
    # CALL 18; LXI 10; MVI 7; per bit: DAD 10, XCHG 4, DAD 10, XCHG 4, JNC 10 (no add)
    # or JNC 7 + DAD B 10 (add), DCR 4, JNZ 10 (7 the last time); RET 10.
    assert t == 18 + 10 + 7 + 16 * 52 + 7 * k - 3 + 10


def test_macros_expand_with_arguments_and_local_labels():
    r = assemble("""
PUT     MACRO   ADDR, VAL
        MVI     A,VAL
        STA     ADDR
L@@:    DCR     A
        JNZ     L@@
        ENDM
TWICE   MACRO   X
        PUT     X, 1
        PUT     X + 1, 2
        ENDM
        ORG     0
        TWICE   1000H
        HLT
""")
    img = r.image()
    assert img[:5] == bytes([0x3E, 1, 0x32, 0x00, 0x10])
    assert img[9:14] == bytes([0x3E, 2, 0x32, 0x01, 0x10])
    # each expansion has its own L@@, the nested ones included
    jumps = [img[7] | img[8] << 8, img[16] | img[17] << 8]
    assert jumps == [5, 14] and img[-1] == 0x76


@pytest.mark.parametrize("src,message", [
    ("M MACRO A\n NOP\n", "has no ENDM"),
    ("M MACRO A\n NOP\n ENDM\n M 1, 2", "takes 1 argument(s), got 2"),
    (" REPT N\n NOP\n ENDM\nN EQU 2", "REPT N: undefined symbol N"),
    (" IRP X, 1, 2\n DB X\n ENDM", "the list goes in <...>"),
    (" NOP\n ENDM", "ENDM without MACRO"),
    (" LOCAL A", "LOCAL outside a macro"),
    (" REPT 2\n NOP\n", "REPT has no ENDM"),
])
def test_macro_errors(src, message):
    with pytest.raises(AsmError) as e:
        assemble(src, "m.asm")
    assert message in str(e.value)


def test_the_asm80_operators_with_their_precedence():
    from scara86.tools.asm85 import evaluate
    cases = {"5 AND 3": 1, "1 SHL 4": 16, "25 MOD 8": 1, "NOT 0": 0xFFFF, "3 EQ 3": 0xFFFF, "2 LT 1": 0,
             "1 + 2 SHL 3": 17,                  # SHL binds as * does
             "1 OR 2 AND 0": 1,                  # AND before OR
             "NOT 1 AND 3": 2,                   # NOT before AND
             "5 GT 3 AND 1": 1,                  # relations before the logic operators
             "(1 OR 2) * 2": 6, "HIGH(1234H SHR 4)": 1, "0F0H XOR 0FFH": 0x0F, "4 NE 4": 0, "4 GE 4": 0xFFFF}
    for text, value in cases.items():
        assert evaluate(text, {}) == value, text
    # A sign ranks with binary + and -: it takes the product after it.
    assert evaluate("(-7/2) AND 0FFH", {}) == 0xFD                 # -(7/2) = FFFDh
    assert evaluate("-1 SHR 1", {}) & 0xFFFF == 0                  # -(1 SHR 1)
    assert evaluate("5+(-30*-2)", {}) == ord("A")                   # the Intel manual's example
    assert evaluate("(0-7)/2", {}) == 0x7FFC                       # 16-bit unsigned: FFF9h / 2
    from scara86.tools.asm85 import assemble
    img = assemble("        DB (2 LE 3) AND 7, 100 MOD 7, LOW (-7/2)\n").image(size=3, base=0)
    assert img == bytes([0x07, 0x02, 0xFD])


def test_asm80_and_m80_forms_labels_without_colons_defl_ds_fill_and_listing_directives():
    from scara86.tools.asm85 import AsmError, assemble
    src = """
        TITLE   'a classic source'
        .8085
        ASEG
        ORG     0
        LXI     H,WELCOM
        LDA     COUNT
WELCOM  DB      'HI', 0
COUNT   DW      1234H
GAP     DS      3, 0AAH
SPACE   DS      2
N       DEFL    1
N       DEFL    N + 1
        DB      N
        END
"""
    img = assemble(src).image(size=17, base=0)
    assert img[:6] == bytes([0x21, 0x06, 0x00, 0x3A, 0x09, 0x00])     # WELCOM at 6, COUNT at 9
    assert img[6:9] == b"HI\0" and img[9:11] == bytes([0x34, 0x12])
    assert img[11:14] == bytes([0xAA] * 3)                           # DS n, fill
    assert img[14:16] == b"\0\0"                                      # DS n alone: 00h, as ASM80 and M80 leave it
    assert assemble(src).image(size=17, base=0, fill=0xFF)[14:16] == b"\xff\xff"     # or the image's fill
    assert img[16] == 2                                              # DEFL: redefinable, as SET
    import pytest
    with pytest.raises(AsmError, match="ERROR 'not for this board'"):
        assemble("        ERROR   'not for this board'\n")


def test_conditional_assembly_if_else_endif():
    from scara86.tools.asm85 import AsmError, assemble
    src = """
FAST    EQU     1
        IF      FAST
        MVI     A,1
        IF      FAST EQ 2
        MVI     A,2
        ELSE
        MVI     A,3
        ENDIF
        ELSE
SLOW:   MVI     A,4
        ENDIF
        HLT
"""
    r = assemble(src)
    assert r.image(size=5, base=0) == bytes([0x3E, 1, 0x3E, 3, 0x76]) and "SLOW" not in r.symbols
    import pytest
    with pytest.raises(AsmError, match="IF without ENDIF"):
        assemble("        IF 1\n        NOP\n")
    with pytest.raises(AsmError, match="ENDIF without IF"):
        assemble("        ENDIF\n")
    with pytest.raises(AsmError, match="must be defined above"):
        assemble("        IF LATER\n        ENDIF\nLATER   EQU 1\n")


def test_repeat_blocks_local_names_concatenation_and_argument_groups():
    from scara86.tools.asm85 import assemble
    src = """
COUNT   EQU     3
        ORG     0
        REPT    COUNT           ; three NOPs
        NOP
        ENDM
        IRP     R, <B, C, D>    ; INR B / INR C / INR D
        INR     R
        ENDM
        IRPC    CH, XYZ
        DB      '&CH'
        ENDM
LOAD    MACRO   REG, VALUES, LAST
        LOCAL   LOOP, DONE
LOOP:   MVI     REG, 1
        IRP     V, <VALUES>
        DB      V
        ENDM
        IF      NUL LAST
        JMP     LOOP
        ELSE
        JMP     DONE
        ENDIF
DONE:   NOP
L&REG&X: DB     LAST+0
        DB      'REG'           ; (in a string, only &REG is the parameter)
        ENDM
        LOAD    A, <10, 20>
        LOAD    B, <30>, 7
        REPT    2
        REPT    2
        DB      COUNT SHL 1
        ENDM
        ENDM
"""
    r = assemble(src)
    img = r.image()
    assert img[:9] == bytes([0, 0, 0, 0x04, 0x0C, 0x14]) + b"XYZ"
    # first LOAD at 9: MVI A,1 (2), DB 10,20, JMP LOOP (its own), NOP, LAX: DB 0
    first = bytes([0x3E, 1, 10, 20, 0xC3, 9, 0, 0x00, 0]) + b"REG"
    # second at 21: MVI B,1, DB 30, JMP DONE (this expansion's), NOP, LBX: DB 7
    second = bytes([0x06, 1, 30, 0xC3, 27, 0, 0x00, 7]) + b"REG"
    assert img[9:21] == first and img[21:32] == second
    assert img[32:] == bytes([6, 6, 6, 6])
    assert r.symbols["LAX"] == 17 and r.symbols["LBX"] == 28
    # LOCAL names are the expansions' own: no clash, no leak of LOOP or DONE
    assert "LOOP" not in r.symbols and "DONE" not in r.symbols
    assert len([n for n in r.symbols if n.startswith("??")]) == 4


def test_a_label_on_a_rept_or_irp_line_is_defined_at_its_address():
    r = assemble("""
        NOP
ROWS:   REPT 2
        INX H
        ENDM
LIST:   IRP R, <B, C>
        INR R
        ENDM
CHARS:  IRPC CH, AB
        DB '&CH'
        ENDM
        JMP ROWS
""")
    assert (r.symbols["ROWS"], r.symbols["LIST"], r.symbols["CHARS"]) == (1, 3, 5)      # as M80 defines them
    assert r.image()[-3:] == bytes([0xC3, 1, 0])


def test_a_trailing_ds_is_part_of_the_image():
    r = assemble(" ORG 100H\n NOP\nBUF: DS 5\n")
    assert (r.origin, r.end) == (0x100, 0x106)
    assert r.image() == b"\0" * 6                     # NOP, then the 5 bytes of BUF (00h: the fill)
    assert r.image(fill=0xFF) == b"\0" + b"\xff" * 5
    assert r.data == [(0x101, 5)]


def test_each_error_is_said_once_in_line_order():
    with pytest.raises(AsmError) as e:
        # line 1 fails in pass 1 (unknown), line 3 in reading (ENDM alone),
        # line 4 in pass 2 (undefined): said as 1, 3, 4, each once
        assemble(" FOO 1\n NOP\n ENDM\n JMP NOWHERE\n MOV Q,A\n")
    lines = [m.split(": error:")[0] for m in e.value.errors]
    assert lines == ["<source>:1", "<source>:3", "<source>:4", "<source>:5"], e.value.errors
