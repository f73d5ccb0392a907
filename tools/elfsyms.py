"""A symbol file for GDB: the EPROM image and its symbol map as an ELF.

    scara86 symbols [--rom firmware/images/main.rom] [-o main.elf]
    gdb -ex 'set osabi none' -ex 'set architecture i8086' -ex 'file main.elf' \\
        -ex 'target remote 127.0.0.1:1234'
    (gdb) break mlib_ik
    (gdb) bt

GDB's i8086 is its i386 in 16-bit code, and the stub's addresses are
linear (tools/gdbstub.py): so the ELF places the code at the EPROM's
linear address (F000:0000 -> F0000h), each code symbol a function of the
map's size, each data symbol an object at its linear address in RAM.
bcc's leading underscore of C names goes (the C name is what a user
types: `break mlib_ik`); an assembly label keeps its name.

Unwinding (`bt`): GDB's own prologue reader takes bcc's `push bp; mov
bp,sp` for a 32-bit frame (the return address at BP+4, BP not offset by
SS), so the ELF carries call-frame information (.debug_frame) for every
function: the frame's base is SS x 16 + SP + 2 at the entry, + 4 after
`push bp`, SS x 16 + BP + 4 once BP is set; the return address is the word
below it plus CS x 16; the caller's BP, DI and SI are the words bcc pushed.
At a `ret` after `pop bp` the entry's rule again.  bcc gives no line
information, so there is none: GDB shows functions, not source lines.
"""
from __future__ import annotations

import argparse
import json
import os
import struct
import sys

from scara86.emulator import board as B

# ELF (System V ABI, Intel386 supplement): the constants this writer uses.
ELFCLASS32, ELFDATA2LSB, EV_CURRENT, ET_EXEC, EM_386 = 1, 1, 1, 2, 3
SHT_PROGBITS, SHT_SYMTAB, SHT_STRTAB, SHT_NOBITS = 1, 2, 3, 8
SHF_WRITE, SHF_ALLOC, SHF_EXECINSTR = 1, 2, 4
STB_GLOBAL, STT_OBJECT, STT_FUNC = 1, 1, 2
PT_LOAD, PF_X, PF_R = 1, 1, 4
# DWARF (v3, section 6.4 and 7.23-7.24): call-frame opcodes and expression ops.
CFA_advance_loc, CFA_advance_loc1, CFA_advance_loc2 = 0x40, 0x02, 0x03
CFA_same_value, CFA_remember_state, CFA_restore_state = 0x08, 0x0A, 0x0B
CFA_def_cfa_expression, CFA_val_expression = 0x0F, 0x16
OP_constu, OP_and, OP_minus, OP_plus_uconst, OP_deref_size = 0x10, 0x1A, 0x1C, 0x23, 0x94
OP_lit0, OP_breg0, OP_const2u = 0x30, 0x70, 0x0A
# The i386 DWARF register numbers (System V i386 ABI, table 2.14).
ESP, EBP, ESI, EDI, EIP = 4, 5, 6, 7, 8

PUSH_BP, MOV_BP_SP, PUSH_DI, PUSH_SI, POP_BP, RET = b"\x55", b"\x89\xe5", b"\x57", b"\x56", 0x5D, 0xC3


def _uleb(v: int) -> bytes:
    out = bytearray()
    while True:
        b, v = v & 0x7F, v >> 7
        out.append(b | (0x80 if v else 0))
        if not v:
            return bytes(out)


def _sleb(v: int) -> bytes:
    out = bytearray()
    while True:
        b, v = v & 0x7F, v >> 7
        done = (v == 0 and not b & 0x40) or (v == -1 and b & 0x40)
        out.append(b | (0 if done else 0x80))
        if done:
            return bytes(out)


def _lit(n: int) -> bytes:
    return bytes([OP_lit0 + n]) if n < 32 else bytes([OP_constu]) + _uleb(n)


