"""How busy the 8086 is while it plans a move: MOVE (joint-interpolated)
and MOVES (a straight line, its inverse kinematics every 40 ms), at 100 %.
The planner must stay ahead of the servo board: above 100 % the setpoint
ring would run dry in mid-move (the figure `seg_starved` counts).

    python benchmarks/planner_load.py
"""
from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from tests.firmware.cell import Cell  # noqa: E402


def busy_during(cell, line: str) -> float:
    cpu = cell.m.main.cpu
    c0, b0 = cpu.cycles, cpu.busy_cycles
    cell.script([line])
    return 100 * (cpu.busy_cycles - b0) / (cpu.cycles - c0)


def main() -> int:
    c = Cell()
    c.script(["ZERO-RETURN", "LSET A = 500, 300, 50, 0", "LSET B = 600, -300, 80, 30"])
    for name, cmd in (("TOA", "MOVE A"), ("J", "MOVE B"), ("L", "MOVES A")):
        c.program(name, [cmd])
    c.script(["RUN TOA"])
    joint = busy_during(c, "RUN J")
    line = busy_during(c, "RUN L")
    starved = int.from_bytes(c.m.main.read_symbol("_seg_starved", 2), "little")
    print(f"8086 busy while it runs MOVE A->B: {joint:.0f} %, MOVES B->A: {line:.0f} % "
          f"(the whole run, settling included); moves in which the ring ran dry: {starved}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
