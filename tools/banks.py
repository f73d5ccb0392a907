"""Link the main board's firmware into two 64 KB EPROM banks (the board's
revision B: emulator/board.py, regions "rom" and "rom2").

    python -m scara86.tools.banks BUILD --bank2 a.o,b.o --both c.o OBJ... LIBC

bcc's small model puts all code in one 64 KB segment, and the firmware
outgrew it.  Whole modules of the paper's split (firmware/Makefile's
BANK2_MODS) are linked into bank 2 (D000:0000) with ld86 on their own; the
data segment stays one, shared by both banks.  What crosses is found from
the objects (nm86), never listed by hand:

- a call from one bank to a function of the other goes through a *gate*:
  the caller's near CALL reaches a stub of that name in its own bank
  (MOV BX, entry; JMP), which keeps the caller's return address on the
  gate stack (_gate_stack, in the data segment) and far-jumps to the other
  bank's entry at a fixed address (F000:0000, D000:0010); the entry pushes
  its own bank's return shim as the near return and jumps through its
  table; the function's RET lands in the shim, which takes the address
  back off the gate stack and far-returns.  The stack the function sees
  is the one bcc laid out (arguments above a near return), so neither
  side knows it crossed; AX, DX (the result) and SI, DI, BP are kept, BX
  and CX are the gate's.  The gate stack's slot is taken before it is
  written and given back after it is read, so an interrupt's own gate in
  between takes the next one;
- the data: bank 1 is linked first, on its own; bank 2's link gets a
  *shadow* of bank 1's data as its first data module (labels at their
  offsets, nothing in them: mkrom leaves its bytes out), so that bank 2's
  own data starts where bank 1's ends and bank 2 reads bank 1's by name.
  Bank 1 may not read bank 2's data (it links without it; the build says
  which symbols): what both read is defined in bank 1
  (firmware/main/mcom30_state.c);
- bank 2 starts with a header crt0 reads (tools/mkrom.py fills it): where
  its initialised data lies in the EPROM, where it goes in the data
  segment, its bss.

Outputs, in BUILD: bank1.bin, bank1.ldmap, bank2.bin, bank2.ldmap (ld86's
headerless images and -M maps), and gates.json (each gate's name, bank and
entry).  A bank that does not fit fails the build with the bytes over;
each bank's size and free bytes are printed on every build.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

from scara86.emulator import board as B

LD86 = ["ld86", "-0", "-i", "-d", "-M"]
AS86 = ["as86", "-0"]
BANK1_SEG = B.region("rom").base >> 4       # (the memory map's: board.h's ROM_SEG, ROM2_SEG)
BANK2_SEG = B.region("rom2").base >> 4
GATE1_ENTRY = 0x0000          # F000:0000, the first thing in bank 1
HEADER = 16                   # bank 2's header: "B2", then words mkrom fills (tools/mkrom.py)
GATE2_ENTRY = HEADER          # D000:0010
GATE_DEPTH = 32               # calls through gates in progress at once (nested, interrupts' included)
EPROM = 0x10000
RESET_OFFSET = 0xFFF0         # bank 1: the reset JMP and the checksum above its code (romimage.py)
STACK_ROOM = 0x1000           # the data segment's data and bss end this far below STACK_TOP at least

_LINE = re.compile(r"^\s*(\S+)\s+(\S+)\s+([0-9a-fA-F])\s+([0-9a-fA-F]{8})\s+(\S+)")


class BankError(SystemExit):
    pass


def nm(obj: str) -> tuple:
    """(defined: name -> 'T'|'D'|'B'|'C', undefined: set) of an object's exported
    names ('C': a common, an uninitialised global bcc leaves to the linker)."""
    out = subprocess.run(["nm86", obj], capture_output=True, text=True, check=True).stdout
    defined, undefined = {}, set()
    for line in out.splitlines():
        p = line.split()
        if len(p) == 2 and p[0] == "U":
            undefined.add(p[1])
        elif len(p) == 3 and p[1] in "TDBC":
            defined[p[2]] = p[1]
    return defined, undefined


def ldmap(text: str) -> dict:
    """name -> (module, segment, value, flags) from `ld86 -M` output."""
    syms = {}
    for line in text.splitlines():
        m = _LINE.match(line)
        if m:
            module, name, seg, value, flags = m.groups()
            syms[name] = (module, int(seg, 16), int(value, 16), flags)
    return syms


class Plan:
    """What crosses between the banks, from the objects' names."""

    def __init__(self, bank1: list, bank2: list, both: list = ()):
        defs1, defs2, used1, used2, shared = {}, {}, set(), set(), {}
        for o in both:
            d, _ = nm(o)
            data = sorted(n for n, k in d.items() if k != "T")
            if data:
                raise BankError(f"banks: {os.path.basename(o)} is linked into both banks but exports data "
                                f"({', '.join(data)}): each bank would have its own copy")
            shared.update(d)
        for objs, defs, used in ((bank1, defs1, used1), (bank2, defs2, used2)):
            for o in objs:
                d, u = nm(o)
                defs.update(d)
                used |= u
        twice = set(defs1) & set(defs2)
        if twice:
            raise BankError(f"banks: {', '.join(sorted(twice))} defined in both banks")
        used1 -= set(shared)           # (each bank its own copy: nothing crosses for them)
        used2 -= set(shared)
        self.to2 = sorted(s for s in used1 if defs2.get(s) == "T")     # bank 1 calls these in bank 2
        self.to1 = sorted(s for s in used2 if defs1.get(s) == "T")     # and bank 2 these in bank 1
        self.data1 = sorted(s for s in used2 if defs1.get(s) in ("D", "B", "C")) + ["_gate_sp"]
        self.data2 = sorted(s for s in used1 if defs2.get(s) in ("D", "B", "C"))