class Frames:
    """The call-frame rules of bcc's code, for one code and one stack segment."""

    def __init__(self, cs_base: int, ss_base: int):
        self.cs_base, self.ss_base = cs_base, ss_base

    def _cfa(self, reg: int, above: int) -> bytes:
        """CFA = SS x 16 + (reg & FFFFh) + above (a 16-bit register in a 32-bit one)."""
        expr = bytes([OP_breg0 + reg]) + _sleb(0) + bytes([OP_const2u]) + struct.pack("<H", 0xFFFF) + \
            bytes([OP_and, OP_plus_uconst]) + _uleb(self.ss_base + above)
        return bytes([CFA_def_cfa_expression]) + _uleb(len(expr)) + expr

    @staticmethod
    def _word_below(reg: int, depth: int, plus: int = 0) -> bytes:
        """reg's value in the caller: the word at CFA - depth (+ plus)."""
        expr = _lit(depth) + bytes([OP_minus, OP_deref_size, 2])
        if plus:
            expr += bytes([OP_plus_uconst]) + _uleb(plus)
        return bytes([CFA_val_expression]) + _uleb(reg) + _uleb(len(expr)) + expr

    def entry_rules(self) -> bytes:
        """At a function's first instruction (the CIE's initial rules)."""
        sp = bytes([OP_constu]) + _uleb(self.ss_base) + bytes([OP_minus])
        return (self._cfa(ESP, 2) + self._word_below(EIP, 2, self.cs_base)
                + bytes([CFA_val_expression]) + _uleb(ESP) + _uleb(len(sp)) + sp)

    def function(self, code: bytes) -> bytes:
        """The FDE instructions for a function whose bytes are `code`."""
        out, at = bytearray(), 0

        def advance(to):
            nonlocal at
            d = to - at
            if d:
                out.extend(bytes([CFA_advance_loc | d]) if d < 64 else
                           bytes([CFA_advance_loc1, d]) if d < 256 else
                           bytes([CFA_advance_loc2]) + struct.pack("<H", d))
            at = to
        if not code.startswith(PUSH_BP + MOV_BP_SP):
            return bytes(out)                       # (an assembly routine: the entry's rules throughout)
        advance(1)
        out += self._cfa(ESP, 4) + self._word_below(EBP, 4)
        advance(3)
        out += self._cfa(EBP, 4)
        k, depth = 3, 4
        for op, reg in ((PUSH_DI, EDI), (PUSH_SI, ESI)):
            if code[k:k + 1] == op:
                k, depth = k + 1, depth + 2
                advance(k)
                out += self._word_below(reg, depth)
        for i in range(k, len(code) - 1):
            if code[i] == POP_BP and code[i + 1] == RET:
                advance(i + 1)
                out += bytes([CFA_remember_state]) + self._cfa(ESP, 2) + bytes([CFA_same_value]) + _uleb(EBP)
                if i + 2 < len(code):
                    advance(i + 2)
                    out += bytes([CFA_restore_state])
        return bytes(out)


def _pad4(b: bytes) -> bytes:
    return b + b"\0" * (-len(b) % 4)              # (DW_CFA_nop is 0)


def debug_frame(frames: Frames, funcs: list, shims: list = (), out: bytearray | None = None) -> bytes:
    """.debug_frame: a CIE for one code segment (`frames`), one FDE per
    (address, size, code), and one per gate shim (address, size, rules)
    of its bank; appended to `out` (another bank's) when given."""
    out = bytearray() if out is None else out
    at = len(out)
    body = struct.pack("<IB", 0xFFFFFFFF, 3) + b"\0" + _uleb(1) + _sleb(-1) + _uleb(EIP) + frames.entry_rules()
    cie = _pad4(struct.pack("<I", 0) + body)
    out += struct.pack("<I", len(cie) - 4) + cie[4:]
    for addr, size, rules in [(a, s, frames.function(c)) for a, s, c in funcs] + list(shims):
        fde = _pad4(struct.pack("<III", at, addr, size) + rules)
        out += struct.pack("<I", len(fde)) + fde
    return bytes(out)


def shim_rules(frames: Frames, gate_sp: int, ds_base: int, to_base: int) -> bytes:
    """A gate's return shim (tools/banks.py), as the frame of the function
    that returned into it: nothing of its own on the stack, its return
    address the top of the gate stack -- the word below the one the gate
    stack's pointer (at linear `gate_sp`) points to, in the data segment
    -- in the other bank's code segment (`to_base`).  The innermost gate
    only: a backtrace through two gates at once reads the same top twice."""
    ra = (bytes([OP_constu]) + _uleb(gate_sp) + bytes([OP_deref_size, 2, OP_plus_uconst]) + _uleb(ds_base)
          + _lit(2) + bytes([OP_minus, OP_deref_size, 2, OP_plus_uconst]) + _uleb(to_base))
    sp = bytes([OP_constu]) + _uleb(frames.ss_base) + bytes([OP_minus])
    return (frames._cfa(ESP, 0) + bytes([CFA_val_expression]) + _uleb(EIP) + _uleb(len(ra)) + ra
            + bytes([CFA_val_expression]) + _uleb(ESP) + _uleb(len(sp)) + sp)


