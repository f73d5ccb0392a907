"""How a sweep scales with its workers: the example matrix
(examples/sweep/servo_gains.toml, or MATRIX) at -j 1, 2, ... up to the
cores, in one run: each one's wall time, cells per minute and its speed-up
over -j 1 against the ideal N (the goal: >= 0.9 N on N idle cores); and
the pool's per-cell overhead: one cell through the sweep at -j 1 against
the same cell run alone in a fresh process (sweep_cell.run_cell), which
pays the same imports and compiles once.

    python benchmarks/sweep_scaling.py [--matrix M.toml] [--only PATTERN]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLE = os.path.join(ROOT, "examples", "sweep", "servo_gains.toml")

ALONE = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
t0 = time.perf_counter()
from scara86.tools.sweep_matrix import load
from scara86.tools.sweep_cell import run_cell
m = load(sys.argv[2])
cell = m.only(sys.argv[3])[0]
run_cell(cell.params, m.seconds)
print(time.perf_counter() - t0)
"""


def sweep(matrix: str, jobs: int, only: str | None, out: str) -> float:
    cmd = [sys.executable, "-m", "scara86.tools.cli", "sweep", matrix, "-j", str(jobs), "--out", out]
    if only:
        cmd += ["--only", only]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if r.returncode not in (0, 1):
        raise SystemExit(f"sweep -j {jobs} failed:\n{r.stderr[-2000:]}")
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--matrix", default=EXAMPLE)
    ap.add_argument("--only", help="a subset of the cells (a regular expression)")
    a = ap.parse_args()
    sys.path.insert(0, ROOT)
    from scara86.tools.sweep_matrix import load
    m = load(a.matrix)
    cells = m.only(a.only)
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        first = "^" + re.escape(cells[0].name) + "$"
        alone = float(subprocess.run([sys.executable, "-c", ALONE, ROOT, a.matrix, first],
                                     capture_output=True, text=True, check=True).stdout)
        one = sweep(a.matrix, 1, first, os.path.join(tmp, "one"))
        walls = {}
        for j in range(1, cores + 1):
            walls[j] = sweep(a.matrix, j, a.only, os.path.join(tmp, f"j{j}"))
        with open(os.path.join(tmp, "j1", "results.jsonl")) as f:
            cell_wall = sum(json.loads(line)["wall_s"] for line in f)
    print(f"sweep scaling: {os.path.relpath(a.matrix, ROOT)}, {len(cells)} cells of {m.seconds:g} emulated s, "
          f"{cores} cores")
    for j, w in walls.items():
        print(f"  -j {j}: {w:6.1f} s wall, {60 * len(cells) / w:5.1f} cells a minute, speed-up "
              f"{walls[1] / w:.2f} (ideal {j}; {walls[1] / w / j:.0%} of it)")
    print(f"  the cells' own run time at -j 1: {cell_wall:.1f} s of {walls[1]:.1f} s "
          f"({walls[1] - cell_wall:.1f} s the pool's start and the results)")
    print(f"  one cell: {one:.1f} s through the sweep, {alone:.1f} s alone in a fresh process "
          f"(the pool's overhead on one cell: {one - alone:+.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
