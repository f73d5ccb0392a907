"""What Unicorn (a 386 in real mode) computes, against a real 8086.

Each sst8086 vector runs one instruction on the emulator's 8086 core;
registers, flags (masked per metadata.json) and memory must match the
silicon's, except for the opcodes listed in KNOWN_DIFFERENCES -- the same
list docs/timing.md publishes.  The forms the CPU carries out itself
(emulator/cpu/sem8086.py: the aliases, POP CS, ESC, PUSH SP, POPF/IRET's
FLAGS, SETMO) are held to silicon here like every other.  A listed opcode must really differ (so the
list stays honest), and every other one must match all 50 vectors.
"""
from scara86.emulator.board import Region
from scara86.emulator.clock import Clock, Domain
from scara86.emulator.cpu.i8086 import I8086

# Every form whose 386 result is not the 8086's is carried out by the CPU
# itself (sem8086): nothing is left to list.  A form found to differ goes
# here with what differs -- and into docs/timing.md -- until it is fixed.
KNOWN_DIFFERENCES: dict = {}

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