def functions(rom: bytes, base: int, addr: int, size: int) -> list:
    """A map symbol's range as the functions in it: [(address, size, code)].
    bcc's static functions have no symbol, so the one before them spans
    them; each starts after a RET with bcc's `push bp; mov bp, sp`."""
    code = rom[addr - base:addr - base + size]
    starts = [0] + [p for p in range(1, len(code) - 2)
                    if code[p - 1] == RET and code[p:p + 3] == PUSH_BP + MOV_BP_SP]
    ends = starts[1:] + [len(code)]
    return [(addr + a, b - a, code[a:b]) for a, b in zip(starts, ends)]


def _linear(addr: str) -> int:
    seg, off = (int(x, 16) for x in addr.split(":"))
    return (seg << 4) + off


def build(rom: bytes, symbol_map: dict) -> bytes:
    """The ELF for an EPROM image and its map (main.map.json's content)."""
    syms = symbol_map["symbols"]
    cs = int(symbol_map["rom_base"].split(":")[0], 16)
    reset = (cs << 4) + 0xFFF0
    if len(rom) == 0x20000:
        # Both EPROM banks (bank 2 at D0000h first: romimage.py): one span
        # from D0000h, the dual-port RAM's 64 KB between them as zeros.
        rom = bytes(rom[:0x10000]) + bytes(0x10000) + bytes(rom[0x10000:])
        cs = B.region("rom2").base >> 4
    base, end = cs << 4, (cs << 4) + len(rom)
    data = [(n, e) for n, e in syms.items() if e.get("section") == "data"]   # (rodata: in the ROM, not a variable)
    ss = int(data[0][1]["addr"].split(":")[0], 16) if data else 0
    # A CIE a bank: its functions' near returns are in its own code segment.
    spans = [(b, b + 0x10000) for b in ((B.region("rom2").base, B.region("rom").base) if len(rom) > 0x10000
                                       else (base,))]
    names = {}
    for n in syms:
        c = n[1:] if n.startswith("_") and len(n) > 1 else n
        names[n] = c if c not in syms else n              # (a C name that is also a label keeps its _)
        # A gate's stub or bank 2's copy of a helper (name@gate1, name@bank2: tools/mkrom.py) as
        # name.gate1: gdb reads an @ in a symbol as a version and would take it for the function.
        names[n] = names[n].replace("@", ".")
    funcs = sorted((_linear(e["addr"]), e.get("size", 0), n) for n, e in syms.items()
                   if e.get("section") == "text" and base <= _linear(e["addr"]) < end)
    objs = sorted((_linear(e["addr"]), e.get("size", 0), n) for n, e in data)
    rodata = sorted((_linear(e["addr"]), e.get("size", 0), n) for n, e in syms.items()
                    if e.get("section") == "rodata" and base <= _linear(e["addr"]) < end)
    d_lo = min((a for a, _, _ in objs), default=ss << 4)
    d_hi = max((a + max(s, 1) for a, s, _ in objs), default=d_lo)
    frame = bytearray()
    other = {B.region("rom").base: B.region("rom2").base, B.region("rom2").base: B.region("rom").base}
    for lo, hi in spans:
        frames = Frames(lo, ss << 4)
        shims = []
        shim_names = ("gate1_ret", "gate1_back", "gate2_ret", "gate2_back")    # (tools/banks.py)
        for name in ("gate1_ret", "gate2_ret"):
            if name in syms and "_gate_sp" in syms and lo <= _linear(syms[name]["addr"]) < hi:
                back = syms[name.replace("_ret", "_back")]
                shims.append((_linear(syms[name]["addr"]), 1 + back.get("size", 1),
                              shim_rules(frames, _linear(syms["_gate_sp"]["addr"]), ss << 4, other[lo])))
        debug_frame(frames, [piece for a, s, n in funcs if s and lo <= a < hi and n not in shim_names
                             for piece in functions(rom, base, a, s)], shims, frame)
    frame = bytes(frame)

    strtab = bytearray(b"\0")
    symtab = bytearray(b"\0" * 16)

    def add(name, value, size, kind, shndx):
        symtab.extend(struct.pack("<IIIBBH", len(strtab), value, size, STB_GLOBAL << 4 | kind, 0, shndx))
        strtab.extend(name.encode() + b"\0")
    for a, s, n in funcs:
        add(names[n], a, s, STT_FUNC, 1)
    for a, s, n in objs:
        add(names[n], a, s, STT_OBJECT, 2)
    for a, s, n in rodata:                                   # (bank 2's header: data in the ROM's .text)
        add(names[n], a, s, STT_OBJECT, 1)

    shstr = b"\0.text\0.data\0.debug_frame\0.symtab\0.strtab\0.shstrtab\0"
    def sname(s):
        return shstr.index(s.encode() + b"\0")
    # Layout: header, one program header, .text, .debug_frame, .symtab, .strtab, .shstrtab, section headers.
    off = 52 + 32
    parts, layout = [], {}
    for key, blob in (("text", rom), ("frame", frame), ("symtab", bytes(symtab)), ("strtab", bytes(strtab)),
                      ("shstr", shstr)):
        off += -off % 4
        layout[key] = (off, len(blob))
        parts.append((off, blob))
        off += len(blob)
    off += -off % 4
    shoff = off
    sh = [b"\0" * 40,
          struct.pack("<10I", sname(".text"), SHT_PROGBITS, SHF_ALLOC | SHF_EXECINSTR, base, *layout["text"], 0, 0,
                      16, 0),
          struct.pack("<10I", sname(".data"), SHT_NOBITS, SHF_ALLOC | SHF_WRITE, d_lo, layout["frame"][0],
                      d_hi - d_lo, 0, 0, 2, 0),
          struct.pack("<10I", sname(".debug_frame"), SHT_PROGBITS, 0, 0, *layout["frame"], 0, 0, 4, 0),
          struct.pack("<10I", sname(".symtab"), SHT_SYMTAB, 0, 0, *layout["symtab"], 5, 1, 4, 16),
          struct.pack("<10I", sname(".strtab"), SHT_STRTAB, 0, 0, *layout["strtab"], 0, 0, 1, 0),
          struct.pack("<10I", sname(".shstrtab"), SHT_STRTAB, 0, 0, *layout["shstr"], 0, 0, 1, 0)]
    ident = b"\x7fELF" + bytes([ELFCLASS32, ELFDATA2LSB, EV_CURRENT]) + b"\0" * 9
    header = ident + struct.pack("<HHIIIIIHHHHHH", ET_EXEC, EM_386, EV_CURRENT, reset if len(rom) >= 0x10000
                                 else base, 52, shoff, 0, 52, 32, 1, 40, len(sh), len(sh) - 1)
    phdr = struct.pack("<8I", PT_LOAD, layout["text"][0], base, base, len(rom), len(rom), PF_R | PF_X, 16)
    out = bytearray(header + phdr)
    for at, blob in parts:
        out.extend(b"\0" * (at - len(out)))
        out.extend(blob)
    out.extend(b"\0" * (shoff - len(out)))
    for s in sh:
        out.extend(s)
    return bytes(out)


