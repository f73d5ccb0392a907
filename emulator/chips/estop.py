"""The E-stop chain: the mushroom buttons in series, outside both boards.

While every button is out the chain is closed and the machine may run.
Pressing one opens it: `open` rises (the main board's IRQ4, the 8085's
TRAP, edge and level) and `closed` falls (the 8255's PC4 reads it).  Who
presses it -- a test, a script, the operator's key -- calls `set_closed`.
"""
from __future__ import annotations

from ..wiring import Lines


class EStop(Lines):
    PART = "E-stop chain"
    OUTPUTS = {"open": "on_open", "closed": "on_closed"}

    def __init__(self, name: str = "estop"):
        self.name = name
        self.closed = True
        self.on_open = None        # callback(level): 1 while the chain is open
        self.on_closed = None      # callback(level): 1 while it is closed

    def set_closed(self, closed: bool) -> None:
        if bool(closed) != self.closed:
            self.closed = bool(closed)
            self.publish()

    def publish(self) -> None:
        """Drive both outputs with the chain's state (also once at power-on)."""
        if self.on_open:
            self.on_open(not self.closed)
        if self.on_closed:
            self.on_closed(self.closed)
