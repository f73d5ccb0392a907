"""Where the bus interface unit's fitted constants come from, and whether
they still hold: a coordinate descent over eu8086's placements (and, with
--rules, biu8086.Rules' clock constants) on the SingleStepTests/8086
vectors' exact count.

Each placement is tried over a small range with the others fixed, on the
vectors of the opcodes it serves (a rule constant: on all 16,050); the
best value is kept, until a pass changes nothing.  Prints every change it
would make and the exact count before and after; nothing is written back
(the constants are edited by hand, with their comment).  With the
committed constants it should print no change.

    python benchmarks/biu8086_fit.py [--rules] [--set NAME=VALUE ...]

--set changes a Rules constant before the descent (to ask what another
rule would give once the placements follow it).
"""
from __future__ import annotations

import argparse
import gzip
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator.cpu import biu8086 as B  # noqa: E402
from scara86.emulator.cpu import eu8086 as E  # noqa: E402
from tests.emulator.cpu.test_timing8086 import model_clocks  # noqa: E402

TESTDATA = os.environ.get("SCARA86_TESTDATA", os.path.join(ROOT, "testdata"))


def _op(key: str) -> int:
    return int(key[:2], 16)


def _ops(*ops):
    return lambda key: _op(key) in ops


def _jcc(key):
    return 0x60 <= _op(key) <= 0x7F


# (table in eu8086, index into it, values tried, the vectors it serves)
PLACEMENTS = (
    [("JUMP", (op, i), range(0, 7), _ops(op)) for op in (0xEB, 0xE9, 0xEA) for i in (0, 1)]
    + [("JCC", ("Jcc", i), range(0, 7), _jcc) for i in range(3)]
    + [("JCC", (op, i), range(0, 7), _ops(op)) for op in (0xE0, 0xE1, 0xE2, 0xE3) for i in range(3)]
    + [("CALL_NEAR", (i,), range(0, 7), _ops(0xE8)) for i in range(3)]
    + [("RET", (i,), range(0, 6), _ops(0xC3, 0xC1)) for i in range(3)]
    + [("RET_IMM", (i,), range(0, 7), _ops(0xC2, 0xC0)) for i in range(2)]
    + [("RETF", (i,), range(0, 7), _ops(0xCB, 0xC9)) for i in range(3)]
    + [("PUSH", (), range(0, 6), lambda k: _op(k) in E.PUSH_OPS)]
    + [("POP", (i,), range(0, 4), lambda k: _op(k) in E.POP_OPS) for i in range(2)]
    + [("READ_AFTER_EA", (), range(0, 4), lambda k: True), ("READ_TAIL", (), range(4, 9), lambda k: True)]
    + [("CALL_FAR", (i,), range(0, 5), _ops(0x9A)) for i in range(4)]
    + [("JUMP_INDIRECT", (m, i), range(0, 5), lambda k: k == "FF.4") for m in (False, True) for i in range(2)]
    + [("CALL_INDIRECT", (m, i), range(0, 5), lambda k: k == "FF.2") for m in (False, True) for i in range(3)]
    + [("FAR_READS", (r, i), range(0, 5), (lambda r: lambda k: k == f"FF.{r}")(r)) for r in (3,) for i in range(2)]
    + [("FAR_READS", (None, i), range(0, 5), _ops(0xC4, 0xC5)) for i in range(2)]
    + [("JUMP_FAR_MEMORY", (i,), range(0, 5), lambda k: k == "FF.5") for i in range(4)]
    + [("CALL_FAR_MEMORY", (i,), range(0, 5), lambda k: k == "FF.3") for i in range(3)]
    + [("LOAD_POINTER_AFTER", (), range(0, 5), _ops(0xC4, 0xC5))]
    + [("PUSH_MEMORY", (i,), range(0, 7), lambda k: k in ("FF.6", "FF.7")) for i in range(2)]
    + [("PUSH_REGISTER", (), range(0, 7), lambda k: k in ("FF.6", "FF.7"))]
    + [(name, (i,), range(0, 7), _ops(0x8F)) for name in ("POP_MEMORY", "POP_REGISTER") for i in range(2)]
    + [("WRITE_OPS", (op,), range(3, 9), _ops(op)) for op in (0x88, 0x89, 0xC6, 0xC7, 0x8C)]
    + [("RMW_WRITE", (), range(2, 9), lambda k: True), ("LOAD_TO_IMMEDIATE", (), range(0, 5), lambda k: True),
       ("DONE_TO_IMMEDIATE", (), range(0, 5), _ops(0xC6, 0xC7))]
    + [("INT_ENTRY", (op,), range(0, 10), _ops(op)) for op in (0xCD, 0xCC, 0xCE)]
    + [("INTERRUPT", (i,), range(0, 7), _ops(0xCD, 0xCC, 0xCE)) for i in range(6)]
    + [("IN", (op, i), range(0, 5), _ops(op)) for op in (0xE4, 0xE5, 0xEC, 0xED) for i in range(2)]
    + [("OUT", (op,), range(0, 6), _ops(op)) for op in (0xE6, 0xE7, 0xEE, 0xEF)]
    + [("LODS", (0,), range(0, 7), _ops(0xAC, 0xAD)), ("SCAS", (0,), range(0, 6), _ops(0xAE, 0xAF)),
       ("STOS", (0,), range(0, 6), _ops(0xAA, 0xAB)), ("STOS", (1,), range(0, 6), _ops(0xAA, 0xAB)),
       ("XLAT", (0,), range(0, 6), _ops(0xD7))]
)
RULES = dict(delay=range(1, 5), room=range(3, 6))


