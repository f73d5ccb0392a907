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
    one's T-states.  The machine runs in 10 us quanta meanwhile (the 8085
    stops often enough to see TICKX), then gets its quantum back."""
    core = machine.servo.core
    tickx = tickx_address(servo_map_path)
    starts = []
    real = core._take
    core._take = lambda which: (which == "rst75" and starts.append(core.t), real(which))
    saved = machine.quantum
    machine.quantum = 3_840_000_000 // 100_000
    out = []
    try:
        while len(out) < ticks:
            machine.run(machine.clock.now + machine.quantum)
            if core.pc == tickx and starts:
                out.append(core.t - starts[-1] + TAIL_T)
                starts.clear()
    finally:
        core._take = real
        machine.quantum = saved
    return out


def default_map() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.join(os.path.dirname(here), "firmware", "images", "servo.map.json")
