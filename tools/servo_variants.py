"""Variants of the servo board's EPROM built from its own source, for the
servo-timing regression tools to catch: `slowed` is the committed servo
firmware with NOPs at the end of its tick handler (every path through
TICK comes by TICKX), i.e. a handler 4 T-states a NOP longer.

    python -m scara86.tools.servo_variants slowed OUT.rom [--nops N]

examples/sweep/slow_servo.rom is `slowed` with 50 NOPs (200 T-states);
tests/tools/test_sweep.py rebuilds it and compares the bytes.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

from scara86.resources import ROOT

SERVO_SOURCE = os.path.join(ROOT, "firmware", "servo")   # (a checkout's: a wheel holds no sources)
TICK_EXIT = "TICKX:  POP     H"


def slowed(out: str, nops: int = 50) -> str:
    """Assemble the servo ROM with `nops` NOPs where TICK returns into `out`."""
    if not os.path.isdir(SERVO_SOURCE):
        raise FileNotFoundError(f"{SERVO_SOURCE}: the servo firmware's source (a checkout has it; a wheel does not)")
    with tempfile.TemporaryDirectory() as d:
        for name in os.listdir(SERVO_SOURCE):
            if name.endswith(".asm"):
                shutil.copy(os.path.join(SERVO_SOURCE, name), d)
        tick = os.path.join(d, "servo_tick.asm")
        with open(tick) as f:
            src = f.read()
        if src.count(TICK_EXIT) != 1:
            raise ValueError(f"{tick}: expected one '{TICK_EXIT}' line to put the NOPs before")
        with open(tick, "w") as f:
            f.write(src.replace(TICK_EXIT, "TICKX:  NOP\n" + "        NOP\n" * (nops - 1) + "        POP     H"))
        for cmd in ([sys.executable, "-m", "scara86.tools.genheader", d],
                    [sys.executable, "-m", "scara86.tools.asm85", os.path.join(d, "servo.asm"), "-I", d,
                     "-o", out, "--size", "0x2000", "--checksum"]):
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode:
                raise RuntimeError(f"{' '.join(cmd[2:4])}: {r.stdout}{r.stderr}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="servo_variants", description=__doc__.split("\n\n")[0])
    ap.add_argument("variant", choices=["slowed"])
    ap.add_argument("out", help="the image to write")
    ap.add_argument("--nops", type=int, default=50, help="NOPs before TICK's return (default 50)")
    a = ap.parse_args(argv)
    slowed(a.out, a.nops)
    print(f"{a.out}: the servo ROM with {a.nops} NOPs ({4 * a.nops} T-states) more in its tick handler")
    return 0


if __name__ == "__main__":
    sys.exit(main())