def _stubs(names: list, to: str) -> list:
    out = []
    for k, name in enumerate(names):
        out += [f"export {name}", f"{name}:", f"\tmov\tbx,#{2 * k}", f"\tbr\t{to}"]       # (br: always the near form)
    return out


def _gate(far_seg: int, far_entry: int, label: str) -> list:
    """The far half of a call out: the caller's return onto the gate stack
    (its slot first), a far jump to the other bank's entry (BX = entry)."""
    return [f"{label}:",
            "\tpop\tdx",
            "\tadd\tword ptr [_gate_sp],#2",
            "\tmov\tcx,bx",
            "\tmov\tbx,[_gate_sp]",
            "\tmov\t[bx-2],dx",
            "\tmov\tbx,cx",
            f"\tjmpi\t${far_entry:04X},${far_seg:04X}"]


def _entry(label: str, own: list, back_seg: int) -> list:
    """The near half of a call in: this bank's shim as the return, a jump
    through the table; the shim far-returns to the address on the gate
    stack (its slot given back after it is read)."""
    return [f"export {label}_entry",
            f"{label}_entry:",
            f"\tmov\tcx,#{label}_back",
            "\tpush\tcx",
            "\tseg\tcs",
            f"\tjmp\t[bx+{label}_table]",
            # (the shim: a NOP no one runs before where the function returns, so that a
            # debugger, which looks a return address up at its address - 1, finds the shim)
            f"export {label}_ret",
            f"{label}_ret:",
            "\tnop",
            f"export {label}_back",
            f"{label}_back:",
            "\tmov\tbx,[_gate_sp]",
            "\tmov\tcx,[bx-2]",
            "\tsub\tword ptr [_gate_sp],#2",
            f"\tmov\tbx,#${back_seg:04X}",
            "\tpush\tbx",
            "\tpush\tcx",
            "\tretf",
            f"{label}_table:"] + [f"\t.word\t{name}" for name in own]