def write(rom_path: str, out_path: str, map_path: str | None = None) -> str:
    map_path = map_path or os.path.splitext(rom_path)[0] + ".map.json"
    try:
        with open(rom_path, "rb") as f:
            rom = f.read()
        with open(map_path) as f:
            symbol_map = json.load(f)
    except OSError as e:
        raise SystemExit(f"scara86 symbols: {e.filename}: {e.strerror}") from None
    except ValueError as e:
        raise SystemExit(f"scara86 symbols: {map_path}: not a symbol map ({e})") from None
    if not isinstance(symbol_map, dict) or "symbols" not in symbol_map or "rom_base" not in symbol_map:
        raise SystemExit(f"scara86 symbols: {map_path}: not a symbol map (no rom_base and symbols)")
    blob = build(rom, symbol_map)
    tmp = out_path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(blob)
    os.replace(tmp, out_path)
    return out_path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scara86 symbols", description=__doc__.split("\n\n")[0],
                                 epilog="gdb: set osabi none; set architecture i8086; file OUT; "
                                 "target remote 127.0.0.1:PORT (docs/debugger.md)")
    ap.add_argument("--rom", help="the main board's EPROM image, its .map.json beside it (default: the "
                    "committed firmware/images/main.rom, whose main.elf is committed beside it)")
    ap.add_argument("--map", help="the symbol map (default: beside the ROM)")
    ap.add_argument("-o", "--output", help="the ELF to write (default: the ROM's name with .elf)")
    a = ap.parse_args(argv)
    if a.rom is None:
        from scara86.tools.session import MAIN_ROM
        a.rom = MAIN_ROM
    out = a.output or os.path.splitext(a.rom)[0] + ".elf"
    print(f"scara86 symbols: {write(a.rom, out, a.map)}: the symbols of {a.rom} for gdb (symbol-file)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
