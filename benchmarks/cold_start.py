"""A first run against the second: a fresh clone of this repository into a
temporary folder, with a user cache as empty as a new machine's
(SCARA86_CACHE_DIR), then:

- the install step's `scara86 warm` (what `make` runs after pip), then the
  clone's first demo and its second: their ratio (the goal: <= 1.2);
- a second clone of the same commit in another folder, sharing that cache:
  its first demo (compiled code is found by content, not by path);
- the same first demo with no warm-up at all (an empty cache again): what a
  user who skips the install step waits, said by the console at a terminal;
- start-up alone, `scara86 boot --seconds 0`, warm (the goal: < 1.5 s).

Each figure is the whole process's wall time, start-up included.  The
clones run on this checkout's virtual environment with their own code
first on the path (checked: the import comes from the clone).

    python benchmarks/cold_start.py [--keep]
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def clone(where: str) -> str:
    subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", ROOT, where], check=True)
    return where


def run(checkout: str, cache: str, *args: str) -> tuple:
    """(wall s, stderr) of `scara86 ARGS` from `checkout`'s code."""
    env = {**os.environ, "PYTHONPATH": checkout, "SCARA86_CACHE_DIR": cache}
    env.pop("SCARA86_REFERENCE", None)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", *args], cwd=checkout, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1) or (args[0] == "demo" and r.returncode):
        raise SystemExit(f"scara86 {' '.join(args)} in {checkout} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return wall, r.stdout + r.stderr


def from_clone(checkout: str) -> None:
    env = {**os.environ, "PYTHONPATH": checkout}
    got = subprocess.run([sys.executable, "-c", "import scara86.emulator.jitcache as j; print(j._ROOT)"],
                         cwd=checkout, env=env, capture_output=True, text=True, check=True).stdout.strip()
    if os.path.realpath(got) != os.path.realpath(checkout):
        raise SystemExit(f"the clone's run imports {got}, not {checkout}")


def factor(text: str) -> str:
    m = re.search(r"x(\d+\.\d+) real time", text)
    return f" (the demo's x{m.group(1)} real time)" if m else ""


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="scara86-cold-")
    try:
        a = clone(os.path.join(tmp, "a"))
        b = clone(os.path.join(tmp, "b"))
        from_clone(a)
        cache = os.path.join(tmp, "cache")
        demo = ("demo", "--nvram", "none")

        warm_s, _ = run(a, cache, "warm")
        first, out1 = run(a, cache, *demo)
        second, out2 = run(a, cache, *demo)
        other, out3 = run(b, cache, *demo)
        boot0 = min(run(a, cache, "boot", "--seconds", "0", "--nvram", "none")[0] for _ in range(3))
        bare, out0 = run(a, os.path.join(tmp, "empty-cache"), *demo)

        print(f"fresh clone, install step (scara86 warm): {warm_s:6.1f} s")
        print(f"  first demo                          : {first:6.1f} s{factor(out1)}")
        print(f"  second demo                         : {second:6.1f} s{factor(out2)}")
        print(f"  first / second                      : {first / second:6.2f}   (goal <= 1.2)")
        print(f"another clone, same commit, first demo: {other:6.1f} s{factor(out3)}  "
              f"(/ second: {other / second:.2f})")
        print(f"no warm-up, empty cache, first demo   : {bare:6.1f} s{factor(out0)}  "
              f"(/ second: {bare / second:.2f}: the compile a skipped install step costs)")
        print(f"start-up, boot --seconds 0 (best of 3): {boot0:6.2f} s   (goal < 1.5)")
    finally:
        if args.keep:
            print(f"kept: {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
