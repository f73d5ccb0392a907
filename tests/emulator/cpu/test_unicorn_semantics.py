"""What Unicorn (a 386 in real mode) computes, against a real 8086.

Each sst8086 vector runs one instruction on the emulator's 8086 core;
registers, flags (masked per metadata.json) and memory must match the
silicon's, except for the opcodes listed in KNOWN_DIFFERENCES -- the same
list docs/timing.md publishes.  A listed opcode must really differ (so the
list stays honest), and every other one must match all 50 vectors.
"""
from emulator.board import Region
from emulator.clock import Clock, Domain
from emulator.cpu.i8086 import I8086

KNOWN_DIFFERENCES = {
    "3F": "AAS: the 386 adjusts AH differently when AL's low nibble > 9",
    "54": "PUSH SP: an 8086 pushes SP after the decrement",
    "FF.6": "PUSH SP (FF /6 form): as 54h",
    **{f"{op:02X}": "60h-6Fh: Jcc aliases on the 8086, 80186 instructions on a 386" for op in range(0x60, 0x70)},
    "8C": "MOV r/m,Sreg with reg field 4-7: the 8086 decodes 2 bits (alias), the 386 FS/GS/#UD",
    "8E": "MOV Sreg,r/m with reg field 4-7: as 8Ch",
    "9D": "POPF: an 8086's FLAGS bits 12-15 always read 1",
    "CF": "IRET: as POPF",
    "C0": "C0h: RET imm16 alias on the 8086, shift by immediate on a 386",
    "C1": "C1h: RET alias on the 8086, shift by immediate on a 386",
    "C8": "C8h: RETF imm16 alias on the 8086, ENTER on a 386",
    "C9": "C9h: RETF alias on the 8086, LEAVE on a 386",
    "C6": "C6h /1-/7: the 8086 ignores the reg field, the 386 raises #UD",
    "C7": "C7h /1-/7: as C6h",
    "D0.5": "SHR r/m8,1: the 386's OF differs for one operand pattern",
    **{k: "D0h-D3h /6: undocumented SETMO/SETMOC on the 8086, SAL on a 386" for k in ("D0.6", "D1.6", "D2.6", "D3.6")},
    **{k: "shift/rotate by CL: the 386 masks the count to 5 bits, the 8086 does not; undefined flags differ"
       for k in ("D2.0", "D2.2", "D2.3", "D2.4", "D2.5", "D2.7", "D3.2", "D3.3", "D3.4", "D3.5", "D3.7")},
    **{k: "ESC (8087 escape): the 8086 only reads the operand; Unicorn runs x87 instructions"
       for k in ("D9", "DA", "DB", "DD", "DE", "DF")},
    "F6.1": "F6h /1: TEST alias on the 8086, #UD on a 386",
    "F7.1": "F7h /1: as F6h /1",
    "F6.6": "DIV r/m8 divide error: the pushed FLAGS image holds the 386's undefined arithmetic flags",
    "F6.7": "IDIV r/m8: the 8086 faults on a quotient of -128; pushed FLAGS differ on a divide error",
    "F7.6": "DIV r/m16 divide error: as F6h /6",
    "F7.7": "IDIV r/m16: as F6h /7",
    "FF.7": "FF /7: PUSH alias on the 8086, #UD on a 386",
}

REGS = ["ax", "bx", "cx", "dx", "cs", "ss", "ds", "es", "sp", "bp", "si", "di", "ip", "flags"]


class _NoPorts:
    def read(self, port):
        return 0xFF

    def write(self, port, value):
        pass


def _mask(meta, key):
    op, _, reg = key.partition(".")
    m = meta.get(op, {})
    if reg:
        m = m.get("reg", {}).get(reg, m)
    return m.get("flags-mask", 0xFFFF)


def _run_file(tests, mask):
    """A fresh core per opcode file: Unicorn's counting mode leaves state
    behind over thousands of single steps."""
    mem = bytearray(0x100000)
    cpu = I8086(Clock(), Domain("i8086", 5_000_000), (Region("ram", 0, 0x100000, "ram"),),
                {"ram": mem}, _NoPorts())
    mismatches = 0
    for t in tests:
        ini = t["initial"]
        for a, v in ini["ram"]:
            cpu.uc.mem_write(a, bytes([v]))
        for r in REGS:
            cpu.set_reg(r, ini["regs"][r])
        cpu.stopped = None
        cpu.step()
        exp = dict(ini["regs"], **t["final"]["regs"])
        ok = all((cpu.reg(r) & (mask if r == "flags" else 0xFFFF)) ==
                 (exp[r] & (mask if r == "flags" else 0xFFFF)) for r in REGS)
        ok = ok and all(mem[a] == v for a, v in t["final"]["ram"])
        mismatches += not ok
        for a, _ in ini["ram"] + t["final"]["ram"]:
            cpu.uc.mem_write(a, b"\0")
    return mismatches


def test_unicorn_matches_the_8086_except_where_documented(sst_vectors, sst_metadata):
    unexpected, stale = [], []
    for key, tests in sst_vectors.items():
        bad = _run_file(tests, _mask(sst_metadata, key))
        if key in KNOWN_DIFFERENCES:
            if bad == 0:
                stale.append(key)
        elif bad:
            unexpected.append(f"{key} ({tests[0]['name']}): {bad} of {len(tests)} vectors differ")
    assert not unexpected, "undocumented differences:\n" + "\n".join(unexpected)
    assert not stale, f"listed as different but matching all vectors: {stale}"
