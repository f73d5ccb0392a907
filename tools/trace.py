"""The I/O trace: every access and interrupt event of both CPUs, as JSON lines.

    scara86 boot ... --trace FILE.jsonl [--trace-filter EXPR ...]
    scara86 trace FILE.jsonl [EXPR ...] [--summary]

One JSON object per line, in emulated time order (`emulator/probe.py` says
what each kind of record is):

    {"t_ns":17385091,"cpu":"i8085","cycle":53407,"pc":"004C","kind":"mem","space":"mem",
     "addr":32800,"value":0,"width":1,"dir":"w","dev":"dual-port RAM","reg":"DP_TICKS"}
    {"t_ns":57948000,"cpu":"i8086","cycle":289740,"pc":"F000:00BD","kind":"ack",
     "line":"IRQ0","vector":32}

A filter expression is a set of terms separated by spaces; a record is kept
when it passes every term (and every `--trace-filter` given):

    cpu=i8086            the CPU (8086 and 8085 work too)
    kind=io,mem,irq      record kinds: io mem irq ack eoi ret
    dev=console,pic      the device and register ("8251A console / status"),
                         or the interrupt line, contains one of these (any case)
    line=IRQ0,RST7.5     interrupt records of these lines
    addr=0x80-0x85,E0094h   addresses or inclusive ranges (hex with 0x
                         or h, else decimal)
    dir=w                reads (r) or writes (w)

Values within a term are alternatives (comma-separated).  What a filter
cannot keep is not even tapped, down to single registers and lines:
`cpu=8085 dev=DAC` taps the 8085's writes of the three DAC registers and
nothing else, so a narrow filter costs little (docs/instruments.md has
the figures).  A FILE ending in .gz is written gzip-compressed (a tenth of
the size), and read back as it is by `scara86 trace` and `scara86 plot`.
"""
from __future__ import annotations

import argparse
import gzip
import json
import sys
import zlib

KINDS = ("io", "mem", "irq", "ack", "eoi", "ret")
FIELDS = ("cpu", "kind", "dev", "line", "addr", "dir")
_CPUS = {"i8086": "i8086", "8086": "i8086", "i8085": "i8085", "8085": "i8085"}


class FilterError(ValueError):
    pass


def _number(text: str, term: str) -> int:
    t = text.strip().lower()
    try:
        if t.startswith("0x"):
            return int(t, 16)
        if t.endswith("h"):
            return int(t[:-1], 16)
        return int(t, 10)
    except ValueError:
        raise FilterError(f"trace filter '{term}': '{text}' is not a number (decimal, 0x.. or ..h)") from None