def gates1(plan: Plan) -> str:
    """Bank 1's first module: its entry at F000:0000 (calls from bank 2),
    the stubs of bank 2's functions, the gate stack."""
    # (an entry of the link: ld86 leaves out a module nothing reaches, and bank 2
    # reaches this one by its fixed address only)
    lines = ["! gates1.s: generated by tools/banks.py (bank 1's side of the gates); do not edit", ".text",
             "entry gate1_entry"]
    lines += [f".globl {n}" for n in plan.to1]
    lines += _entry("gate1", plan.to1, BANK2_SEG)
    lines += _stubs(plan.to2, "gate1_out") + _gate(BANK2_SEG, GATE2_ENTRY, "gate1_out")
    lines += [".data", "export _gate_sp", "_gate_sp:\t.word\t_gate_stack", "export _gate_stack",
              f"_gate_stack:\t.blkw\t{GATE_DEPTH}", ""]
    return "\n".join(lines)


def gates2(plan: Plan) -> str:
    """Bank 2's first module: the header crt0 reads, its entry at D000:0010
    (calls from bank 1), the stubs of bank 1's functions."""
    lines = ["! gates2.s: generated by tools/banks.py (bank 2's side of the gates); do not edit", ".text",
             ".globl _gate_sp"] + [f".globl {n}" for n in plan.to2]
    # (its entry: without one ld86 roots the link at libc's C start-up)
    lines += ["entry bank2_header", "export bank2_header", "bank2_header:", "\t.ascii\t\"B2\"",
              # (words mkrom overwrites; named here so that ld86 gives bank 2 its __segoff, __edata, __end)
              ".globl __segoff", ".globl __edata", ".globl __end",
              "\t.word\t__segoff", "\t.word\t__edata", "\t.word\t__end", f"\t.blkw\t{(HEADER - 8) // 2}"]
    lines += _entry("gate2", plan.to2, BANK1_SEG)
    # where a host tool's call into a bank-2 function returns (tools/fwcall.py; crt0's _fw_return in bank 1)
    lines += ["export _fw_return2", "_fw_return2:", "\thlt", "\tjmp\t_fw_return2"]
    lines += _stubs(plan.to1, "gate2_out") + _gate(BANK1_SEG, GATE1_ENTRY, "gate2_out")
    lines.append("")
    return "\n".join(lines)


def shadow(section: str, labels: dict, start: int, length: int, end_label: str) -> str:
    """A module of labels only: each name at its offset (from `start`, where
    the module will lie), `length` bytes in all, `end_label` after them."""
    lines = [f"! {end_label}: generated by tools/banks.py; labels of the other bank's data, no data of its own",
             f".{section}"]
    at = start
    for name, value in sorted(labels.items(), key=lambda kv: kv[1]):
        if value < at:
            raise BankError(f"banks: {name} at {value:04X}h lies before the shadow's start {start:04X}h")
        if value > at:
            lines.append(f"\t.blkb\t{value - at}")
        lines += [f"export {name}", f"{name}:"]
        at = value
    if start + length > at:
        lines.append(f"\t.blkb\t{start + length - at}")
    lines += [f"export {end_label}", f"{end_label}:", ""]
    return "\n".join(lines)


def assemble(build: str, name: str, text: str) -> str:
    src = os.path.join(build, name + ".s")
    with open(src, "w") as f:
        f.write(text)
    # (as86 refuses long path names: run inside the folder, with short ones)
    subprocess.run(AS86 + ["-o", name + ".o", name + ".s"], check=True, cwd=build)
    return os.path.join(build, name + ".o")


def link(objs: list, out: str) -> dict:
    r = subprocess.run(LD86 + ["-o", out] + objs, capture_output=True, text=True)
    if r.returncode:
        raise BankError(f"banks: ld86 failed linking {os.path.basename(out)}:\n{r.stdout}{r.stderr}")
    with open(os.path.splitext(out)[0] + ".ldmap", "w") as f:
        f.write(r.stdout)
    return ldmap(r.stdout)


