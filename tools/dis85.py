"""dis85: the 8085 disassembler, the inverse of asm85.

    scara86 dis85 IMAGE [--map MAP.json] [--base N] [-o OUT.asm]

Every byte is decoded by the one opcode table (`emulator.cpu.i8085_ops`),
the ten undocumented opcodes included, and written in the syntax asm85
reads, so that assembling the output gives the image back byte for byte
(tests/tools/test_dis85.py does that over the servo ROM).  With the
image's symbol map (asm85 --map), a symbol at the start of an instruction
that a jump or call reaches becomes a label there; every other symbol is
an EQU, and a 16-bit operand is written as the label at its value, or as
the one symbol with that value (several constants sharing it: the number).
What the map's "data" spans say DB, DW or DS filled is written as DB (text
as 'strings'), never decoded as instructions, with its symbol as a label.
Runs of 16 or more FFh (an erased EPROM) are written as DS; an
instruction that would run past the image's end is written as DB.
"""
from __future__ import annotations

import argparse
import sys

from scara86.emulator.cpu.i8085_ops import OPS
from scara86.emulator.symbols import load_asm85_map as load_map

ERASED_RUN = 16
_TARGETS = {"jmp", "jcc", "call", "ccc", "jk"}      # families whose a16 is a place in the code


def _hex(v: int, digits: int) -> str:
    text = f"{v:0{digits}X}H"
    return "0" + text if text[0] in "ABCDEF" else text


def _decode(img: bytes, pc: int, base: int):
    """(op, operand value or None, size) at image offset pc, or None past the end."""
    op = OPS[img[pc]]
    if pc + op.size > len(img):
        return None
    if op.size == 1:
        return op, None, 1
    if op.size == 2:
        return op, img[pc + 1], 2
    return op, img[pc + 1] | img[pc + 2] << 8, 3


def _data_at(data, base: int, size: int) -> dict:
    """Image offset -> end offset of each data span inside the image."""
    out = {}
    for a, n in data or ():
        lo, hi = max(a - base, 0), min(a + n - base, size)
        if lo < hi:
            out[lo] = max(out.get(lo, lo), hi)
    return out


def _db_text(chunk: bytes) -> str:
    """DB operands for these bytes: printable runs as a 'string'."""
    parts, run = [], ""
    for b in chunk:
        if 0x20 <= b < 0x7F:
            run += chr(b)
            continue
        if run:
            parts.append("'" + run.replace("'", "''") + "'")
            run = ""
        parts.append(_hex(b, 2))
    if run:
        parts.append("'" + run.replace("'", "''") + "'")
    return ", ".join(parts)


