"""--strict: stop a run at the first emulator fault (an unmapped access, an
unknown port, a write into the EPROM, a device error, on either board; an
instruction the 8086 does not have; a servo tick that overruns its period),
and say where: the fault with its CPU, address and cycle, and the last
instructions the 8086 executed, disassembled, with the symbol each lies in.

The 8086's last instructions come from a ring filled by a per-instruction
hook, installed only in strict mode (the fast path stays without one).
A servo tick's overrun is seen by `TickWatch`, a sink of the instruments'
probe (emulator/probe.py): the tick's handler (the 8085 interrupt the
8155's timer drives) still running, or its request not yet taken, when
the timer's next edge comes.
"""
from __future__ import annotations

from collections import deque

import capstone
from unicorn import UC_HOOK_CODE

from . import board as B

RING = 32


def disassemble85(mem, pc: int) -> str:
    """One 8085 instruction as its table writes it (emulator/cpu/i8085_ops.py)."""
    from .cpu.i8085_ops import OPS
    op = OPS[mem[pc]]
    lo, hi = mem[(pc + 1) & 0xFFFF], mem[(pc + 2) & 0xFFFF]
    text = op.mnemonic.replace("d16", f"{hi << 8 | lo:04X}h").replace("a16", f"{hi << 8 | lo:04X}h")
    return text.replace("d8", f"{lo:02X}h").replace("p8", f"{lo:02X}h")


class TickWatch:
    """The probe's sink that finds a servo tick overrunning its period."""

    needs = {"irq", "ack", "ret"}

    def __init__(self, machine):
        from .probe import PIN_LINES, PIN_VECTORS
        pin = next(p for p, src in B.SERVO_INTERRUPTS.items() if src == "i8155.timer_out")
        self.line = PIN_LINES[pin]
        self.vector = PIN_VECTORS[pin]
        self.faults = machine.faults
        self._open = None            # the handler's acknowledge, until it returns
        self._edge = None            # an edge not yet acknowledged
        self.overruns = 0

    def record(self, rec: dict) -> None:
        if rec["cpu"] != "i8085" or rec.get("line") != self.line:
            return
        kind = rec["kind"]
        if kind == "irq" and rec["level"]:
            late = None
            if self._open is not None:
                late = (f"the tick's handler, entered at T-state {self._open['cycle']}, is still running "
                        f"at the timer's next edge")
            elif self._edge is not None:
                late = f"the tick of T-state {self._edge['cycle']} was not taken before the timer's next edge"
            if late:
                self.overruns += 1
                from .bus import BusFault
                self.faults.append(BusFault("servo-overrun", self.vector, 0, self.vector, rec["cycle"],
                                            f"{late}: over its period of {B.SERVO_TICK_COUNT} T-states "
                                            f"({self.line})", cpu="i8085"))
            self._edge = rec
        elif kind == "ack":
            self._open, self._edge = rec, None
        elif kind == "ret":
            self._open = None

    def close(self) -> None:
        pass


class Strict:
    def __init__(self, machine):
        self.machine = machine
        self.fault = None
        self.last = []                  # (linear address, size) of the 8086's last instructions
        self._ring = deque(maxlen=RING)
        cpu = machine.main.cpu
        cpu.uc.hook_add(UC_HOOK_CODE, self._step)
        cpu.uc.ctl_remove_cache(0, 0x100000)
        machine.faults.on_append = self._trip
        self._symbols = machine.main.symbols
        # The 8085's last blocks: where each began (the core tells after each).
        self._ring85 = deque(maxlen=RING)
        self.last85 = []
        if machine.servo is not None:
            core = machine.servo.core
            before = core.on_block          # (another watcher of the blocks, if any)
            ring = self._ring85

            def block85():
                ring.append(core.pc)
                if before is not None:
                    before()
            self._ring85.append(core.pc)
            core.on_block = block85

    def _step(self, uc, address, size, _):
        self._ring.append((address, size))

    def _trip(self, fault) -> None:
        if self.fault is None:
            self.fault = fault
            self.last = list(self._ring)
            self.last85 = self._instructions85()
            if fault.cpu == "i8086":
                self.machine.main.cpu.pause()

    def _instructions85(self) -> list:
        """The 8085's last RING instructions' addresses: each recorded block
        start, expanded to the instructions its compiled block holds."""
        if self.machine.servo is None:
            return []
        core = self.machine.servo.core
        starts = list(self._ring85)[:-1]        # (the last is where it stands: not run yet)
        out = []
        for pc in starts:
            blk = core._blocks.get(pc) or core._singles.get(pc)
            out.extend(sorted(set(blk.offsets.values())) if blk is not None else [pc])
        return out[-RING:]

    @property
    def tripped(self) -> bool:
        return self.fault is not None

    def _symbol(self, addr: int) -> str:
        return self._symbols.name_at(addr)

    def report(self) -> str:
        """What the run stopped on, for the terminal."""
        lines = [f"scara86: --strict: stopped at the first fault: {self.fault}"]
        if self.fault.cpu == "i8085":
            lines.append(f"  the 8085's last {len(self.last85)} instructions:")
            mem = self.machine.servo.mem
            for pc in self.last85:
                lines.append(f"    {pc:04X}  {disassemble85(mem, pc)}")
            lines.append("  and the 8086's, as it ran beside it:")
        else:
            lines.append(f"  the 8086's last {len(self.last)} instructions:")
        dis = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_16)
        uc = self.machine.main.cpu.uc
        rom = B.region("rom").base
        for addr, size in self.last:
            code = bytes(uc.mem_read(addr, size))
            ins = next(dis.disasm(code, addr & 0xFFFF), None)
            text = f"{ins.mnemonic} {ins.op_str}".strip() if ins else code.hex()
            seg = f"{rom >> 4:04X}" if addr >= rom else f"{addr >> 4:04X}"
            off = addr - rom if addr >= rom else addr & 0xF
            lines.append(f"    {seg}:{off:04X}  {code.hex(' '):<20} {text:<28} {self._symbol(addr)}")
        return "\n".join(lines)
