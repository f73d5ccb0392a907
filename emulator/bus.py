"""The I/O bus: port accesses dispatched from the board's declarative port
map to the chip that owns each port.

A port no chip decodes answers with the open bus (FFh) and is reported as a
`BusFault` naming CS:IP and the cycle, which the machine collects.  Every
access can also be handed to watchers (the I/O trace of later tools)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BusFault:
    kind: str             # "unknown-port", "unmapped-memory", "rom-write", "device-error", "cpu-stopped",
                          # "not-8086" (an instruction the 8086 lacks), "servo-overrun" (--strict)
    where: int            # port or linear address
    cs: int
    ip: int
    cycle: int
    detail: str = ""
    cpu: str = "i8086"

    def __str__(self) -> str:
        what = {"unknown-port": f"port {self.where:04X}h", "device-error": f"port {self.where:04X}h"}.get(
            self.kind, f"address {self.where:05X}h" if self.cpu == "i8086" else f"address {self.where:04X}h")
        if self.cpu == "i8086":
            text = f"{self.kind} at {what} from {self.cs:04X}:{self.ip:04X}, cycle {self.cycle}"
        else:
            text = f"{self.kind} at {what} from the {self.cpu} block at {self.ip:04X}h, T-state {self.cycle}"
        return f"{text}: {self.detail}" if self.detail else text


class PortBus:
    SNAPSHOT_SKIP = ("watchers",)      # (the run's instruments, however many)

    def __init__(self, port_map, devices: dict):
        self.table = {}
        for p in port_map:
            dev = devices[p.device]
            for off in range(p.count):
                self.table[p.base + off] = (dev, off, p.device)
        self.on_fault = None      # callback(kind, port, detail)
        self.watchers = []        # callback(direction "r"/"w", port, value)

    def quiet(self, port: int) -> bool:
        """A read of this port has no effect and its value changes only at
        its device's events or by accesses to that device (the device's
        QUIET_READS), and nothing watches the bus: the 8086's native IN hook
        may answer it again without asking the device (cpu/fasthook.py)."""
        entry = self.table.get(port)
        return (entry is not None and entry[1] in getattr(entry[0], "QUIET_READS", ())
                and not self.watchers and "read" not in vars(self))

    def read(self, port: int) -> int:
        entry = self.table.get(port)
        if entry is None:
            if self.on_fault:
                self.on_fault("unknown-port", port, "read: no device decodes this port")
            value = 0xFF
        else:
            dev, off, name = entry
            try:
                value = dev.read(off) & 0xFF
            except ValueError as e:
                if self.on_fault:
                    self.on_fault("device-error", port, str(e))
                value = 0xFF
        for w in self.watchers:
            w("r", port, value)
        return value

    def write(self, port: int, value: int) -> None:
        entry = self.table.get(port)
        for w in self.watchers:
            w("w", port, value)
        if entry is None:
            if self.on_fault:
                self.on_fault("unknown-port", port, f"write {value:02X}h: no device decodes this port")
            return
        dev, off, name = entry
        try:
            dev.write(off, value & 0xFF)
        except ValueError as e:
            if self.on_fault:
                self.on_fault("device-error", port, str(e))
