"""ROM lint: find instructions an 8086 does not have.

Disassembly is by recursive descent from the reset vector (FFFF:0000),
following direct jumps, calls and conditional branches, far ones into the
other EPROM bank (D000, the board's revision B) too; the interrupt
handlers, which the ROM reaches only through the vector table it fills at
run time, and the banks' gates, reached through tables, are added as entry
points from the image's symbol map (every text symbol, in either bank).
Capstone decodes as a 386 would, so each decoded instruction is checked
against what the 8086 really has (emulator/cpu/isa8086.py):

- errors: 386 operand/address-size prefixes (66h, 67h), FS/GS overrides
  (64h, 65h), two-byte opcodes (0Fh xx; on an 8086 0Fh is POP CS), the
  80186 additions (60h-6Fh: PUSHA, BOUND, PUSH imm, IMUL imm, INS/OUTS;
  C0h/C1h shifts by an immediate; C8h/C9h ENTER/LEAVE), and 8087 escapes
  (D8h-DFh: this board has no coprocessor);
- warnings: instructions an 8086 runs differently from the 386 inside
  Unicorn (PUSH SP pushes the decremented SP on an 8086) and undocumented
  ones (D6h SALC, F1h).
"""
from __future__ import annotations

from dataclasses import dataclass

import capstone
from capstone import x86_const as X

from scara86.emulator.cpu.isa8086 import classify
from scara86.emulator.romimage import RESET_OFFSET, ROM2_BASE, ROM_BASE, ROM_SIZE
from scara86.emulator.romimage import banks, load, ROMError
from scara86.emulator.symbols import SymbolMap
from scara86.tools.session import _fail

ROM_SEG = ROM_BASE >> 4
ROM2_SEG = ROM2_BASE >> 4


@dataclass(frozen=True)
class Finding:
    offset: int
    severity: str
    text: str
    raw: bytes
    asm: str
    segment: int = ROM_SEG

    def __str__(self) -> str:
        return (f"{self.segment:04X}:{self.offset:04X}  {self.raw.hex(' ').upper():<20} {self.asm:<32} "
                f"{self.severity}: {self.text}")


def _classify(ins):
    return classify(bytes(ins.bytes))


def _targets(ins, seg):
    """Direct control-flow successors: ([(segment, offset)], falls through?)."""
    groups = set(ins.groups)
    fall = True
    targets = []
    if X.X86_GRP_RET in groups or X.X86_GRP_IRET in groups:
        fall = False
    if X.X86_GRP_JUMP in groups or X.X86_GRP_CALL in groups:
        ops = ins.operands
        if len(ops) == 2 and ops[0].type == X.X86_OP_IMM and ops[1].type == X.X86_OP_IMM:
            targets.append((ops[0].imm & 0xFFFF, ops[1].imm & 0xFFFF))        # a far one: segment, offset
        elif ops and ops[0].type == X.X86_OP_IMM:
            targets.append((seg, ops[0].imm & 0xFFFF))
        if ins.id == X.X86_INS_JMP or ins.id == X.X86_INS_LJMP:
            fall = False
    return targets, fall


def lint_image(img: bytes, symbols=None) -> tuple[list[Finding], int]:
    """(findings in address order, number of instructions disassembled);
    `img` one bank (64 KB) or both (128 KB, bank 2 first: romimage.py)."""
    cs = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_16)
    cs.detail = True
    bank1, bank2 = banks(img)
    code = {ROM_SEG: bank1, **({ROM2_SEG: bank2} if bank2 is not None else {})}
    findings = {}
    seen = set()
    work = []
    # The reset vector: a far JMP whose target is the first entry point.
    reset = list(cs.disasm(bytes(bank1[RESET_OFFSET:RESET_OFFSET + 5]), 0))
    if reset and reset[0].id == X.X86_INS_LJMP:
        seg, off = reset[0].operands[0].imm, reset[0].operands[1].imm
        work.append((seg, off))
    if symbols is not None:
        for name, e in symbols.entries.items():
            if e.get("section") == "text":
                work.append(tuple(int(x, 16) for x in e["addr"].split(":")))
    while work:
        seg, pc = work.pop()
        img = code.get(seg)
        if img is None:
            continue                  # (a far jump out of the EPROMs, or to a bank not in the image)
        while 0 <= pc < ROM_SIZE and (seg, pc) not in seen:
            seen.add((seg, pc))
            chunk = bytes(img[pc:pc + 15])
            try:
                ins = next(cs.disasm(chunk, pc, 1))
            except StopIteration:
                findings[seg, pc] = Finding(pc, "error", "bytes that decode as no instruction",
                                            chunk[:1], "(undecodable)", seg)
                break
            for sev, text in _classify(ins):
                findings[seg, pc] = Finding(pc, sev, text, bytes(ins.bytes), f"{ins.mnemonic} {ins.op_str}", seg)
            targets, fall = _targets(ins, seg)
            work.extend(t for t in targets if t not in seen)
            if not fall:
                break
            pc += ins.size
    return [findings[k] for k in sorted(findings, key=lambda k: ((k[0] << 4) + k[1]))], len(seen)


def cmd_lint(args) -> int:
    try:
        img = load(args.image, verify_checksum=not args.no_checksum)
    except ROMError as e:
        return _fail(str(e))
    findings, count = lint_image(img, SymbolMap.beside(args.image))
    errors = [f for f in findings if f.severity == "error"]
    for f in findings:
        print(f)
    print(f"{args.image}: {count} instructions reachable, {len(errors)} error(s), "
          f"{len(findings) - len(errors)} warning(s)")
    return 1 if errors else 0
