"""The 8085 core on a loop whose variables share its 256-byte page, against
the same loop with them in another page, in one run.

Hand-written 8085 code and the classic test programs keep their variables
beside their code; a write into a page that holds compiled code goes
through the core's slow path, which drops only the blocks whose bytes it
hits (and none when the byte keeps its value).  Prints each loop's 8085
instructions per wall second and the ratio (issue 14's target: at least
70 % of the separated loop's speed).

    python benchmarks/i8085_shared_page.py
"""
from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator.cpu.i8085 import I8085  # noqa: E402
from scara86.tools.asm85 import assemble  # noqa: E402

LOOP = """
        ORG 0100H
START:  LXI SP,0F000H
        MVI B,0
LOOP:   LDA COUNT
        INR A
        STA COUNT
        LHLD SUM
        MOV E,A
        MVI D,0
        DAD D
        SHLD SUM
        LDA FLAGS
        XRI 1
        STA FLAGS
        DCR B
        JNZ LOOP
        JMP LOOP
"""
T_STATES = 30_000_000         # ten emulated seconds of a 3.072 MHz 8085, near enough


def run(data_at: int) -> float:
    src = LOOP + f"""
        ORG {data_at:04X}H
COUNT:  DB 0
SUM:    DW 0
FLAGS:  DB 0
"""
    img = assemble(src).image(size=0x10000, base=0)
    mem = bytearray(img)
    cpu = I8085(mem)
    cpu.pc = 0x0100
    t0 = time.perf_counter()
    cpu.run(T_STATES)
    wall = time.perf_counter() - t0
    return cpu.icount / wall


def main() -> int:
    apart = run(0x4000)
    shared = run(0x0180)                    # the loop's own page
    print(f"  data in another page:     {apart / 1e6:5.2f} million 8085 instructions per second")
    print(f"  data in the loop's page:  {shared / 1e6:5.2f} million 8085 instructions per second")
    print(f"  shared / apart: {100 * shared / apart:.0f} % (target >= 70 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
