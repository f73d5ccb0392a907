"""The whole controller with the arm and its work cell in MuJoCo, driven
from the console as an operator would: a helper for the motion tests (and
the benchmarks), with a recorder of what MuJoCo and the servo board do at
every physics step."""
from __future__ import annotations

import json
import math
import struct

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from scara86.sim.arm import POWER_ON_POSE, Arm
from tests.conftest import MAIN_ROM

SERVO_ROM = MAIN_ROM.with_name("servo.rom")
L = B.DPRAM_LAYOUT
A = B.DPRAM_AXIS


class Sample:
    """One physics step: time (s), the tool (x, y, z mm above the table,
    roll deg), the joints and their speeds, and the 8085's four setpoints."""
    __slots__ = ("t", "tool", "q", "qdot", "setpoint")

    def __init__(self, t, tool, q, qdot, setpoint):
        self.t, self.tool, self.q, self.qdot, self.setpoint = t, tool, q, qdot, setpoint


class Cell:
    def __init__(self, blocks=0, initial=POWER_ON_POSE):
        self.m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                         servo_rom=load_servo(str(SERVO_ROM)), arm=Arm(initial=initial, blocks=blocks))
        self.s = ConsoleSession(self.m)
        self.arm = self.m.bridge.arm
        self.samples = None
        self.every = 1
        self.m.bridge.observers.append(self._watch)
        syms = json.load(open(SERVO_ROM.with_name("servo.map.json")))["symbols"]
        self._frac = [int(syms["RAMAX"]["addr"], 16) + int(syms["R_FRAC"]["addr"], 16) + 16 * a for a in range(4)]

    def setpoint(self, axis: int) -> int:
        """The 8085's interpolated setpoint, in 1/256 counts (16 + 8 bits)."""
        at = L["DP_AXIS"] + A["AX_SIZE"] * axis + A["AX_SETPT"]
        whole = struct.unpack("<H", bytes(self.m.servo.dpram[at:at + 2]))[0]
        return whole << 8 | self.m.servo.core.mem[self._frac[axis]]

    def _watch(self, bridge):
        if self.samples is not None and bridge.steps % self.every == 0:
            arm = bridge.arm
            t = arm.tool()
            self.samples.append(Sample(arm.time, (t["x"], t["y"], t["z"], t["roll"]), arm.q(), arm.qdot(),
                                       [self.setpoint(a) for a in range(4)]))

    def record(self, every=1):
        """Keep a Sample every `every` physics steps from now on."""
        self.samples = []
        self.every = every

    def script(self, lines, seconds=120) -> str:
        start = len(self.s.transcript)
        ok = self.s.run_script(lines, self.m.clock.now + int(seconds * MASTER_HZ))
        assert ok, self.s.transcript[-600:]
        return self.s.transcript[start:]

    def program(self, name, lines):
        return self.script([f"EDIT {name}"] + list(lines) + ["E"])

    def run_for(self, seconds):
        self.m.run(self.m.clock.now + int(seconds * MASTER_HZ))

    @property
    def now(self) -> float:
        return self.m.clock.now / MASTER_HZ


def deviation_from_line(points, a, b):
    """Each point's distance (mm) from the straight line through a and b (x, y)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    return [abs((p[0] - a[0]) * dy - (p[1] - a[1]) * dx) / n for p in points]
