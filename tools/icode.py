"""Read the language's intermediate code back from emulated memory.

The token table comes from firmware/main/tokens.h (each TK_ define's
comment gives the command's name, its generator, its executor and its
operands), the store's layout from firmware/main/store.h, and where the
store sits from the firmware's symbol map (the pointer `_store`): never
from a second copy here.

    scara86 icode NAME [--nvram FILE]     a program as a table, token names and operands
"""
from __future__ import annotations

import sys

import os
import re
from dataclasses import dataclass

from scara86.resources import FIRMWARE_SOURCE as FIRMWARE
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.romimage import ROMError
from scara86.tools.session import _fail, _machine
_DEFINE = re.compile(r"^#define\s+(\w+)\s+(.*?)\s*(?:/\*\s*(.*?)\s*\*/)?\s*$")


def _defines(path):
    out = {}
    for line in open(path):
        m = _DEFINE.match(line)
        if m:
            out[m.group(1)] = (m.group(2), m.group(3) or "")
    return out


def _number(text, defs):
    text = text.rstrip("uUlL")
    if text in defs:
        return _number(defs[text][0], defs)
    m = re.fullmatch(r"\((.*)\)", text)
    if m:
        return eval_simple(m.group(1), defs)
    return int(text, 0)


def eval_simple(expr, defs):
    """`2 + 2 * NLABELS`-style header arithmetic."""
    tokens = re.findall(r"\w+|[+*()-]", expr)
    py = " ".join(str(_number(t, defs)) if re.match(r"\w", t) else t for t in tokens)
    if not re.fullmatch(r"[\d\s+*()-]+", py):
        raise ValueError(f"cannot evaluate {expr!r}")
    return int(eval(py))  # noqa: S307 -- digits and + - * ( ) only, checked above


@dataclass(frozen=True)
class Command:
    token: int
    name: str
    generator: str
    executor: str
    operands: tuple          # ("var", "val", ...); optional tail in "[...]"


def tokens(path=None):
    defs = _defines(path or os.path.join(FIRMWARE, "tokens.h"))
    table = {}
    for key, (value, comment) in defs.items():
        if not key.startswith("TK_"):
            continue
        parts = comment.split()
        table[int(value)] = Command(int(value), parts[0], parts[1], parts[2], tuple(parts[3:]))
    return table, defs


def store_layout(path=None):
    defs = _defines(path or os.path.join(FIRMWARE, "store.h"))
    return {k: _number(v, defs) for k, (v, _) in defs.items()
            if v and k != "NV_BASE" and not k.endswith("_H")}


def store_bytes(board) -> bytes:
    """The CMOS store, found through the symbol map's `_store` pointer."""
    from scara86.emulator import board as B
    ptr = int.from_bytes(board.read_symbol("_store", 2), "little")
    seg = B.DATA_SEGMENT
    lay = store_layout()
    return board.read_linear((seg << 4) + ptr, lay["NV_SIZE"])


def st_sum(data: bytes) -> int:
    """The store's 16-bit checksum (MCOM-20's st_sum): rotate left, add the byte."""
    s = 0
    for b in data:
        s = (((s << 1) | (s >> 15)) + b) & 0xFFFF
    return s


def seal(record: bytearray, at: int) -> None:
    """A record's check byte at `at` made again (MCOM-20's st_seal): its
    bytes add up to 0 mod 256."""
    record[at] = 0
    record[at] = -sum(record) & 0xFF


def _name(b: bytes) -> str:
    return b.split(b"\0", 1)[0].decode("latin-1")


def program_spans(store: bytes) -> dict:
    """name -> (offset in the store, length) of every stored program's image."""
    lay = store_layout()
    out = {}
    for i in range(lay["NPROGS"]):
        d = store[lay["ST_DIR"] + i * lay["DIR_SIZE"]:][:lay["DIR_SIZE"]]
        name = _name(d[:6])
        if name:
            off = int.from_bytes(d[lay["DIR_OFFSET"]:lay["DIR_OFFSET"] + 2], "little")
            n = int.from_bytes(d[lay["DIR_BYTES"]:lay["DIR_BYTES"] + 2], "little")
            out[name] = (off, n)
    return out


def programs(store: bytes) -> dict:
    return {name: store[off:off + n] for name, (off, n) in program_spans(store).items()}


def line_at(store: bytes, at: int):
    """(program, line number, source) of the record at offset `at` in the
    store (the EXEC's `exec_rec`), or None."""
    for name, (off, n) in program_spans(store).items():
        if not off <= at < off + n:
            continue
        pos = off + store_layout()["IMG_LINES"]
        for number, source, rec in lines(store[off:off + n]):
            start = pos + 1 + len(source)
            if start == at:
                return name, number, source
            pos = start + len(rec)
    return None


def lines(image: bytes):
    """[(line number, source, record bytes)] of a program image."""
    lay = store_layout()
    count = int.from_bytes(image[:2], "little")
    off = lay["IMG_LINES"]
    out = []
    for n in range(1, count + 1):
        srclen = image[off]
        source = image[off + 1:off + 1 + srclen].decode("latin-1")
        r = off + 1 + srclen
        rec = image[r:r + image[r]]
        out.append((n, source, rec))
        off = r + image[r]
    return out


