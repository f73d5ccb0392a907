"""How close the 8086 cycle model comes to silicon, per instruction class.

Runs every SingleStepTests/8086 vector (testdata/sst8086) through
emulator.cpu.timing8086 and prints, per class and in total, how many
vectors the model gets exact, within 2, within 5, and worse.

    python benchmarks/sst8086_spread.py
"""
from __future__ import annotations

import collections
import gzip
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from emulator.cpu import timing8086 as T  # noqa: E402
from tests.emulator.cpu.test_timing8086 import model_clocks  # noqa: E402

TESTDATA = os.environ.get("SCARA86_TESTDATA", os.path.join(ROOT, "testdata"))

CLASSES = [
    ("ALU / MOV / XCHG / LEA", lambda m: m in T.ALU or m in ("mov", "xchg", "lea", "test", "lds", "les", "nop",
                                                             "cbw", "cwd", "sahf", "lahf", "xlat", "salc")),
    ("INC / DEC / NEG / NOT", lambda m: m in ("inc", "dec", "neg", "not", "fe-alias")),
    ("stack (PUSH / POP)", lambda m: m in ("push", "pop", "pushf", "popf")),
    ("jumps and loops", lambda m: m in ("jcc", "jmp", "loop", "loopz", "loopnz", "jcxz")),
    ("CALL / RET / INT / IRET", lambda m: m in ("call", "ret", "retf", "int", "int3", "into", "iret")),
    ("shifts and rotates", lambda m: m in ("rol", "ror", "rcl", "rcr", "shl", "shr", "sal", "sar")),
    ("MUL / DIV", lambda m: m in ("mul", "imul", "div", "idiv", "aam", "aad")),
    ("string (incl. REP)", lambda m: m in ("movs", "cmps", "stos", "lods", "scas")),
    ("BCD adjust", lambda m: m in ("daa", "das", "aaa", "aas")),
    ("I/O", lambda m: m in ("in", "out")),
    ("flags, HLT, WAIT, ESC, LOCK", lambda m: True),
]


def bucket(diff: int) -> str:
    a = abs(diff)
    return "exact" if a == 0 else "within 2" if a <= 2 else "within 5" if a <= 5 else "worse"


def main() -> int:
    vectors = json.load(gzip.open(os.path.join(TESTDATA, "sst8086", "tests-50.json.gz")))
    per = collections.defaultdict(collections.Counter)
    total = collections.Counter()
    for tests in vectors.values():
        for test in tests:
            mnem = T.decode(bytes(test["bytes"])).mnemonic
            cls = next(name for name, pred in CLASSES if pred(mnem))
            b = bucket(model_clocks(test) - test["cycles"])
            per[cls][b] += 1
            total[b] += 1
    cols = ("exact", "within 2", "within 5", "worse")
    print(f"{'class':<30}" + "".join(f"{c:>10}" for c in cols) + f"{'vectors':>10}")
    for name, _ in CLASSES:
        c = per[name]
        print(f"{name:<30}" + "".join(f"{c[k]:>10}" for k in cols) + f"{sum(c.values()):>10}")
    n = sum(total.values())
    print(f"{'all':<30}" + "".join(f"{total[k]:>10}" for k in cols) + f"{n:>10}")
    cum2 = total["exact"] + total["within 2"]
    cum5 = cum2 + total["within 5"]
    print(f"\ncumulative: exact {total['exact']} ({100 * total['exact'] / n:.1f}%), "
          f"within 2 {cum2} ({100 * cum2 / n:.1f}%), within 5 {cum5} ({100 * cum5 / n:.1f}%), of {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
