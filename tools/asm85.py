"""asm85: a two-pass 8085 assembler in Intel syntax.

    python -m tools.asm85 SOURCE.asm -o OUT.bin [--hex OUT.hex] [--lst OUT.lst]
                          [--map OUT.map.json] [--size N]

Source lines are `[label:] [mnemonic [operands]] [; comment]`, or
`name EQU expr` / `name SET expr` (or DEFL, M80's SET); before DB, DW and
DS the label needs no colon (`WELCOM DB 'HI'`), as in ASM80 and M80
sources.  `DS n, fill` fills (DS n alone leaves the image's fill: 00h as
ASM80 and M80 leave it, or `--fill`);
`ERROR text` stops the assembly with it; `IF expr` / `ELSE` / `ENDIF`
(nested) assemble a part or not by a value defined above them; TITLE, SUBTTL, PAGE, EJECT, ASEG,
NAME, .8080 and .8085 are taken and ignored (a flat image needs none).  Every 8085 mnemonic is known, the ten
undocumented ones included (the opcode table is `emulator.cpu.i8085_ops`).
Directives: ORG, EQU, SET, DB (numbers and 'strings'), DW, DS, END,
INCLUDE 'file' (relative to the including file), and macros:

    NAME    MACRO   P1, P2      ; the body's P1, P2 (whole words) take the
            ...                 ; arguments, and @@ becomes a number unique
            ENDM                ; to each expansion (for local labels)
            NAME    arg1, arg2
Numbers: decimal, 0FFH / 0FFh hex, 1010B binary, 17O / 17Q octal, 'c'
characters, `$` (this line's address).  Expressions: Intel ASM80's
operators with its precedence (NUL; HIGH LOW; * / MOD SHL SHR; + - (unary
and binary); EQ NE LT LE GT GE; NOT; AND; OR XOR), parentheses.  Every error
names the file, the line and what is wrong.  Outputs: a binary image, Intel
HEX, a listing with addresses, bytes and T-states, and a JSON symbol map.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass

from scara86.emulator.cpu.i8085_ops import BY_MNEMONIC, OPS
from scara86.tools.asm85_expr import evaluate
from scara86.tools.asm85_source import Line, _read_lines, parse_line  # noqa: F401  (parse_line: for dis85 and tests)

REGS8 = {"B", "C", "D", "E", "H", "L", "M", "A"}
REGS16 = {"B", "D", "H", "SP", "PSW"}
DIRECTIVES = {"ORG", "EQU", "SET", "DB", "DW", "DS", "END", "ERROR", "IF", "ELSE", "ENDIF"}


class AsmError(Exception):
    def __init__(self, errors):
        self.errors = errors
        super().__init__("\n".join(errors))


@dataclass
class Result:
    memory: dict            # address -> byte
    symbols: dict           # name -> value
    lines: list
    origin: int             # the lowest address a line fills (code, data or DS)
    end: int                # one past the highest (a trailing DS counts, as in M80's image)
    data: list = None       # [(address, size)]: what DB, DW and DS lines fill (not code)
    constants: frozenset = frozenset()   # the names EQU or SET made (the others: labels)

    def image(self, size: int | None = None, base: int | None = None, fill: int = 0x00) -> bytes:
        """The bytes from `base` (the lowest address) for `size` bytes (to the
        highest); what no line set is `fill`: 00h as ASM80 and M80 leave it
        in a binary (an EPROM image asks for FFh, erased)."""
        base = self.origin if base is None else base
        size = (self.end - base) if size is None else size
        img = bytearray([fill]) * size
        for a, v in self.memory.items():
            if not base <= a < base + size:
                raise AsmError([f"byte at {a:04X}h lies outside the {size}-byte image at {base:04X}h"])
            img[a - base] = v
        return bytes(img)

    def listing(self) -> str:
        out = []
        for ln in self.lines:
            t = ""
            if ln.opcode is not None:
                o = ln.opcode
                t = f"{o.t}/{o.t_taken}" if o.t_taken else str(o.t)
            chunks = [ln.code[i:i + 4].hex(" ").upper() for i in range(0, len(ln.code), 4)] or [""]
            if ln.op in ("EQU", "SET"):
                value = self.symbols.get(ln.label)
                addr = f"{value & 0xFFFF:04X}" if value is not None else "    "
            else:
                addr = f"{ln.addr:04X}" if (ln.code or ln.op or ln.label) else "    "
            out.append(f"{addr}  {chunks[0]:<12} {t:>5}  {ln.number:5d}  {ln.text}")
            for more in chunks[1:]:
                out.append(f"      {more:<12}")
        out.append("")
        out.append("Symbols:")
        for k in sorted(self.symbols):
            out.append(f"  {k:<16} {self.symbols[k] & 0xFFFF:04X}h")
        return "\n".join(out) + "\n"


def _match(ln: Line):
    """(Op, immediate operand text or None) for an instruction line."""
    cands = BY_MNEMONIC.get(ln.op)
    if cands is None:
        raise ValueError(f"unknown mnemonic {ln.op}")
    if ln.op == "RST":
        if len(ln.operands) != 1:
            raise ValueError("RST takes one operand, 0-7")
        return None, ln.operands[0]
    src = [o.upper() for o in ln.operands]
    for op in cands:
        pat = op.mnemonic.split(None, 1)
        pat = pat[1].split(",") if len(pat) > 1 else []
        if len(pat) != len(src):
            continue
        imm = None
        ok = True
        for p, s, raw in zip(pat, src, ln.operands):
            if p in ("d8", "d16", "a16", "p8"):
                if s in REGS8 or s in REGS16:
                    ok = False
                    break
                imm = raw
            elif p != s:
                ok = False
                break
        if ok:
            return op, imm
    forms = ", ".join(o.mnemonic for o in cands)
    raise ValueError(f"{ln.op} {','.join(ln.operands)}: operands do not fit ({forms})")


def assemble(text: str, file: str = "<source>", include=()) -> Result:
    return _Assembly(text, file, tuple(include)).run()


def _db_size(operands) -> int:
    """DB's bytes: a quoted string's characters ('' one quote), else one."""
    size = 0
    for o in operands:
        if len(o) >= 2 and o[0] == "'" and o[-1] == "'":
            size += len(o[1:-1].replace("''", "'"))
        else:
            size += 1
    return size


class _Assembly:
    """One source's two passes: addresses and sizes, then values."""

    def __init__(self, text: str, file: str, include: tuple):
        self.file = file
        self.errors = []
        self.lines = _read_lines(text, file, self.errors, include)
        self.symbols = {}
        self.fixed = set()        # names defined for good (labels, EQU)
        self.constants = set()    # names EQU or SET defined (the rest are labels: places in the image)
        self.settable = set()     # names SET may change
        self.failed = set()       # lines with an error already said (pass 2 says nothing more of them)

    def err(self, ln, msg):
        self.failed.add(id(ln))
        self.errors.append(f"{ln.file}:{ln.number}: error: {msg}")

    def define(self, ln, name, value, redefinable=False):
        if name in REGS8 or name in REGS16:
            self.err(ln, f"{name} is a register name, not a label")
            return
        if name in self.fixed and not redefinable:
            self.err(ln, f"{name} is defined twice")
            return
        if name in self.fixed and redefinable and name not in self.settable:
            self.err(ln, f"{name} was defined with EQU or as a label; SET cannot change it")
            return
        self.symbols[name] = value
        if not redefinable:
            self.fixed.add(name)

    def run(self) -> Result:
        self.pass1()
        memory, spans, data = self.pass2()
        if self.errors:
            raise AsmError(_in_line_order(self.errors, self.lines))
        lo = min(a for a, _ in spans) if spans else 0
        hi = max(b for _, b in spans) if spans else 0
        return Result(memory, dict(self.symbols), self.lines, lo, hi, _merged(data), frozenset(self.constants))

    # --- pass 1: addresses and sizes ------------------------------------------
    def pass1(self) -> None:
        pc = 0
        conds = []            # IF ... [ELSE] ... ENDIF: (this part assembled, the IF's value) per level
        for ln in self.lines:
            if ln.op in ("IF", "ELSE", "ENDIF"):
                self._conditional(ln, conds, pc)
                continue
            if conds and not all(on for on, _ in conds):
                ln.op, ln.label, ln.operands = None, None, []     # (not assembled: pass 2 skips it too)
                continue
            ln.addr = pc
            if ln.op in ("EQU", "SET"):
                self._equate(ln, pc)
                continue
            if ln.label:
                self.define(ln, ln.label, pc)
            if ln.op is None:
                continue
            if ln.op == "END":
                break
            try:
                if ln.op == "ORG":
                    pc = evaluate(ln.operands[0] if ln.operands else "", self.symbols, pc) & 0xFFFF
                    ln.addr = pc
                    continue
                ln.size = self._size(ln, pc)
            except ValueError as e:
                self.err(ln, str(e))
                continue
            pc = (pc + ln.size) & 0x1FFFF
            if pc > 0x10000:
                self.err(ln, "code runs past FFFFh")
                pc &= 0xFFFF
        if conds:
            self.errors.append(f"{self.file}: error: {len(conds)} IF without ENDIF")

    def _conditional(self, ln, conds: list, pc: int) -> None:
        outer = all(on for on, _ in conds)
        if ln.op == "IF":
            try:
                v = evaluate(ln.operands[0] if ln.operands else "", self.symbols, pc) if outer else 0
            except ValueError as e:
                self.err(ln, f"IF: {e} (its names must be defined above it)")
                v = 0
            conds.append((outer and v & 0xFFFF != 0, v & 0xFFFF != 0))
        elif not conds:
            self.err(ln, f"{ln.op} without IF")
        elif ln.op == "ELSE":
            was = conds.pop()
            conds.append((all(on for on, _ in conds) and not was[1], was[1]))
        else:
            conds.pop()
        ln.op, ln.label, ln.operands = None, None, []

    def _equate(self, ln, pc: int) -> None:
        if not ln.operands:
            self.err(ln, f"{ln.op} needs a value")
            return
        try:
            v = evaluate(ln.operands[0], self.symbols, pc, strict=False)
        except ValueError as e:
            self.err(ln, str(e))
            return
        if ln.op == "EQU":
            self.define(ln, ln.label, v)
            return
        if ln.label in self.fixed and ln.label not in self.settable:
            self.err(ln, f"{ln.label} was defined with EQU or as a label; SET cannot change it")
            return
        self.settable.add(ln.label)
        self.fixed.add(ln.label)
        self.symbols[ln.label] = v

    def _size(self, ln, pc: int) -> int:
        if ln.op == "DS":
            n = evaluate(ln.operands[0] if ln.operands else "", self.symbols, pc)
            if n < 0:
                raise ValueError("DS needs a size of 0 or more")
            return n
        if ln.op == "DB":
            if not ln.operands:
                raise ValueError("DB needs at least one value")
            return _db_size(ln.operands)
        if ln.op == "DW":
            if not ln.operands:
                raise ValueError("DW needs at least one value")
            return 2 * len(ln.operands)
        if ln.op == "ERROR":
            return 0                              # (said in pass 2, where it stands)
        op, _ = _match(ln)
        return op.size if op is not None else 1

    # --- pass 2: values -----------------------------------------------------------
    def pass2(self) -> tuple:
        memory = {}
        spans, data = [], []
        for ln in self.lines:
            if id(ln) in self.failed:
                continue
            if ln.op in (None, "EQU", "SET", "ORG"):
                self._equate_again(ln)
                continue
            if ln.op == "END":
                break
            try:
                code = self._bytes(ln)
                ln.code = bytes(code)
                if ln.size or code:
                    spans.append((ln.addr, ln.addr + max(ln.size, len(code))))
                    if ln.op in ("DB", "DW", "DS"):
                        data.append((ln.addr, max(ln.size, len(code))))
                for i, b in enumerate(code):
                    a = ln.addr + i
                    if a in memory:
                        raise ValueError(f"overlaps code already at {a:04X}h")
                    memory[a] = b
            except ValueError as e:
                self.err(ln, str(e))
        return memory, spans, data

    def _equate_again(self, ln) -> None:
        """SET and EQU again, strictly: a name still undefined is an error now."""
        if ln.op not in ("SET", "EQU") or not ln.operands:
            return
        try:
            value = evaluate(ln.operands[0], self.symbols, ln.addr)
        except ValueError as e:
            self.err(ln, str(e))
            return
        if ln.op == "EQU" and self.symbols.get(ln.label) != value:
            self.err(ln, f"{ln.label} EQU depends on a name defined later; define that first")
        self.symbols[ln.label] = value
        self.constants.add(ln.label)

    def _bytes(self, ln) -> bytearray:
        symbols, code = self.symbols, bytearray()
        if ln.op == "DS":
            if len(ln.operands) > 1:          # DS n, fill
                code += bytes([_byte(evaluate(ln.operands[1], symbols, ln.addr), ln.operands[1])]) * ln.size
        elif ln.op == "ERROR":
            raise ValueError("ERROR " + ", ".join(ln.operands))
        elif ln.op == "DB":
            for o in ln.operands:
                if len(o) >= 2 and o[0] == "'" and o[-1] == "'":
                    code += o[1:-1].replace("''", "'").encode("latin-1")
                else:
                    code.append(_byte(evaluate(o, symbols, ln.addr), o))
        elif ln.op == "DW":
            for o in ln.operands:
                code += _word(evaluate(o, symbols, ln.addr), o).to_bytes(2, "little")
        else:
            op, imm = _match(ln)
            if op is None:                       # RST n
                n = evaluate(imm, symbols, ln.addr)
                if not 0 <= n <= 7:
                    raise ValueError(f"RST {n}: the restart number must be 0-7")
                op = OPS[0xC7 | n << 3]
                code.append(op.code)
            else:
                code.append(op.code)
                if op.size == 2:
                    code.append(_byte(evaluate(imm, symbols, ln.addr), imm))
                elif op.size == 3:
                    code += _word(evaluate(imm, symbols, ln.addr), imm).to_bytes(2, "little")
            ln.opcode = op
        return code


