"""The wiring: how a chip's output line is connected to another's input.

Below the CPUs, the chips and the physics, so that each knows only this
module and never the others: a device drives its lines, the board connects
them (emulator/machine.py, servoboard.py), and neither end knows what is at
the other.

A chip declares its pins as data: `OUTPUTS` maps an output line's name to
the attribute that holds its callback (the chip calls it with the new
level; a pulse is True then False), `INPUTS` maps an input line's name to
the method that takes a level.  The machine wires the board's netlist
(`board.MAIN_IRQS`, `SERVO_INTERRUPTS`, `WIRES`) with `connect` and
`input`; a name a chip does not have is an error when the machine is built,
never a line silently left open.
"""
from __future__ import annotations


# An announced edge's time that never comes (EdgeTaker.announce: none).
NO_EDGE = 1 << 62


class EdgeTaker:
    """An input that takes a periodic source's future edges announced in
    advance, rather than one clock event each: the 8085's RST 7.5, which
    the 8155's timer drives.  The source announces (the next rise, the
    period, the next fall, in the taker's own cycles) whenever its count
    changes and withdraws when it stops; the taker latches each rise at its
    first instruction boundary at or after it.  What implements it:
    `I8085.announce` ...; what drives it: `I8155.announce_rises_to`."""

    def announce(self, rise: int, period: int, fall: int) -> None:
        raise NotImplementedError

    def withdraw(self) -> None:
        """No edges announced from now on (NO_EDGE)."""
        raise NotImplementedError

    def watch(self, on_edge) -> None:
        """on_edge(level, cycle) at each announced edge, both rise and fall
        (an instrument watches the line), or None: rises only, latched."""
        raise NotImplementedError

    def level(self) -> bool:
        """The input's level as the taker holds it now."""
        raise NotImplementedError


class PinError(KeyError):
    def __str__(self) -> str:
        return self.args[0]


class Lines:
    OUTPUTS: dict = {}
    INPUTS: dict = {}

    def _pin_owner(self) -> str:
        part = getattr(self, "PART", type(self).__name__)
        name = getattr(self, "name", "")
        return part if not name or name.lower() in (part.lower(), "i" + part.lower()) else f"{part} {name}"

    def connect(self, line: str, fn) -> None:
        """Have output `line` call fn(level); a second connection fans out."""
        attr = self.OUTPUTS.get(line)
        if attr is None:
            raise PinError(f"{self._pin_owner()} has no output line {line!r} "
                           f"(it has {', '.join(sorted(self.OUTPUTS)) or 'none'})")
        holder, _, field = attr.rpartition(".")
        obj = self
        for step in holder.split(".") if holder else ():
            obj = obj[int(step)] if step.isdigit() else getattr(obj, step)
        old = getattr(obj, field)
        if old is None:
            setattr(obj, field, fn)
        else:
            def both(*level, _a=old, _b=fn):
                _a(*level)
                _b(*level)
            setattr(obj, field, both)

    def input(self, line: str):
        """The function that drives input `line` with a level."""
        target = self.INPUTS.get(line)
        if target is None:
            raise PinError(f"{self._pin_owner()} has no input line {line!r} "
                           f"(it has {', '.join(sorted(self.INPUTS)) or 'none'})")
        if callable(target):
            return lambda level, _t=target: _t(self, level)
        return getattr(self, target)


def port_inputs(widths: dict) -> dict:
    """INPUTS for every pin of a chip's ports ({"A": 8, "C": 6} -> PA0..PA7,
    PC0..PC5), each driving `set_input_bit`."""
    return {f"P{port}{bit}": (lambda self, level, port=port, bit=bit: self.set_input_bit(port, bit, level))
            for port, n in widths.items() for bit in range(n)}


class PortPins(Lines):
    """A chip whose port pins the outside world drives: `pins` holds each
    port's levels (what the chip reads where the port is an input)."""

    def set_input_bit(self, port: str, bit: int, level: bool) -> None:
        if level:
            self.pins[port] |= 1 << bit
        else:
            self.pins[port] &= ~(1 << bit) & 0xFF
