"""Firmware symbol maps: name -> segment:offset and size, as JSON beside
each ROM image, so host tools find the firmware's tables by name."""
from __future__ import annotations

import bisect
import json
import os


def _hex(text: str, where) -> int:
    """A hex number: "B312h", "0xB312" or "B312"."""
    t = text.strip()
    t = t[2:] if t.lower().startswith("0x") else t[:-1] if t[-1:] in "hH" else t
    try:
        return int(t, 16)
    except ValueError:
        raise KeyError(f"{where!r}: no such symbol or address (a name from the map, a linear hex address "
                       "as FB312h, or SEG:OFF)") from None


class SymbolMap:
    SNAPSHOT = False          # the image's, not the machine's state

    def __init__(self, entries: dict | None = None):
        self.entries = entries or {}
        self._code = None

    @classmethod
    def load(cls, path: str) -> "SymbolMap":
        with open(path) as f:
            data = json.load(f)
        return cls(data.get("symbols", data))

    @classmethod
    def beside(cls, rom_path: str) -> "SymbolMap":
        base = os.path.splitext(rom_path)[0]
        path = base + ".map.json"
        return cls.load(path) if os.path.exists(path) else cls()

    def __contains__(self, name: str) -> bool:
        return name in self.entries

    def linear(self, name: str) -> int:
        e = self.entries[name]
        seg, off = (int(x, 16) for x in e["addr"].split(":"))
        return (seg << 4) + off

    def size(self, name: str) -> int:
        return self.entries[name].get("size", 0)

    def code_symbols(self) -> list:
        """[(linear address, name)] of the code (text) symbols, in order."""
        if self._code is None:
            self._code = sorted((self.linear(n), n) for n, e in self.entries.items()
                                if e.get("section", "text") == "text" or e["addr"].startswith("F000"))
        return self._code

    def name_at(self, linear: int, reach: int = 0x1000) -> str:
        """`name` or `name+offh` of the code symbol at or below `linear`
        (within `reach` bytes), or ""."""
        code = self.code_symbols()
        k = bisect.bisect_right(code, (linear, "\uffff")) - 1
        if k < 0 or linear - code[k][0] > reach:
            return ""
        off = linear - code[k][0]
        return f"{code[k][1]}+{off:X}h" if off else code[k][1]

    def resolve(self, where) -> int:
        """A linear address (20 bits) from each form the tools print: an int,
        a hex number -- linear, as `bt`, `dis` and gdb show it: "FB312h",
        "0xFB312", "FB312" --, "SEG:OFF" ("F000:B312"), or a symbol with or
        without bcc's leading underscore and an offset ("mlib_ik",
        "_mcom_lset+12Bh")."""
        if isinstance(where, int):
            return self._in_range(where, where)
        text = where.strip()
        base, plus, off = text.partition("+")
        for name in (base, "_" + base):
            if name in self.entries:
                return self._in_range(self.linear(name) + (_hex(off, where) if plus else 0), where)
        if ":" in text:
            seg, _, off = text.partition(":")
            return self._in_range((_hex(seg, where) << 4) + _hex(off, where), where)
        return self._in_range(_hex(text, where), where)

    @staticmethod
    def _in_range(lin: int, where) -> int:
        if not 0 <= lin <= 0xFFFFF:
            raise KeyError(f"{where!r}: {lin:X}h is beyond the 8086's 1 MB (a linear address is 5 hex digits)")
        return lin


class Asm85Symbols(dict):
    """name -> value, and `constants`: the names EQU or SET made (the others
    are labels, places in the image: a disassembler names an address by one)."""
    constants = frozenset()


def load_asm85_map(path: str) -> tuple[dict, list]:
    """(symbols: name -> value, data: [(address, size)]) from an asm85 map
    (the servo ROM's: asm85 --map; tools/dis85.py, the debugger)."""
    with open(path) as f:
        doc = json.load(f)
    entries = doc.get("symbols", doc)
    symbols = Asm85Symbols((name, int(e["addr"] if isinstance(e, dict) else e, 16)) for name, e in entries.items())
    symbols.constants = frozenset(name for name, e in entries.items() if isinstance(e, dict) and e.get("equ"))
    data = [(int(d["addr"], 16), int(d["size"])) for d in doc.get("data", [])] if "symbols" in doc else []
    return symbols, data
