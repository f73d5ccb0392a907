"""The controller's fault log, read from a CMOS store without running it.

    scara86 elog [--nvram FILE] [--json]

The log's layout is firmware/main/store.h's (ST_LOG, ELOG_*, EL_*: parsed,
never copied), the fault codes emulator/board.py's DIAG_FAULTS.  What the
firmware's ELOG prints, from the file alone -- for a store another run
left behind, or a sweep's cell (tools/sweep_cell.py).  An entry whose
check byte fails is listed as damaged, as ELOG does.
"""
from __future__ import annotations

import argparse
import json
import sys

from scara86.emulator import board as B

TICK_S = 0.01                 # the 8086's tick: the entries' time unit


def _layout() -> dict:
    from scara86.tools.icode import store_layout
    return store_layout()


def part_name(part: int) -> str:
    """An entry's part byte: '' (none), an axis, 'EPROM bank n'."""
    if part & 0x10:
        return f"EPROM bank {part & 15}"
    if 1 <= part <= len(B.AXIS_NAMES):
        return B.AXIS_NAMES[part - 1]
    return ""


def entries(store: bytes) -> dict:
    """{'boots': n, 'entries': [...], 'damaged': k} from the store's bytes, oldest first;
    None when the store has no log (not layout 4)."""
    lay = _layout()
    if bytes(store[:4]) != b"SC86" or store[4] != lay["ST_VERSION"]:
        return None
    base, size, n_max = lay["ST_LOG"], lay["ELOG_SIZE"], lay["ELOG_N"]
    head = store[base:base + lay["ELOG_HEAD"]]
    count, nxt = head[lay["ELOG_COUNT"]], head[lay["ELOG_NEXT"]]

    def entry(i):
        return store[base + lay["ELOG_HEAD"] + i * size:][:size]

    def whole(e):
        return not sum(e) & 0xFF and e[lay["EL_CODE"]]
    header_damaged = bool(sum(head) & 0xFF) or nxt >= n_max or count > n_max
    if header_damaged:
        # (as the firmware's elog_open makes it again at its next power-on:
        # the whole entries counted, the next after the last of them)
        held = [i for i in range(n_max) if whole(entry(i))]
        count, nxt = len(held), (held[-1] + 1) % n_max if held else 0
    out, damaged = [], 0
    texts = {code: text for code, _, text, _ in B.DIAG_FAULTS}
    for k in range(count):
        i = (nxt + n_max - count + k) % n_max
        e = entry(i)
        if not whole(e):
            damaged += 1
            out.append({"damaged": True})
            continue
        code = e[lay["EL_CODE"]]
        prog = bytes(e[lay["EL_PROG"]:lay["EL_PROG"] + 6]).split(b"\0")[0].decode("latin-1")
        t = int.from_bytes(e[lay["EL_TIME"]:lay["EL_TIME"] + 4], "little")
        out.append({"power_on": e[lay["EL_BOOT"]], "time_s": round(t * TICK_S, 2), "code": code,
                    "fault": texts.get(code, "unknown fault"), "part": part_name(e[lay["EL_AXIS"]]),
                    "program": prog, "line": int.from_bytes(e[lay["EL_LINE"]:lay["EL_LINE"] + 2], "little")
                    if prog else None})
    return {"boots": None if header_damaged else int.from_bytes(head[lay["ELOG_BOOTS"]:lay["ELOG_BOOTS"] + 2],
                                                                "little"),
            "entries": out, "damaged": damaged, "header_damaged": header_damaged}


def text(log: dict | None) -> str:
    if log is None:
        return "no fault log in this store (not laid out by a ROM that keeps one)\n"
    n = len(log["entries"])
    lines = [f"fault log: {n} {'entry' if n == 1 else 'entries'} " +
             ("(its header damaged: these are the entries that are whole, as the firmware will count them)"
              if log["header_damaged"] else f"(power-ons counted: {log['boots']})")]
    for k, e in enumerate(log["entries"], 1):
        if e.get("damaged"):
            lines.append(f"{k:3}  (entry damaged)")
            continue
        where = f"{e['program']} line {e['line']}" if e["program"] else "-"
        part = f"{e['part']}: " if e["part"] else ""
        lines.append(f"{k:3}  power-on {e['power_on']:3}  {e['time_s']:9.2f} s  {where:16}  {part}{e['fault']}")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scara86 elog", description=__doc__.split("\n\n")[0])
    ap.add_argument("--nvram", default="scara86.nvram", help="the CMOS RAM file (default ./scara86.nvram)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    size = next(r.size for r in B.MAIN_MEMORY if r.name == "nvram")
    try:
        with open(args.nvram, "rb") as f:
            data = f.read(size + 1)
    except OSError as e:
        print(f"scara86 elog: {args.nvram}: {e.strerror}", file=sys.stderr)
        return 2
    if len(data) != size:
        print(f"scara86 elog: {args.nvram}: {len(data)} bytes, not a {size}-byte CMOS store", file=sys.stderr)
        return 2
    log = entries(data)
    print(json.dumps(log, indent=1) if args.json else text(log), end="" if not args.json else "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