def _merged(spans):
    """Adjacent (address, size) spans as one."""
    out = []
    for a, n in sorted(spans):
        if out and out[-1][0] + out[-1][1] == a:
            out[-1] = (out[-1][0], out[-1][1] + n)
        else:
            out.append((a, n))
    return out


def _in_line_order(errors, lines):
    """Each error once, in the order of the lines they name (reading,
    pass 1 and pass 2 find them at different times); an error that names
    no line (an IF left open) last."""
    where = {}
    for i, ln in enumerate(lines):
        where.setdefault((ln.file, ln.number), i)
    by_file = {}
    for (f, n), i in where.items():
        by_file.setdefault(f, []).append((n, i))
    for v in by_file.values():
        v.sort()

    def key(msg):
        head = msg.split(": error: ", 1)[0]
        f, _, n = head.rpartition(":")
        if not n.isdigit():
            return len(lines) + 1
        n = int(n)
        if (f, n) in where:
            return where[(f, n)]
        # (a line that made no Line, such as an ENDM: after the last one before it)
        before = [i for m, i in by_file.get(f, []) if m <= n]
        return (before[-1] + 0.5) if before else -1
    unique = list(dict.fromkeys(errors))
    return sorted(unique, key=key)


def _byte(v, text):
    if not -128 <= v <= 255:
        raise ValueError(f"{text} = {v} does not fit in a byte")
    return v & 0xFF


