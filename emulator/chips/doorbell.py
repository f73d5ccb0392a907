"""The doorbell: a write to port C0h pulses RST 6.5 on the servo board.

A one-shot (a 74LS123 on a real board) fired by the port's write strobe;
the data written is ignored.  Reads are not decoded on the board, so they
see the open bus (FFh).
"""
from __future__ import annotations

from ..wiring import Lines


class Doorbell(Lines):
    PART = "doorbell"
    OUTPUTS = {"ring": "on_ring"}      # a pulse: called with True, then False

    def __init__(self, name: str = "doorbell"):
        self.name = name
        self.rings = 0
        self.on_ring = None       # callback(level): the pulse

    @staticmethod
    def register_name(offset: int, direction: str, value: int) -> str:
        return "ring" if direction == "w" else "(not decoded)"

    def read(self, offset: int) -> int:
        return 0xFF

    def write(self, offset: int, value: int) -> None:
        self.rings += 1
        if self.on_ring:
            self.on_ring(True)
            self.on_ring(False)
