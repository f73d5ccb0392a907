"""Servo interrupt timing: how long the 8085's 2 ms tick (RST 7.5) runs.

Measured on the emulated 8085, in T-states, from the interrupt's
acknowledge to the end of TICK (the RET after TICKX in the servo ROM's
symbol map).  The basis of the servo-timing regression tool to come.
"""
from __future__ import annotations

import json
import os

TAIL_T = 4 * 10 + 4 + 10          # TICKX: POP x4, EI, RET (data sheet T-states)


def tickx_address(servo_map_path: str) -> int:
    syms = json.load(open(servo_map_path))["symbols"]
    return int(syms["TICKX"]["addr"], 16)


def isr_durations(machine, ticks: int, servo_map_path: str) -> list:
    """Run `machine` until `ticks` servo interrupts have completed; return each
    one's T-states.  The core's compiled code at TICKX is wrapped so that
    reaching it is seen exactly, whatever the machine's quantum."""
    from emulator.cpu.i8085 import MAX_BLOCK
    core = machine.servo.core
    tickx = tickx_address(servo_map_path)
    starts, out = [], []
    real = core._take

    def take(which):
        if which == "rst75":
            starts.append(core.t)
        real(which)

    def watched(blk):
        inner = blk.fn

        def fn(cpu):
            if starts:
                out.append(cpu.t - starts[-1] + TAIL_T)
                starts.clear()
            inner(cpu)
        blk.fn = fn
        return blk

    core._take = take
    saved = {}
    for table, size in ((core._blocks, MAX_BLOCK), (core._singles, 1)):
        saved[id(table)] = table.get(tickx)
        table[tickx] = watched(core._compile(tickx, size))
    try:
        while len(out) < ticks:
            machine.run(machine.clock.now + machine.quantum)
    finally:
        core._take = real
        for table in (core._blocks, core._singles):
            if saved[id(table)] is None:
                table.pop(tickx, None)
            else:
                table[tickx] = saved[id(table)]
    return out[:ticks]


def default_map() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.join(os.path.dirname(here), "firmware", "images", "servo.map.json")
