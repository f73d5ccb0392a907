"""The work cell around the arm, as the controller's inputs see it: the
infeed nest where upstream delivers blocks, and its part sensor.

The sensor is a light barrier across the nest (MuJoCo's rangefinder from an
eye beside it, at half a block's height): its output `part` is on while
something stands in the nest, and drives external input
`board.PART_SENSOR_INPUT` through the board's netlist (board.WIRES).  A
script's `@part [at T]` has upstream drop the next block in (`deliver`).
"""
from __future__ import annotations

from scara86.emulator.wiring import Lines

from . import params as P


class CellError(RuntimeError):
    pass


class WorkCell(Lines):
    PART = "work cell"
    OUTPUTS = {"part": "on_part"}

    def __init__(self, arm, name: str = "cell"):
        self.name = name
        self.arm = arm
        self.on_part = None        # callback(level): the part sensor's output
        self.part = False
        self.delivered = 0
        self.arrivals = []         # emulated times of the deliveries (s), for reports

    def deliver(self, when_s: float) -> None:
        """Upstream drops the next block into the nest."""
        if self.delivered >= self.arm.parts:
            raise CellError(f"upstream has no block left to deliver (it had {self.arm.parts})")
        self.arm.drop_part(self.delivered, *P.INFEED)
        self.delivered += 1
        self.arrivals.append(round(when_s, 6))

    def observe(self, bridge) -> None:
        """After every physics step: the beam interrupted or not."""
        d = self.arm.part_range()
        seen = 0.0 <= d < P.PART_EYE_RANGE
        if seen != self.part:
            self.part = seen
            if self.on_part:
                self.on_part(seen)
