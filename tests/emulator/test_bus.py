"""The port bus: dispatch by the board's port map, faults, watchers."""
from scara86.emulator import board as B
from scara86.emulator.bus import PortBus


class Reg:
    def __init__(self):
        self.writes = []

    def read(self, off):
        return 0x10 + off

    def write(self, off, v):
        self.writes.append((off, v))


def test_dispatch_follows_the_port_map():
    devs = {p.device: Reg() for p in B.MAIN_PORTS}
    bus = PortBus(B.MAIN_PORTS, devs)
    assert bus.read(0x43) == 0x13           # pit, register 3
    bus.write(0x81, 0x37)
    assert devs["console"].writes == [(1, 0x37)]


def test_unknown_port_is_reported_and_reads_open_bus():
    bus = PortBus(B.MAIN_PORTS, {p.device: Reg() for p in B.MAIN_PORTS})
    faults = []
    bus.on_fault = lambda kind, port, detail: faults.append((kind, port))
    assert bus.read(0x99) == 0xFF
    bus.write(0x1234, 1)
    assert faults == [("unknown-port", 0x99), ("unknown-port", 0x1234)]


def test_watchers_see_every_access():
    bus = PortBus(B.MAIN_PORTS, {p.device: Reg() for p in B.MAIN_PORTS})
    log = []
    bus.watchers.append(lambda d, port, v: log.append((d, port, v)))
    bus.write(0x60, 5)
    bus.read(0x61)
    assert log == [("w", 0x60, 5), ("r", 0x61, 0x11)]


def test_port_map_has_no_overlaps():
    owners = {}
    for p in B.MAIN_PORTS:
        assert len(p.regs) == p.count
        for port in range(p.base, p.base + p.count):
            assert port not in owners
            owners[port] = p.device


def test_a_quiet_port_is_a_declared_register_of_an_unwatched_bus():
    # (the 8086's native IN hook answers these again without asking the chip)
    from scara86.emulator.clock import Clock
    from scara86.emulator.chips.i8251 import I8251
    devs = {p.device: Reg() for p in B.MAIN_PORTS}
    devs["console"] = I8251(Clock(), lambda: None, "console")
    bus = PortBus(B.MAIN_PORTS, devs)
    assert bus.quiet(0x81)                  # the 8251's status (I8251.QUIET_READS)
    assert not bus.quiet(0x80)              # its data register: reading takes the character
    assert not bus.quiet(0x40) and not bus.quiet(0x99)     # undeclared, unknown
    bus.watchers.append(lambda *a: None)
    assert not bus.quiet(0x81)              # watched: every read must reach the watcher
    bus.watchers.clear()
    read = bus.read
    bus.read = lambda port: read(port)      # tapped (the probe replaces read)
    assert not bus.quiet(0x81)
