"""8085 core speed on a servo-like loop.

The loop does per axis what a servo interrupt does: latch and read the
encoder through the memory-mapped servo I/O block, extend it, subtract it
from a setpoint, scale the error with the MUL16 routine (a P term), clamp,
and write the 12-bit DAC -- for 5 axes, forever, on the real servo board
(its memory map, its I/O block), never halting.

Prints 8085 instructions per wall second (the target is at least 3
million, about 10x a real 3.072 MHz 8085) and T-states per second against
the real chip's 3.072 million, for the reference (Python) core and the
native loop (emulator/cpu/i8085_native.py), which reads the encoders and
writes the DACs of this loop without leaving it.

    python benchmarks/i8085_speed.py
"""
from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator.clock import Clock  # noqa: E402
from scara86.emulator.cpu import fasthook  # noqa: E402
from scara86.emulator.servoboard import ServoBoard  # noqa: E402
from scara86.tools.asm85 import assemble  # noqa: E402

LOOP = """
        ORG 0
        LXI SP,3000H
AGAIN:  LXI H,0C000H          ; axis 0's slot
        MVI A,5
        STA 2800H             ; axes left
AXIS:   MOV A,M               ; encoder low: latches the count
        MOV E,A
        INX H
        MOV D,M               ; encoder high
        DCX H
        PUSH H
        LHLD 2802H            ; the setpoint
        MOV A,L
        SUB E
        MOV E,A
        MOV A,H
        SBB D
        MOV D,A               ; DE = error
        LXI B,12              ; the gain
        CALL MUL16            ; HL = 12 x error
        MOV A,H               ; clamp to 12 bits, offset binary
        ANI 0FH
        XRI 08H
        MOV D,A
        MOV E,L
        POP H
        INX H
        INX H
        MOV M,E               ; DAC low
        INX H
        MOV M,D               ; DAC high: convert
        LXI D,13
        DAD D                 ; the next axis' slot
        LDA 2800H
        DCR A
        STA 2800H
        JNZ AXIS
        JMP AGAIN
        INCLUDE 'mul16.asm'
"""


def measure(seconds: float = 3.0, native: bool = False):
    """Run the loop for `seconds` of 8085 time on the reference core (or the
    native loop): (board, instructions, T-states, wall s)."""
    src_file = os.path.join(ROOT, "firmware", "servo", "bench.asm")
    rom = assemble(LOOP, src_file).image(size=0x2000, base=0)
    with fasthook.path(not native):
        board = ServoBoard(Clock(), rom)
    assert board.core.native == native
    board.io.set_encoder(2, 1234)
    core = board.core
    if native:
        core.run(1000)                    # (the compiled loop loaded: not timed)
    t0 = time.perf_counter()
    core.run(int(seconds * 3_072_000))
    return board, core.icount, core.t, time.perf_counter() - t0


def main() -> int:
    for native in (False, True):
        board, icount, t, wall = measure(30.0 if native else 3.0, native)
        print(f"servo-like loop, {'native loop' if native else 'reference core'}: "
              f"{icount} instructions, {t} T-states in {wall:.2f} s wall")
        print(f"  {icount / wall / 1e6:.2f} million 8085 instructions per second (target >= 3)")
        print(f"  {t / wall / 3.072e6:.1f} x a real 3.072 MHz 8085")
        print(f"  DAC of axis 2 at the end: {board.io.dac_volts(2):+.3f} V; faults: {len(board.faults)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