def _data(syms: dict, names) -> dict:
    return {n: syms[n][2] for n in names}


def helpers(build_dir: str, libc: str) -> str:
    """bcc's libc without its C start-up module: the firmware takes only
    the long-arithmetic helpers from it, but a link with no `_main` of its
    own (bank 2's) gets __cstartup.o pulled in, and its `_main` and
    `auto_start` then stay undefined."""
    out = os.path.join(build_dir, "helpers.a")
    shutil.copyfile(libc, out)
    members = subprocess.run(["ar86", "t", out], capture_output=True, text=True, check=True).stdout.split()
    if "__cstartup.o" in members:
        subprocess.run(["ar86", "d", out, "__cstartup.o"], check=True)
    return out


def build(build_dir: str, bank1: list, bank2: list, libc: str, both: list = ()) -> dict:
    plan = Plan(bank1, bank2, both)
    if plan.data2:
        raise BankError("banks: bank 1 reads data defined in bank 2 (" + ", ".join(plan.data2) + "): define it in a "
                        "bank-1 module (as firmware/main/mcom30_state.c does), bank 1 links without bank 2's data")
    libc = helpers(build_dir, libc)
    g1 = assemble(build_dir, "gates1", gates1(plan))
    g2 = assemble(build_dir, "gates2", gates2(plan))
    # Bank 1 first: where its data (its commons last) ends.
    syms1 = link([g1] + bank1 + list(both) + [libc], os.path.join(build_dir, "bank1.bin"))
    if syms1["gate1_entry"][2] != GATE1_ENTRY:
        raise BankError("banks: bank 1's gate entry is not at F000:0000 (gates1.o must be linked first)")
    start2 = syms1["__end"][2] + (syms1["__end"][2] & 1)
    # Bank 2, bank 1's data shadowed below its own.
    sh1 = assemble(build_dir, "shadow1", shadow("data", _data(syms1, plan.data1), 0, start2, "shadow1_end"))
    syms2 = link([g2, sh1] + bank2 + list(both) + [libc], os.path.join(build_dir, "bank2.bin"))
    if (syms2["shadow1_end"][2] != start2 or syms2["bank2_header"][2] != 0
            or syms2["gate2_entry"][2] != GATE2_ENTRY):
        raise BankError("banks: bank 2's layout is not the one its gates assume (header, entry, data start)")
    off = sorted(n for n in plan.data1 if syms2[n][2] != syms1[n][2])
    if off:
        raise BankError(f"banks: bank 2's shadow of bank 1's data is not where bank 1 put it: {', '.join(off)}")
    end2 = syms2["__end"][2]
    limit = B.STACK_TOP - STACK_ROOM
    if end2 > limit:
        raise BankError(f"banks: the data segment's data and bss end at {end2:04X}h, {end2 - limit} bytes into "
                        f"the {STACK_ROOM} kept for the stack below {B.STACK_TOP:04X}h")
    gates = {"to_bank2": plan.to2, "to_bank1": plan.to1, "depth": GATE_DEPTH,
             "entries": {"bank1": f"{BANK1_SEG:04X}:{GATE1_ENTRY:04X}",
                         "bank2": f"{BANK2_SEG:04X}:{GATE2_ENTRY:04X}"},
             "bank2_data": {"start": start2, "edata": syms2["__edata"][2], "end": end2}}
    with open(os.path.join(build_dir, "gates.json"), "w") as f:
        json.dump(gates, f, indent=1)
        f.write("\n")
    return gates


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 6 or argv[1] != "--bank2" or argv[3] != "--both":
        print(__doc__, file=sys.stderr)
        return 2
    build_dir, rest = argv[0], argv[5:]
    bank2, both = ([a for a in argv[k].split(",") if a] for k in (2, 4))
    libc, bank1 = rest[-1], [o for o in rest[:-1] if o not in bank2 and o not in both]
    try:
        build(build_dir, bank1, bank2, libc, both)
    except BankError as e:
        print(e.code, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