class TraceFilter:
    """The terms of one or more filter expressions, ANDed."""

    def __init__(self, exprs=()):
        self.terms = []                       # (field, alternatives)
        for expr in exprs:
            for term in expr.split():
                self._add(term)

    def _add(self, term: str) -> None:
        field, eq, values = term.partition("=")
        field = field.strip().lower()
        if not eq or not values:
            raise FilterError(f"trace filter '{term}': expected FIELD=VALUE[,VALUE...] "
                              f"with FIELD one of {', '.join(FIELDS)}")
        if field not in FIELDS:
            raise FilterError(f"trace filter '{term}': unknown field '{field}' (one of {', '.join(FIELDS)})")
        alts = [v for v in values.split(",") if v]
        if field == "cpu":
            bad = [v for v in alts if v.lower() not in _CPUS]
            if bad:
                raise FilterError(f"trace filter '{term}': unknown CPU '{bad[0]}' (i8086 or i8085)")
            alts = {_CPUS[v.lower()] for v in alts}
        elif field == "kind":
            bad = [v for v in alts if v.lower() not in KINDS]
            if bad:
                raise FilterError(f"trace filter '{term}': unknown kind '{bad[0]}' (one of {', '.join(KINDS)})")
            alts = {v.lower() for v in alts}
        elif field == "dir":
            bad = [v for v in alts if v.lower() not in ("r", "w")]
            if bad:
                raise FilterError(f"trace filter '{term}': direction '{bad[0]}' is neither r nor w")
            alts = {v.lower() for v in alts}
        elif field == "addr":
            ranges = []
            for v in alts:
                lo, dash, hi = v.partition("-")
                a = _number(lo, term)
                b = _number(hi, term) if dash else a
                if b < a:
                    raise FilterError(f"trace filter '{term}': range {v} runs backwards")
                ranges.append((a, b))
            alts = ranges
        elif field == "line":
            alts = {v.upper() for v in alts}
        else:
            alts = [v.lower() for v in alts]
        self.terms.append((field, alts))

    def __call__(self, rec: dict) -> bool:
        for field, alts in self.terms:
            if field == "cpu" or field == "kind" or field == "dir":
                if rec.get(field) not in alts:
                    return False
            elif field == "line":
                if rec.get("line", "").upper() not in alts:
                    return False
            elif field == "addr":
                a = rec.get("addr")
                if a is None or not any(lo <= a <= hi for lo, hi in alts):
                    return False
            else:
                text = label(rec).lower()
                if not any(v in text for v in alts):
                    return False
        return True

    def may_keep(self, rec: dict) -> bool:
        """Whether a record with these fields (the others not known yet: a
        port, register or line the probe is about to tap) can pass."""
        kind = rec.get("kind")
        for field, alts in self.terms:
            if field in ("cpu", "kind", "dir"):
                if field in rec and rec[field] not in alts:
                    return False
                if field == "dir" and kind is not None and kind not in ("io", "mem"):
                    return False
            elif field == "line":
                if kind in ("io", "mem") or ("line" in rec and rec["line"].upper() not in alts):
                    return False
            elif field == "addr":
                if kind is not None and kind not in ("io", "mem"):
                    return False
                a = rec.get("addr")
                if a is not None and not any(lo <= a <= hi for lo, hi in alts):
                    return False
            elif ("dev" in rec and "reg" in rec) or "line" in rec:
                text = label(rec).lower()
                if not any(v in text for v in alts):
                    return False
        return True

    def _allowed(self, field, universe):
        out = set(universe)
        for f, alts in self.terms:
            if f == field:
                out &= set(alts)
        return out

    @property
    def needs(self) -> set:
        """The probe's sources that can produce a record this filter keeps."""
        kinds = self._allowed("kind", KINDS)
        cpus = self._allowed("cpu", ("i8086", "i8085"))
        if any(f == "line" for f, _ in self.terms):
            kinds -= {"io", "mem"}
        if any(f in ("addr", "dir") for f, _ in self.terms):
            kinds &= {"io", "mem"}
        need = set()
        if "io" in kinds:
            need.add("io")
        if "mem" in kinds:
            if "i8086" in cpus:
                need.add("dpram86")
            if "i8085" in cpus:
                need |= {"mmio", "dpram85"}
        for k in ("irq", "ack", "eoi", "ret"):
            if k in kinds:
                need.add(k)
        return need


def label(rec: dict) -> str:
    """What a record is about: 'dev / reg', or its interrupt line."""
    if "dev" in rec:
        return f"{rec['dev']} / {rec['reg']}"
    return rec.get("line", "")


_ORDER = ("t_ns", "cpu", "cycle", "pc", "kind", "space", "addr", "value", "width", "dir", "dev", "reg",
          "line", "level", "vector", "start_ns")


_FIELDS = tuple(k for k in _ORDER if k != "start_ns")
# one encoder for every record (json.dumps with separators builds a new one
# at each call, a tenth of a full trace's time)
_encode = json.JSONEncoder(separators=(",", ":")).encode


def as_json(rec: dict) -> str:
    """A record as one line of JSON, its fields in _ORDER."""
    out = {k: rec[k] for k in _FIELDS if k in rec}
    if "start_tick" in rec:
        from scara86.emulator.probe import ns
        out["start_ns"] = ns(rec["start_tick"])
    return _encode(out)


class TraceWriter:
    """The probe's sink for `--trace`: the records a filter keeps, one JSON line each."""

    def __init__(self, path: str, flt: TraceFilter | None = None):
        self.filter = flt or TraceFilter()
        self.needs = self.filter.needs
        self.may_keep = self.filter.may_keep
        self.path = path
        self.count = 0
        if path.endswith(".gz"):
            # level 1: most of the size gone for little of the time (the
            # records repeat their field names and devices)
            self._f = gzip.open(path, "wt", encoding="ascii", compresslevel=1)
        else:
            self._f = open(path, "w", encoding="ascii", buffering=1 << 20)

    def record(self, rec: dict) -> None:
        if self.filter(rec):
            self._f.write(as_json(rec))
            self._f.write("\n")
            self.count += 1

    def close(self) -> None:
        self._f.close()


# --- reading a trace --------------------------------------------------------
class TraceFormatError(ValueError):
    pass


def open_text(path: str):
    """A trace (or any text file) for reading, gzip-compressed or not (by
    its first bytes, whatever its name)."""
    with open(path, "rb") as f:
        magic = f.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="ascii", errors="replace")
    return open(path, encoding="ascii", errors="replace")


