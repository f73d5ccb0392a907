"""The E-stop chain: the mushroom buttons in series, outside both boards.

While every button is out the chain is closed and the machine may run.
Pressing one opens it: `open` rises (the main board's IRQ4, the 8085's
TRAP, edge and level) and `closed` falls (the 8255's PC4 reads it).  Who
presses it -- a test, a script, the operator's key -- calls `set_closed`.

Revision B puts one more contact in series: the main board's trip relay
(the 8255's PC0, `trip`; 1 opens the chain), so that the 8086 can cut the
amplifiers' supply itself when the servo board no longer answers.  The
chain's `closed` line also feeds the amplifiers' supply (the servo I/O
block's `power`): an open chain stops the motors in hardware, whatever
either CPU does.
"""
from __future__ import annotations

from ..wiring import Lines


class EStop(Lines):
    PART = "E-stop chain"
    OUTPUTS = {"open": "on_open", "closed": "on_closed"}
    INPUTS = {"trip": "set_tripped"}

    def __init__(self, name: str = "estop"):
        self.name = name
        self.buttons = True        # every button out
        self.tripped = False       # the main board's trip relay open
        self.closed = True
        self.on_open = None        # callback(level): 1 while the chain is open
        self.on_closed = None      # callback(level): 1 while it is closed

    def set_closed(self, closed: bool) -> None:
        """The buttons: True while every one is out."""
        self.buttons = bool(closed)
        self._update()

    def set_tripped(self, level: bool) -> None:
        """The trip relay's coil (PC0): 1 opens its contact."""
        self.tripped = bool(level)
        self._update()

    def _update(self) -> None:
        closed = self.buttons and not self.tripped
        if closed != self.closed:
            self.closed = closed
            self.publish()

    def publish(self) -> None:
        """Drive both outputs with the chain's state (also once at power-on)."""
        if self.on_open:
            self.on_open(not self.closed)
        if self.on_closed:
            self.on_closed(self.closed)