def label_table(image: bytes) -> list:
    lay = store_layout()
    base = lay["IMG_LABELS"]
    return [int.from_bytes(image[base + 2 * i:base + 2 * i + 2], "little") for i in range(lay["NLABELS"])]


def hexbytes(rec: bytes) -> str:
    return " ".join(f"{b:02X}" for b in rec)


def dump(board, name: str):
    """The `icode` list of `scara86 boot --dump-icode NAME`."""
    progs = programs(store_bytes(board))
    if name not in progs:
        raise KeyError(name)
    return [{"line": n, "source": src, "bytes": hexbytes(rec)} for n, src, rec in lines(progs[name])]


# --- a readable decoding -----------------------------------------------------
def _entries(store: bytes, table: str) -> list:
    """The raw entries of the variable ("vars") or location ("locs") table."""
    lay = store_layout()
    base, count, size = {"vars": (lay["ST_VARS"], lay["NVARS"], lay["VAR_SIZE"]),
                         "locs": (lay["ST_LOCS"], lay["NLOCS"], lay["LOC_SIZE"])}[table]
    return [store[base + i * size:base + (i + 1) * size] for i in range(count)]


def names(store: bytes, table: str) -> list:
    return [_name(e[:6]) for e in _entries(store, table)]


def variables(store: bytes) -> list:
    """The variable table as [{"name", "value"}]: a value never set is None
    (the language's NULL); free slots are left out."""
    lay = store_layout()
    v = lay["VAR_VALUE"]
    return [{"name": _name(e[:6]), "value": int.from_bytes(e[v:v + 2], "little") if e[lay["VAR_SET"]] else None}
            for e in _entries(store, "vars") if _name(e[:6])]


def locations(store: bytes) -> list:
    """The location table as [{"name", "pose_mm"}]: x, y, z in mm and the
    roll in degrees, or None for a name not set (a program names it, no
    LSET yet)."""
    lay = store_layout()
    p = lay["LOC_POSE"]
    return [{"name": _name(e[:6]),
             "pose_mm": [int.from_bytes(e[p + 4 * k:p + 4 * k + 4], "little", signed=True) / 100 for k in range(4)]
             if e[lay["LOC_FLAGS"]] & 1 else None}
            for e in _entries(store, "locs") if _name(e[:6])]


def decode(rec: bytes, store: bytes, labels: list) -> str:
    table, defs = tokens()
    var_base = _number(defs["VAR_BASE"][0], defs)
    cmd = table.get(rec[1])
    if cmd is None:
        return f"(unknown token {rec[1]})"
    vars_, locs = names(store, "vars"), names(store, "locs")
    body = rec[3:-1]
    i = 0
    parts = []

    def val():
        nonlocal i
        v = body[i] << 8 | body[i + 1]
        i += 2
        return f"{vars_[v - var_base]}" if v >= var_base else str(v)

    ops = list(cmd.operands)
    k = 0
    while k < len(ops) and i < len(body):
        kind = ops[k].strip("[]")
        if kind == "val":
            parts.append(val())
        elif kind == "sval":
            sign = "-" if body[i] else ""
            i += 1
            parts.append(sign + val())
        elif kind == "var":
            parts.append(vars_[body[i]])
            i += 1
        elif kind == "loc":
            parts.append(locs[body[i]])
            i += 1
        elif kind == "lab":
            parts.append(f"label {labels[body[i]]}")
            i += 1
        elif kind == "rel":
            parts.append({1: "=", 2: "<>", 3: "<", 4: ">", 5: "<=", 6: ">="}.get(body[i], "?"))
            i += 1
        elif kind == "op":
            parts.append({1: "+", 2: "-", 3: "*", 4: "/"}.get(body[i], "?"))
            i += 1
        k += 1
    label = "" if rec[2] == _number(defs["NO_LABEL"][0], defs) else f"{labels[rec[2]]}"
    return f"{label:>5} {cmd.name:<8} {' '.join(parts)}".rstrip()


def table_text(board, name: str) -> str:
    store = store_bytes(board)
    progs = programs(store)
    if name not in progs:
        raise KeyError(name)
    image = progs[name]
    labels = label_table(image)
    out = [f"{name}: {len(lines(image))} lines", f"{'line':>4}  {'record':<36} decoded"]
    for n, src, rec in lines(image):
        out.append(f"{n:>4}  {hexbytes(rec):<36} {decode(rec, store, labels)}")
        out.append(f"{'':>4}  {'':<36} ; {src}")
    return "\n".join(out) + "\n"


def cmd_icode(args) -> int:
    """Boot the main board with the CMOS file until the monitor waits, then
    decode the program from emulated memory."""
    from scara86.emulator.console import ConsoleSession
    if not os.path.exists(args.nvram):
        return _fail(f"no CMOS RAM file {args.nvram} (give --nvram)")
    args.nvram_read_only = True
    try:
        machine = _machine(args)
    except ROMError as e:
        return _fail(str(e))
    # (read only: nothing is written back, and no lock, so it may read a
    # store another emulator has open)
    ConsoleSession(machine).run_script([], 10 * MASTER_HZ)
    try:
        sys.stdout.write(table_text(machine.main, args.name.upper()))
    except KeyError:
        return _fail(f"no program {args.name.upper()} in {args.nvram}")
    return 0