def _get(table, path):
    v = getattr(E, table)
    if not path:
        return v
    if table == "JCC" and path[0] == "Jcc":
        return v[0x75][path[1]]
    if isinstance(v, dict):
        return v[path[0]] if len(path) == 1 else v[path[0]][path[1]]
    return v[path[0]]


def _put(table, path, value):
    v = getattr(E, table)
    if not path:
        setattr(E, table, value)
        return
    if isinstance(v, dict) and len(path) == 1:
        v[path[0]] = value
        return
    if isinstance(v, dict):
        for op in (range(0x60, 0x80) if path[0] == "Jcc" else (path[0],)):
            t = list(v[op])
            t[path[1]] = value
            v[op] = tuple(t)
    else:
        t = list(v)
        t[path[0]] = value
        setattr(E, table, tuple(t))


class Fit:
    def __init__(self, vectors):
        self.vectors = vectors
        self.keys = [[k for k in vectors if serves(k)] for _, _, _, serves in PLACEMENTS]

    def exact(self, keys=None):
        return sum(model_clocks(x) == x["cycles"] for k in (keys or self.vectors) for x in self.vectors[k])

    def placements(self) -> list:
        changes = []
        while True:
            moved = False
            for (table, path, values, _), keys in zip(PLACEMENTS, self.keys):
                if not keys:
                    continue
                now = _get(table, path)
                best = (self.exact(keys), now)
                for v in values:
                    if v != now:
                        _put(table, path, v)
                        s = self.exact(keys)
                        if s > best[0]:
                            best = (s, v)
                _put(table, path, best[1])
                if best[1] != now:
                    moved = True
                    changes.append(f"eu8086.{table}{list(path)}: {now} -> {best[1]}")
            if not moved:
                return changes

    def rules(self) -> list:
        changes = []
        score = self.exact()
        moved = True
        while moved:
            moved = False
            for name, values in RULES.items():
                now = getattr(B.RULES, name)
                best = (score, now)
                for v in values:
                    if v != now:
                        setattr(B.RULES, name, v)
                        s = self.exact()
                        if s > best[0]:
                            best = (s, v)
                setattr(B.RULES, name, best[1])
                if best[1] != now:
                    moved = True
                    changes.append(f"biu8086.Rules.{name}: {now} -> {best[1]}")
                    changes += self.placements()
                    score = self.exact()
        return changes


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rules", action="store_true", help="descend over biu8086.Rules' constants too")
    ap.add_argument("--set", nargs="*", default=[], metavar="NAME=VALUE")
    args = ap.parse_args()
    vectors = json.load(gzip.open(os.path.join(TESTDATA, "sst8086", "tests-50.json.gz")))
    for kv in args.set:
        name, value = kv.split("=")
        setattr(B.RULES, name, int(value))
    fit = Fit(vectors)
    before = fit.exact()
    changes = fit.placements()
    if args.rules:
        changes += fit.rules()
    after = fit.exact()
    n = sum(len(v) for v in vectors.values())
    print(f"exact: {before} of {n} ({100 * before / n:.1f} %) with the constants as committed"
          + (" and the --set rules" if args.set else ""))
    for line in changes:
        print("  " + line)
    print(f"exact: {after} of {n} ({100 * after / n:.1f} %) after the descent"
          + ("" if changes else ": no change (a local optimum)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
