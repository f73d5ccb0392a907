"""What the 8086 core's parts share: its interrupt timings and rules, the
per-instruction marks the interrupt boundary reads, and a decoded block's
record (_Block, _Insn, _Raw).  The core: i8086.py.
"""
from __future__ import annotations

from unicorn import x86_const as U
try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None


# Interrupt response via INTR: 61 clocks (two INTA cycles, three pushes,
# two vector reads).  Source: iAPX 86/88 User's Manual, interrupt timing.
INTR_CLOCKS = 61
# NMI and the single-step trap: 50 clocks (no INTA cycles).  Source: The
# 8086 Family User's Manual (Intel 9800722-03, 1979), instruction timing,
# "INT: NMI / single step".
NMI_CLOCKS = TRAP_CLOCKS = 50
FLAG_IF, FLAG_TF = 0x0200, 0x0100

# Per-instruction marks kept for the interrupt boundary (_Block.marks):
# STI sets IF and holds INTR off for one more instruction; CLI clears IF; a
# load of a segment register (MOV sreg / POP sreg) holds off every
# interrupt for one instruction; OUT can raise INTR (an unmasked request at
# the 8259A).  Source: 8086 data sheet (Intel 231455), "Interrupts".
MARK_STI, MARK_CLI, MARK_SEG, MARK_OUT = "S", "C", "G", "O"
_SHADOW_CODES = {MARK_STI: 1, MARK_SEG: 2}      # the native hook's codes for a block's hold-off (fasthook.BSHADOW)
_SHADOWS = ("", MARK_STI, MARK_SEG)


def _mark(raw: bytes) -> str:
    op = raw[0]
    while op in (0x26, 0x2E, 0x36, 0x3E, 0xF0, 0xF2, 0xF3) and len(raw) > 1:
        raw = raw[1:]
        op = raw[0]
    if op == 0xFB:
        return MARK_STI
    if op == 0xFA:
        return MARK_CLI
    if op in (0x07, 0x0F, 0x17, 0x1F, 0x8E):
        return MARK_SEG
    if op in (0xE6, 0xE7, 0xEE, 0xEF):
        return MARK_OUT
    return "."

_REGS = {"ax": U.UC_X86_REG_AX, "bx": U.UC_X86_REG_BX, "cx": U.UC_X86_REG_CX,
         "dx": U.UC_X86_REG_DX, "sp": U.UC_X86_REG_SP, "bp": U.UC_X86_REG_BP,
         "si": U.UC_X86_REG_SI, "di": U.UC_X86_REG_DI}

# Capstone register name -> the 16-bit register it is part of.
_FAMILY = {}
for _fam, _names in (("ax", "al ah ax eax"), ("bx", "bl bh bx ebx"), ("cx", "cl ch cx ecx"),
                     ("dx", "dl dh dx edx"), ("sp", "sp esp"), ("bp", "bp ebp"),
                     ("si", "si esi"), ("di", "di edi")):
    for _n in _names.split():
        _FAMILY[_n] = _fam


TCG_BUFFER = 8 << 20           # bytes of Unicorn's translated code (see I8086.__init__)


class CPUHalt(Exception):
    """The CPU cannot go on (an instruction the 8086 does not have, ...)."""


class _Block:
    __slots__ = ("size", "count", "static", "dyn", "need", "branch", "rep", "rep_at_start",
                 "rep_first", "code", "offsets", "io_offset", "rehook", "first",
                 "addrs", "each", "marks")

    def __init__(self):
        self.dyn = []        # (index, timing, consts) evaluated with registers at block start
        self.addrs = []      # each instruction's address (as Unicorn runs it)
        self.each = []       # each instruction's static clocks
        self.marks = ""      # each instruction's MARK_* (or "."): the interrupt boundary's rules
        self.need = ()       # registers to read from Unicorn for `dyn`
        self.branch = None   # (fall-through address, taken extra) of the last instruction
        self.rep = None      # (address, timing) of a REP string instruction ending the block
        self.rep_at_start = False
        self.rep_first = None  # (timing, cx known at the REP or None, consts)
        self.offsets = {}      # linear address -> static clocks before that instruction
        self.io_offset = None  # the offset of the block's only IN/OUT, if it has one
        self.rehook = False    # a handler was just hooked: translate the block again
        self.first = None      # the sem8086 handler of the block's first instruction, run by the block hook


class _Insn:
    """An instruction of a block, as Capstone decodes its bytes (`_insn_info`:
    each distinct instruction decoded once per CPU), at its address."""
    __slots__ = ("address", "bytes", "size", "id", "written", "_cs")

    def __init__(self, address, raw, info, cs):
        self.address, self.bytes = address, raw
        self.id, self.size, self.written = info
        self._cs = cs

    def _text(self):
        ins = next(self._cs.disasm(self.bytes, self.address, 1), None)
        return (ins.mnemonic, ins.op_str) if ins is not None else (self.bytes.hex(), "")

    mnemonic = property(lambda self: self._text()[0])       # (for a fault's text: decoded where it stands)
    op_str = property(lambda self: self._text()[1])


class _Raw:
    """An instruction Capstone does not decode as the 8086 does (the block's
    special one, last): its address and 8086 bytes."""
    id = 0
    reg_name = None
    written = ()

    def __init__(self, address, raw, as386=None):
        self.address, self.bytes, self.size = address, raw, len(raw)
        # (how a 386 reads it, for the fault's text)
        self.mnemonic, self.op_str = (as386.mnemonic, as386.op_str) if as386 is not None else (raw.hex(), "")


def _never(port: int) -> bool:
    """(a bus without `quiet`: no port may be answered again unasked)"""
    return False
