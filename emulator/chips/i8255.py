"""Intel 8255A programmable peripheral interface, mode 0.

From the Intel 8255A data sheet (order no. 231308): a control word with
bit 7 set selects modes and directions (A: bit 4, C upper: bit 3, B: bit 1,
C lower: bit 0; 1 = input) and clears every output latch; with bit 7 clear
it sets or resets one bit of port C.  Modes 1 and 2 (strobed I/O) are not
wired on this board: selecting them is reported as an error.
"""
from __future__ import annotations

from ..wiring import PortPins, port_inputs


class PPIModeError(ValueError):
    pass


class I8255(PortPins):
    PART = "8255A"
    SNAPSHOT_SKIP = ("before_read", "wired", "on_pc0", "on_pc1", "on_pc2", "on_pc3")   # (the board's wiring)
    # Every port pin can be driven from outside: PA0-PA7, PB0-PB7, PC0-PC7.
    INPUTS = port_inputs({"A": 8, "B": 8, "C": 8})
    # Port C's lower pins as lines another chip's input may take (the
    # board's netlist; revision B wires PC0 to the E-stop chain's trip).
    OUTPUTS = {f"PC{bit}": f"on_pc{bit}" for bit in range(4)}

    def __init__(self, name: str = "ppi"):
        self.name = name
        self.on_output = None     # callback(port: "A"|"B"|"C", value): latch change
        self.wired = []           # the board's connections: called the same way
        self.pins = {"A": 0xFF, "B": 0xFF, "C": 0xFF}   # what the outside world drives
        self.latch = {"A": 0, "B": 0, "C": 0}
        self.control = 0x9B       # after RESET: mode 0, every port an input
        self.before_read = None   # callback(): a read's inputs brought up to date first (the machine's)
        for bit in range(4):
            setattr(self, f"on_pc{bit}", None)   # callback(level): PCn's output level, when it changes
        self._pc_out = 0          # the lower port C pins' levels as last driven

    def _input_mask(self, port: str) -> int:
        c = self.control
        if port == "A":
            return 0xFF if c & 0x10 else 0
        if port == "B":
            return 0xFF if c & 0x02 else 0
        return (0xF0 if c & 0x08 else 0) | (0x0F if c & 0x01 else 0)

    def set_input(self, port: str, value: int) -> None:
        """The outside world drives port pins (meaningful where they are inputs)."""
        self.pins[port] = value & 0xFF

    def output(self, port: str) -> int:
        """What the chip drives on a port's output pins."""
        return self.latch[port] & ~self._input_mask(port) & 0xFF

    @staticmethod
    def register_name(offset: int, direction: str, value: int) -> str:
        if offset < 3:
            return "port " + "ABC"[offset]
        return "control" if value & 0x80 or direction == "r" else "port C bit set/reset"

    def read(self, offset: int) -> int:
        if self.before_read is not None:
            self.before_read()    # (the machine: the world that drives the inputs brought up to now)
        if offset == 3:
            return 0xFF           # the control register is write-only
        port = "ABC"[offset]
        m = self._input_mask(port)
        return (self.pins[port] & m) | (self.latch[port] & ~m & 0xFF)

    def write(self, offset: int, value: int) -> None:
        if offset == 3:
            self.write_control(value)
            return
        port = "ABC"[offset]
        self.latch[port] = value & 0xFF
        self._changed(port)

    def write_control(self, value: int) -> None:
        if value & 0x80:
            if value & 0x60 or value & 0x04:
                raise PPIModeError(f"{self.name}: control word {value:02X}h selects mode 1 or 2, "
                                   "which this board does not wire (mode 0 only)")
            self.control = value
            for p in "ABC":
                self.latch[p] = 0
                self._changed(p)
        else:
            bit = (value >> 1) & 7
            if value & 1:
                self.latch["C"] |= 1 << bit
            else:
                self.latch["C"] &= ~(1 << bit)
            self._changed("C")

    def _changed(self, port: str) -> None:
        for wire in self.wired:
            wire(port, self.output(port))
        if self.on_output:
            self.on_output(port, self.output(port))
        if port == "C":
            levels = self.output("C") & 0x0F
            changed, self._pc_out = levels ^ self._pc_out, levels
            for bit in range(4):
                fn = getattr(self, f"on_pc{bit}")
                if changed >> bit & 1 and fn is not None:
                    fn(bool(levels >> bit & 1))