def _word(v, text):
    if not -32768 <= v <= 65535:
        raise ValueError(f"{text} = {v} does not fit in 16 bits")
    return v & 0xFFFF


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="asm85", description="two-pass 8085 assembler")
    ap.add_argument("source")
    ap.add_argument("-o", "--output", help="binary image")
    ap.add_argument("-I", "--include", action="append", default=[], help="another folder for INCLUDE files")
    ap.add_argument("--hex", help="Intel HEX output")
    ap.add_argument("--lst", help="listing")
    ap.add_argument("--map", help="symbol map (JSON)")
    ap.add_argument("--size", type=lambda s: int(s, 0), help="pad the binary to this size")
    ap.add_argument("--fill", type=lambda s: int(s, 0), default=0,
                    help="the byte for space no line sets (DS n, gaps, padding): 00h as ASM80 and M80; "
                         "0xFF for an EPROM image")
    ap.add_argument("--base", type=lambda s: int(s, 0), default=None, help="address of the image's first byte")
    ap.add_argument("--checksum", action="store_true",
                    help="set the image's last byte so that all bytes add up to 0 mod 256 (an EPROM seal)")
    args = ap.parse_args(argv)
    try:
        text = open(args.source, encoding="latin-1").read()
    except OSError as e:
        print(f"asm85: {args.source}: {e.strerror}", file=sys.stderr)
        return 2
    try:
        res = assemble(text, args.source, args.include)
        if args.output:
            img = bytearray(res.image(args.size, 0 if args.size and args.base is None else args.base, args.fill))
            if args.checksum:
                if len(img) - 1 in res.memory:
                    raise AsmError([f"{args.source}: the last byte ({len(img) - 1:04X}h) holds code; "
                                    "--checksum needs it free"])
                img[-1] = 0
                img[-1] = (-sum(img)) & 0xFF
            with open(args.output, "wb") as f:
                f.write(img)
        if args.hex:
            from intelhex import IntelHex
            ih = IntelHex()
            for a, v in sorted(res.memory.items()):
                ih[a] = v
            ih.write_hex_file(args.hex)
        if args.lst:
            with open(args.lst, "w") as f:
                f.write(res.listing())
        if args.map:
            with open(args.map, "w") as f:
                json.dump({"symbols": {k: {"addr": f"{v & 0xFFFF:04X}", **({"equ": True} if k in res.constants else {})}
                                       for k, v in sorted(res.symbols.items())},
                           # what DB, DW and DS fill: dis85 writes these as data, not code
                           "data": [{"addr": f"{a:04X}", "size": n} for a, n in res.data]},
                          f, indent=1)
                f.write("\n")
    except AsmError as e:
        for line in e.errors:
            print(line, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