def disassemble(img: bytes, symbols: dict | None = None, base: int = 0, data=None) -> str:
    """The image as asm85 source; `data` lists the (address, size) spans
    that hold data (asm85 --map's "data")."""
    symbols = symbols or {}
    spans = _data_at(data, base, len(img))
    # Pass 1: where the instructions start, and what jumps and calls reach.
    starts, reached = set(), set()
    pc = 0
    while pc < len(img):
        if pc in spans:
            pc = spans[pc]
            continue
        if img[pc] == 0xFF and img[pc:pc + ERASED_RUN] == b"\xff" * ERASED_RUN:
            while pc < len(img) and img[pc] == 0xFF:
                pc += 1
            continue
        d = _decode(img, pc, base)
        if d is None:
            break
        starts.add(base + pc)
        if d[0].family in _TARGETS:
            reached.add(d[1])
        pc += d[2]
    names = {}
    constants = getattr(symbols, "constants", frozenset())
    for name, value in sorted(symbols.items(), key=lambda kv: (kv[0] in constants, kv[0])):
        names.setdefault(value, []).append(name)          # (a label before a constant of its value)
    # A label where a jump or call lands on an instruction (the first name,
    # when several share the address); an operand is named by the label, or
    # by the one symbol of its value (never a guess among constants).
    cuts = _cuts(spans, names, base)          # (a symbol in data labels its place)
    labels = {v: n[0] for v, n in names.items() if (v in starts and v in reached) or v - base in cuts}
    by_value = {**{v: n[0] for v, n in names.items() if len(n) == 1}, **labels}
    out = ["; disassembled by dis85 from the opcode table (emulator/cpu/i8085_ops.py)"]
    for name, value in sorted(symbols.items(), key=lambda kv: (kv[1], kv[0])):
        if labels.get(value) != name:
            out.append(f"{name:<8} EQU     {_hex(value, 4)}")
    out.append(f"        ORG     {_hex(base, 4)}")

    def operand(op, v):
        if "a16" in op.mnemonic or "d16" in op.mnemonic:
            name = by_value.get(v)
            text = name if name is not None else _hex(v, 4)
            return op.mnemonic.replace("a16", text).replace("d16", text)
        return op.mnemonic.replace("d8", _hex(v, 2)).replace("p8", _hex(v, 2))

    pc = 0
    while pc < len(img):
        addr = base + pc
        if pc in spans:
            end = spans[pc]
            while pc < end:
                # a DB line of up to 8 bytes, cut where a symbol names a place
                stop = min([end, pc + 8] + [c for c in cuts if pc < c < end])
                if base + pc in labels:
                    out.append(f"{labels[base + pc]}:")
                out.append(f"        DB      {_db_text(img[pc:stop]):<22}; {base + pc:04X}  data")
                pc = stop
            continue
        if img[pc] == 0xFF and img[pc:pc + ERASED_RUN] == b"\xff" * ERASED_RUN:
            n = 0
            while pc + n < len(img) and img[pc + n] == 0xFF:
                n += 1
            out.append(f"        DS      {str(n) + ', 0FFH':<22}; {addr:04X}  erased")
            pc += n
            continue
        if addr in labels:
            out.append(f"{labels[addr]}:")
        d = _decode(img, pc, base)
        if d is None:
            tail = img[pc:]
            out.append(f"        DB      {', '.join(_hex(b, 2) for b in tail):<22}; {addr:04X}")
            break
        op, v, size = d
        text = op.mnemonic if v is None else operand(op, v)
        raw = img[pc:pc + size].hex(" ").upper()
        mnem, _, rest = text.partition(" ")
        out.append(f"        {mnem:<7} {rest:<22}; {addr:04X}  {raw}")
        pc += size
    out.append("        END")
    return "\n".join(out) + "\n"


def _cuts(spans, names, base) -> set:
    """Image offsets inside data spans where a symbol names a place."""
    return {v - base for v in names for lo, hi in spans.items() if lo <= v - base < hi}


def load_symbols(path: str) -> dict:
    return load_map(path)[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dis85", description="8085 disassembler (the inverse of asm85)")
    ap.add_argument("image", help="a binary image (the servo EPROM: firmware/images/servo.rom)")
    ap.add_argument("--map", help="the image's symbol map (asm85 --map): labels and names")
    ap.add_argument("--base", type=lambda s: int(s, 0), default=0, help="the address of the image's first byte")
    ap.add_argument("-o", "--output", help="write the source here (default: standard output)")
    args = ap.parse_args(argv)
    try:
        with open(args.image, "rb") as f:
            img = f.read()
        symbols, data = load_map(args.map) if args.map else ({}, [])
    except IsADirectoryError as e:
        print(f"dis85: {e.filename} is a directory", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"dis85: cannot read {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        print(f"dis85: {args.map}: not an asm85 symbol map ({e})", file=sys.stderr)
        return 2
    if not img or args.base + len(img) > 0x10000:
        print(f"dis85: {args.image}: {len(img)} bytes at {args.base:04X}h do not fit the 8085's 64 KB", file=sys.stderr)
        return 2
    text = disassemble(img, symbols, args.base, data)
    if args.output:
        with open(args.output, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
