"""Emulated 8086 speed: clocks emulated per wall-clock second while busy.

1. The firmware itself: the committed ROM boots and the console script
   types long lines, which the monitor echoes and answers (C code, the
   assembly console driver, its polled transmitter);
2. a C-shaped loop (frame set-up, [BP+disp] operands, memory increments,
   a counted branch) from a small ROM, never halting.

Prints the emulated MHz (8086 clocks per wall second; a real one runs at
5 MHz) and the instructions per second.

    python benchmarks/emulated_mhz.py
"""
from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator.clock import MASTER_HZ  # noqa: E402
from scara86.emulator.console import ConsoleSession  # noqa: E402
from scara86.emulator.machine import Machine  # noqa: E402
from scara86.emulator.symbols import SymbolMap  # noqa: E402
from tests.conftest import MAIN_ROM, make_rom  # noqa: E402


def firmware_session():
    rom = MAIN_ROM.read_bytes()
    m = Machine(rom, symbols=SymbolMap.beside(str(MAIN_ROM)))
    s = ConsoleSession(m)
    lines = ["THE QUICK BROWN FOX JUMPS OVER THE LAZY DOG 0123456789 " * 1 + "X" * 14] * 40
    t0 = time.perf_counter()
    s.run_script(lines, 120 * MASTER_HZ)
    wall = time.perf_counter() - t0
    cpu = m.main.cpu
    return "firmware console session", cpu.busy_cycles, cpu.instructions, wall, m.clock.now / MASTER_HZ


# A C-shaped loop, never halting (what bcc makes of a small function call).
C_LOOP = bytes([
    0xB8, 0x00, 0x00, 0x8E, 0xD8, 0x8E, 0xD0, 0xBC, 0x00, 0x10,   # DS = SS = 0, SP = 1000h
    0xB9, 0xFF, 0xFF,                                             # MOV CX,FFFFh
    # loop:
    0x55,                    # PUSH BP
    0x89, 0xE5,              # MOV BP,SP
    0x8B, 0x46, 0x04,        # MOV AX,[BP+4]
    0x03, 0x46, 0x06,        # ADD AX,[BP+6]
    0xA3, 0x00, 0x05,        # MOV [0500h],AX
    0xFF, 0x06, 0x02, 0x05,  # INC WORD [0502h]
    0x5D,                    # POP BP
    0xE8, 0x05, 0x00,        # CALL sub
    0x49,                    # DEC CX
    0x75, 0xE9,              # JNZ loop
    0xEB, 0xE7,              # JMP loop (CX = 0: 65536 more)
    # sub:
    0xD1, 0xE0,              # SHL AX,1
    0xC3,                    # RET
])


def c_shaped_loop():
    m = Machine(make_rom(C_LOOP))
    t0 = time.perf_counter()
    m.run(2 * MASTER_HZ)
    wall = time.perf_counter() - t0
    cpu = m.main.cpu
    return "C-shaped loop (no HLT)", cpu.busy_cycles, cpu.instructions, wall, m.clock.now / MASTER_HZ


def main() -> int:
    print(f"{'workload':<28}{'busy clocks':>14}{'instructions':>14}{'wall s':>9}"
          f"{'emulated MHz':>14}{'insns/s':>12}{'emulated s':>12}")
    for name, busy, insns, wall, emu in (firmware_session(), c_shaped_loop()):
        print(f"{name:<28}{busy:>14}{insns:>14}{wall:>9.2f}{busy / wall / 1e6:>14.2f}"
              f"{insns / wall:>12.0f}{emu:>12.2f}")
    print("(a real 8086 on this board: 5.00 MHz)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