def read(path: str):
    """The records of a trace file, one dict each; a line that is not a
    record is an error naming the file and line."""
    with open_text(path) as f:
        n = 0
        lines = iter(f)
        while True:
            try:
                line = next(lines)
            except StopIteration:
                return
            except (EOFError, zlib.error):
                raise TraceFormatError(f"{path}: the compressed trace ends short after line {n} (the run "
                                       "was stopped before it closed the file): the records above are all") from None
            n += 1
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError as e:
                raise TraceFormatError(f"{path}:{n}: not a JSON record ({e.msg})") from None
            if not isinstance(rec, dict) or "t_ns" not in rec or rec.get("kind") not in KINDS:
                raise TraceFormatError(f"{path}:{n}: not a trace record (needs t_ns and a kind of {', '.join(KINDS)})")
            yield rec


def _t(t_ns: int) -> str:
    return f"{t_ns // 1_000_000_000}.{t_ns % 1_000_000_000:09d}"


def text_line(rec: dict) -> str:
    """One record as a readable line."""
    head = f"{_t(rec['t_ns'])} s  {rec['cpu']} {rec.get('cycle', 0):>11}  {rec.get('pc') or '':>9}  "
    k = rec["kind"]
    if k in ("io", "mem"):
        w = rec.get("width", 1)
        addr = f"{rec['addr']:02X}h" if k == "io" else f"{rec['addr']:0{5 if rec['cpu'] == 'i8086' else 4}X}h"
        arrow = "->" if rec["dir"] == "w" else "<-"
        return f"{head}{k:3} {rec['dir']} {addr:>6} {arrow} {rec['value']:0{2 * w}X}h  {label(rec)}"
    if k == "irq":
        return f"{head}irq {rec['line']} {'raised' if rec['level'] else 'lowered'}"
    if k == "ack":
        v = rec.get("vector")
        return f"{head}ack {rec['line']}" + (f", vector {v:02X}h" if v is not None else "")
    if k == "eoi":
        return f"{head}eoi {rec['line']}"
    start = rec.get("start_ns")
    took = f" after {(rec['t_ns'] - start) / 1000:.1f} us" if start is not None else ""
    return f"{head}ret {rec['line']} handler returned{took}"


def summary(records) -> str:
    """Counts per device / register (and direction) and per interrupt event,
    with the first and last time of each."""
    rows = {}
    total = 0
    first = last = None
    for rec in records:
        total += 1
        t = rec["t_ns"]
        first = t if first is None else first
        last = t
        k = rec["kind"]
        if k in ("io", "mem"):
            key = ("access", rec["cpu"], label(rec), rec["dir"])
        else:
            key = ("interrupt", rec["cpu"], rec["line"], k if k != "irq" else ("raised" if rec["level"] else "lowered"))
        row = rows.get(key)
        if row is None:
            rows[key] = [1, t, t]
        else:
            row[0] += 1
            row[2] = t
    if not total:
        return "no records\n"
    out = [f"{total} records from {_t(first)} s to {_t(last)} s", ""]
    for section, title in (("access", "accesses (device / register, r/w)"), ("interrupt", "interrupts (line, event)")):
        keys = sorted((k for k in rows if k[0] == section), key=lambda k: (k[1], k[2], k[3]))
        if not keys:
            continue
        out.append(f"{title}:")
        out.append(f"  {'cpu':5}  {'what':44} {'':7} {'count':>9}  {'first (s)':>13}  {'last (s)':>13}")
        for k in keys:
            n, a, b = rows[k]
            out.append(f"  {k[1]:5}  {k[2]:44} {k[3]:7} {n:9}  {_t(a):>13}  {_t(b):>13}")
        out.append("")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scara86 trace", description="print an I/O trace (scara86 boot --trace) "
                                 "as readable lines, or its summary", epilog=FILTER_HELP,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file", help="a trace written by --trace (FILE.jsonl, or FILE.jsonl.gz compressed)")
    ap.add_argument("filters", nargs="*", metavar="FIELD=VALUES",
                    help="keep records passing every term (below)")
    ap.add_argument("--summary", action="store_true",
                    help="counts per device/register and per interrupt, with first and last time")
    args = ap.parse_args(argv)
    try:
        flt = TraceFilter(args.filters)
        recs = (r for r in read(args.file) if flt(r))
        if args.summary:
            sys.stdout.write(summary(recs))
        else:
            out = sys.stdout
            for r in recs:
                out.write(text_line(r) + "\n")
    except (FilterError, TraceFormatError) as e:
        print(f"scara86 trace: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"scara86 trace: cannot read {args.file}: {e.strerror or e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    return 0


FILTER_HELP = "filters: a filter expression" + __doc__.split("A filter expression", 1)[1]
