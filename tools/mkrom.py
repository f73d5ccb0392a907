"""Turn ld86's headerless output into the main board's 64 KB EPROM image.

    python -m tools.mkrom LINKED.bin LD86-MAP.txt OUT.rom

The linked code sits at the bottom of the EPROM (F000:0000), its
initialised data right after it (crt0 copies that to RAM).  This tool
fills the rest with FFh (erased EPROM), writes the reset vector -- a far
JMP to `_start` at FFFF:0000, image offset FFF0h -- and the checksum byte
at FFFFh, and writes the symbol map beside the image as OUT.map.json:
    {"symbols": {name: {"addr": "SSSS:OOOO", "size": n, "section": "text"|"data"}}}
Sizes are the distance to the next symbol of the same section.
"""
from __future__ import annotations

import json
import os
import re
import sys

from scara86.emulator import board as B
from scara86.emulator.romimage import RESET_OFFSET, ROM_SIZE, check, checksum_fix

ROM_SEG = B.region("rom").base >> 4
_LINE = re.compile(r"^\s*(\S+)\s+(\S+)\s+([0-9a-fA-F])\s+([0-9a-fA-F]{8})\s+(\S+)")


def parse_ld86_map(text: str) -> dict:
    """name -> (segment number, value, flags) from `ld86 -M` output."""
    syms = {}
    for line in text.splitlines():
        m = _LINE.match(line)
        if m:
            _module, name, seg, value, flags = m.groups()
            syms[name] = (int(seg, 16), int(value, 16), flags)
    return syms


def symbol_map(syms: dict) -> dict:
    text_end = syms["__etext"][1] if "__etext" in syms else syms["__segoff"][1] * 16
    sections = {0: ("text", ROM_SEG, text_end), 3: ("data", B.DATA_SEGMENT, syms["__end"][1])}
    out = {}
    for seg, (section, segment, end) in sections.items():
        members = sorted((v, n) for n, (s, v, f) in syms.items()
                         if s == seg and "R" in f and not n.startswith("__"))
        for k, (value, name) in enumerate(members):
            nxt = members[k + 1][0] if k + 1 < len(members) else end
            out[name] = {"addr": f"{segment:04X}:{value:04X}", "size": nxt - value, "section": section}
    return dict(sorted(out.items()))


def build(linked: bytes, syms: dict) -> bytearray:
    if len(linked) > RESET_OFFSET:
        raise SystemExit(f"mkrom: code and data take {len(linked)} bytes; only {RESET_OFFSET} fit "
                         "below the reset vector")
    img = bytearray(b"\xff" * ROM_SIZE)
    img[:len(linked)] = linked
    start = syms["_start"][1]
    img[RESET_OFFSET:RESET_OFFSET + 5] = bytes([0xEA, start & 0xFF, start >> 8, ROM_SEG & 0xFF, ROM_SEG >> 8])
    checksum_fix(img)
    check(img, "built image")
    return img


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    linked_path, map_path, out_path = argv
    linked = open(linked_path, "rb").read()
    syms = parse_ld86_map(open(map_path).read())
    img = build(linked, syms)
    with open(out_path, "wb") as f:
        f.write(img)
    doc = {"image": os.path.basename(out_path), "rom_base": "F000:0000",
           "bytes_used": len(linked), "symbols": symbol_map(syms)}
    with open(os.path.splitext(out_path)[0] + ".map.json", "w") as f:
        json.dump(doc, f, indent=1, sort_keys=False)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
