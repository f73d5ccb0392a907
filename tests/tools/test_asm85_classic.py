"""asm85 on a whole program written as the classic CP/M CPU tests are
(testdata/asm85/cpucheck.mac: TITLE/ASEG headers, labels without colons,
DEFL, IF/ELSE/ENDIF with ERROR, macros with LOCAL, &, <...> groups, NUL,
REPT, IRP, IRPC, DS n,fill, the ASM80 operators).  Oracles: the program
checks itself, run under a CP/M stub on the project's 8085 core and on the
`z80` package's 8080 (an independent core); and the image is the one
committed beside it (cpucheck.com), byte for byte."""
import z80

from scara86.emulator.cpu.i8085 import I8085
from tests.conftest import ROOT
from scara86.tools.asm85 import assemble

SOURCE = ROOT / "testdata" / "asm85" / "cpucheck.mac"
IMAGE = ROOT / "testdata" / "asm85" / "cpucheck.com"
BDOS, TPA = 5, 0x100


def cpm(mem, regs, step, limit=100_000) -> str:
    """Run a .COM under a CP/M stub: BDOS 2 and 9 print, JMP 0 ends it.
    `mem`: the memory; `regs()`: the core's (pc, sp, c, d, e) attributes
    as an object; `step()`: one instruction."""
    out = []
    for _ in range(limit):
        cpu = regs()
        if cpu.pc == 0:
            return "".join(out)
        if cpu.pc == BDOS:
            if cpu.c == 9:
                at = cpu.d << 8 | cpu.e
                while mem[at] != ord("$"):
                    out.append(chr(mem[at]))
                    at += 1
            elif cpu.c == 2:
                out.append(chr(cpu.e))
            cpu.pc = mem[cpu.sp] | mem[cpu.sp + 1] << 8            # RET
            cpu.sp += 2
            continue
        step()
    return "".join(out) + " (still running)"


def on_8085(image: bytes) -> str:
    c = I8085()
    c.write_memory(TPA, image)
    c.pc = TPA
    return cpm(c.mem, lambda: c, c.step)


def on_8080(image: bytes) -> str:
    m = z80.I8080Machine()
    m.set_memory_block(TPA, image)
    m.pc = TPA

    def step():
        m.ticks_to_stop = 1
        m.run()
    return cpm(m.memory, lambda: m, step)


def build():
    return assemble(SOURCE.read_text(encoding="latin-1"), str(SOURCE))


def test_the_classic_style_program_assembles_to_its_committed_image():
    r = build()
    assert r.image(base=TPA) == IMAGE.read_bytes()


def test_it_passes_its_own_checks_on_both_cores():
    image = build().image(base=TPA)
    assert on_8085(image) == on_8080(image) == "CPUCHECK PASSED\r\n"


def test_a_wrong_byte_is_caught_by_the_check_it_breaks():
    # The oracle is live: change check 12's expected value (CPI 7) and the
    # program names check 12.
    r = build()
    image = bytearray(r.image(base=TPA))
    at = r.symbols["T12"] - TPA
    cpi = image.index(bytes([0xFE, 7]), at)
    image[cpi + 1] = 8
    assert on_8085(bytes(image)) == on_8080(bytes(image)) == "CPUCHECK FAILED AT CHECK 12"


def test_what_the_forms_made():
    r = build()
    sym, img = r.symbols, r.image(base=TPA)

    def at(name, n):
        return img[sym[name] - TPA:sym[name] - TPA + n]
    assert all(f"T{n}" in sym for n in range(1, 39))                 # T&N: one label per check
    assert sum(1 for s in sym if s.startswith("??")) > 38             # LOCAL labels, each its own
    assert at("SQUARE", 8) == bytes(n * n for n in range(8))         # REPT with DEFL
    assert at("PRIMES", 5) == bytes([2, 3, 5, 7, 11])                # IRP
    assert at("NAME", 5) == b"SCARA"                                 # IRPC and '&CH'
    assert at("FILLED", 4) == b"\xe5" * 4                            # DS n, fill
    assert len(img) == sym["STACK"] - TPA                            # trailing DS: in the image, as M80's
    assert sym["CHATTY"] == 0xFFFF and sym["FALSE"] == 0             # DEFL again; NOT
    assert sym["STACK"] - sym["SCRATCH"] == 2 + 32                   # 16 SHL 1
