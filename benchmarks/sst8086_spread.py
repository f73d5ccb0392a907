"""How close the 8086 cycle model comes to silicon, per instruction class.

Runs every SingleStepTests/8086 vector (testdata/sst8086) through the
model (emulator.cpu.timing8086's clocks through the bus interface unit,
biu8086, from the vector's full queue: test_timing8086.model_clocks) and
prints, per class and in total, how many
vectors the model gets exact, within 1, within 2, within 5, and worse
(cumulative shares per class), then the opcodes it misses most.  With
--shape, for the opcodes named (the vectors' keys: 8B, F7.4, ...) the
silicon - model differences by the instruction's shape as the vector
starts it -- IP's parity (the queue holds 6 bytes at an even IP, 5 at an
odd one), prefixes, length without them, the EA's clocks, an odd word:
where the fetches fall against the EU's bus cycles.

    python benchmarks/sst8086_spread.py [--shape KEY ...]
"""
from __future__ import annotations

import argparse
import collections
import gzip
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator.cpu import timing8086 as T  # noqa: E402
from tests.emulator.cpu.test_timing8086 import CLASSES, class_of, model_clocks  # noqa: E402

TESTDATA = os.environ.get("SCARA86_TESTDATA", os.path.join(ROOT, "testdata"))



def bucket(diff: int) -> str:
    a = abs(diff)
    return ("exact" if a == 0 else "within 1" if a <= 1 else "within 2" if a <= 2 else
            "within 5" if a <= 5 else "worse")


WORST = 12



def shape(test) -> tuple:
    """(IP odd, prefixes, length after them, EA clocks or None, odd word)."""
    code = bytes(test["bytes"])
    regs = test["initial"]["regs"]
    t = T.decode(code)
    n = t.prefixes
    ea = odd = None
    if t.ea_xfers or t.ea_regs or (t.muldiv is not None and t.muldiv[2] is None and t.muldiv[5] is None):
        ea = T.decode(bytes([0x8A]) + code[n + 1:]).static - 8     # (MOV r8,m: 8 + EA)
        odd = int(t.word and bool((t.ea_disp + sum(regs[r] for r in t.ea_regs)) & 1))
    return regs["ip"] & 1, n, len(code) - n, ea, odd


def print_shapes(vectors, keys) -> None:
    for key in keys:
        if key not in vectors:
            print(f"{key}: no such vector file")
            continue
        by = collections.defaultdict(collections.Counter)
        for test in vectors[key]:
            by[shape(test)][test["cycles"] - model_clocks(test)] += 1
        print(f"{key} ({vectors[key][0]['name']}): silicon - model by (IP odd, prefixes, length, EA, odd word)")
        for k in sorted(by, key=str):
            print(f"  {str(k):<28} " + "  ".join(f"{d:+d}: {n}" for d, n in sorted(by[k].items())))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--shape", nargs="+", metavar="KEY", help="opcodes whose misses to break down by shape")
    args = ap.parse_args()
    vectors = json.load(gzip.open(os.path.join(TESTDATA, "sst8086", "tests-50.json.gz")))
    if args.shape:
        print_shapes(vectors, args.shape)
        return 0
    per = collections.defaultdict(collections.Counter)
    total = collections.Counter()
    misses = collections.defaultdict(list)          # opcode key -> |model - silicon| per vector
    for key, tests in vectors.items():
        for test in tests:
            mnem = T.decode(bytes(test["bytes"])).mnemonic
            cls = class_of(test)
            diff = model_clocks(test) - test["cycles"]
            b = bucket(diff)
            per[cls][b] += 1
            total[b] += 1
            misses[(key, mnem)].append(abs(diff))
    cols = ("exact", "within 1", "within 2", "within 5", "worse")
    print(f"{'class':<30}" + "".join(f"{c:>10}" for c in cols) + f"{'vectors':>9}  cumulative: exact / <=1 / <=2")
    rows = [(name, per[name]) for name, _ in CLASSES] + [("all", total)]
    for name, c in rows:
        n = sum(c.values()) or 1
        e, w1, w2 = c["exact"], c["exact"] + c["within 1"], c["exact"] + c["within 1"] + c["within 2"]
        print(f"{name:<30}" + "".join(f"{c[k]:>10}" for k in cols) + f"{sum(c.values()):>9}  "
              f"{100 * e / n:5.1f}% / {100 * w1 / n:5.1f}% / {100 * w2 / n:5.1f}%")
    worst = sorted(misses.items(), key=lambda kv: (-sum(kv[1]) / len(kv[1]), kv[0]))[:WORST]
    print(f"\nthe {WORST} opcodes missed most (mean / worst |model - silicon| clocks, vectors not exact):")
    for (key, mnem), d in worst:
        print(f"  {key:<6} {mnem:<10} {sum(d) / len(d):7.1f} {max(d):5d}   {sum(1 for x in d if x)}/{len(d)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
