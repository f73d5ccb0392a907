"""Turn ld86's headerless output of the two banks (tools/banks.py) into the
main board's EPROM image of revision B: 128 KB, bank 2 (D0000h) first and
bank 1 (F0000h) second, as they lie in the address space.

    python -m scara86.tools.mkrom BUILD OUT.rom
    python -m scara86.tools.mkrom --sizes OUT.map.json      # each bank's bytes used and free

Bank 1: its linked code at F000:0000, its initialised data right after it
(crt0 copies that to RAM), FFh (erased EPROM) above, the reset vector -- a
far JMP to `_start` at FFFF:0000, offset FFF0h -- and the checksum byte at
FFFFh.  Bank 2: its code at D000:0000, its initialised data after it (the
shadow of bank 1's data that its link carried taken out), its header (the
first 16 bytes: "B2", then where that data lies, where it goes, its bss)
filled in for crt0, FFh above, its own checksum byte at DFFFFh.

The symbol map goes beside the image as OUT.map.json:
    {"symbols": {name: {"addr": "SSSS:OOOO", "size": n, "section": "text"|"rodata"|"data", "bank": 1|2}},
     "banks": [{"bank": 1, "base": "F000:0000", "used": n, "free": n}, ...]}
Sizes are the distance to the next symbol of the same section.  A gate's
stub is named for the function it reaches, and its bank: `_motion_move@gate1`
is bank 1's way into bank 2's `_motion_move`; the few library helpers both
banks link keep their name in bank 1 and take `@bank2` in bank 2.
"""
from __future__ import annotations

import json
import os
import struct
import sys

from scara86.emulator import board as B
from scara86.emulator.romimage import RESET_OFFSET, ROM_SIZE, check, checksum_fix
from scara86.tools.banks import BANK1_SEG, BANK2_SEG, HEADER, ldmap

ROM_SEG = BANK1_SEG            # (bank 1, where the reset jumps)


def _members(syms: dict, seg: int, skip_modules=()) -> list:
    return sorted((v, n, mod) for n, (mod, s, v, f) in syms.items()
                  if s == seg and "R" in f and not n.startswith("__") and mod not in skip_modules)


def symbol_map(syms1: dict, syms2: dict | None = None, gates: dict | None = None) -> dict:
    """The map of both banks' symbols (bank 1's alone for a one-bank link)."""
    out = {}
    text1_end = syms1["__segoff"][2] * 16
    parts = [(syms1, 1, ROM_SEG, text1_end, "gates1", set((gates or {}).get("to_bank2", ())))]
    if syms2 is not None:
        parts.append((syms2, 2, BANK2_SEG, syms2["__segoff"][2] * 16, "gates2", set(gates["to_bank1"])))
    data = []
    for syms, bank, segment, end, gate_module, stubs in parts:
        members = _members(syms, 0)
        for k, (value, name, mod) in enumerate(members):
            nxt = members[k + 1][0] if k + 1 < len(members) else end
            key = name
            if mod == gate_module and name in stubs:
                key = f"{name}@gate{bank}"
            elif bank == 2 and name in out:
                key = f"{name}@bank2"
            # (bank 2's header is in its text, but it is read, never run)
            section = "rodata" if bank == 2 and value < HEADER else "text"
            out[key] = {"addr": f"{segment:04X}:{value:04X}", "size": nxt - value, "section": section, "bank": bank}
        data += [(v, n, bank) for v, n, _ in _members(syms, 3, ("shadow1", "shadow2"))]
    data.sort()
    end = (syms2 or syms1)["__end"][2]
    for k, (value, name, bank) in enumerate(data):
        nxt = data[k + 1][0] if k + 1 < len(data) else end
        out[name] = {"addr": f"{B.DATA_SEGMENT:04X}:{value:04X}", "size": nxt - value, "section": "data",
                     "bank": bank}
    return dict(sorted(out.items()))


def bank1(linked: bytes, syms: dict) -> bytearray:
    if len(linked) > RESET_OFFSET:
        raise SystemExit(f"mkrom: bank 1 overflows by {len(linked) - RESET_OFFSET} bytes: its code and data "
                         f"take {len(linked)}, and {RESET_OFFSET} fit below the reset vector")
    img = bytearray(b"\xff" * ROM_SIZE)
    img[:len(linked)] = linked
    start = syms["_start"][2]
    img[RESET_OFFSET:RESET_OFFSET + 5] = bytes([0xEA, start & 0xFF, start >> 8, ROM_SEG & 0xFF, ROM_SEG >> 8])
    checksum_fix(img)
    check(img, "built image")
    return img


def bank2(linked: bytes, syms: dict) -> tuple:
    """(bank 2's image, bytes used): its text, then its own initialised data
    (the link's shadow of bank 1's data left out), the header filled in."""
    text_end = syms["__segoff"][2] * 16
    own = syms["shadow1_end"][2]                  # where its own data starts in the data segment
    edata, end = syms["__edata"][2], syms["__end"][2]
    data = linked[text_end + own:text_end + edata]
    used = text_end + len(data)
    if used > ROM_SIZE - 1:
        raise SystemExit(f"mkrom: bank 2 overflows by {used - (ROM_SIZE - 1)} bytes: its code and data take "
                         f"{used}, and {ROM_SIZE - 1} fit below its checksum byte")
    img = bytearray(b"\xff" * ROM_SIZE)
    img[:text_end] = linked[:text_end]
    img[text_end:used] = data
    if img[:2] != b"B2":
        raise SystemExit("mkrom: bank 2 does not start with its header (gates2.o must be linked first)")
    img[2:HEADER] = struct.pack("<7H", text_end, own, len(data), edata, end - edata, 0, 0)
    checksum_fix(img)
    return img, used


def sizes(map_path: str) -> None:
    """Each bank's bytes used and free, from a map (make prints it on every build)."""
    with open(map_path) as f:
        doc = json.load(f)
    for b in doc["banks"]:
        print(f"mkrom: bank {b['bank']} at {b['base']}: {b['used']:6d} bytes used, {b['free']:6d} free")
    print(f"mkrom: both banks: {sum(b['free'] for b in doc['banks'])} bytes free; the data segment ends at "
          f"{doc['data_end']:04X}h")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 2 and argv[0] == "--sizes":
        sizes(argv[1])
        return 0
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    build, out_path = argv

    def read(name, mode="r"):
        with open(os.path.join(build, name), mode) as f:
            return f.read()
    syms1, syms2 = ldmap(read("bank1.ldmap")), ldmap(read("bank2.ldmap"))
    gates = json.loads(read("gates.json"))
    linked1 = read("bank1.bin", "rb")
    img1 = bank1(linked1, syms1)
    img2, used2 = bank2(read("bank2.bin", "rb"), syms2)
    with open(out_path, "wb") as f:
        f.write(img2 + img1)
    banks = [{"bank": 1, "base": f"{ROM_SEG:04X}:0000", "used": len(linked1), "free": RESET_OFFSET - len(linked1)},
             {"bank": 2, "base": f"{BANK2_SEG:04X}:0000", "used": used2, "free": ROM_SIZE - 1 - used2}]
    doc = {"image": os.path.basename(out_path), "rom_base": f"{ROM_SEG:04X}:0000",
           "bytes_used": len(linked1) + used2, "banks": banks, "data_end": syms2["__end"][2], "gates": gates,
           "symbols": symbol_map(syms1, syms2, gates)}
    with open(os.path.splitext(out_path)[0] + ".map.json", "w") as f:
        json.dump(doc, f, indent=1, sort_keys=False)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
