"""Call a firmware function by name on the emulated 8086, as a test or a
host tool needs: arguments pushed as bcc's calling convention wants (16-bit
words, last argument first), the return address pointing at the ROM's
`_fw_return` (a HLT; `_fw_return2` for a function in the second EPROM
bank, called in its own code segment), and the CPU run until it halts there.  The machine
should already sit in the monitor (data segment set up, interrupts on).
"""
from __future__ import annotations

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ


class FirmwareCall:
    def __init__(self, machine):
        self.machine = machine
        self.board = machine.main
        self.cpu = self.board.cpu
        self.syms = self.board.symbols

    def _where(self, name: str) -> tuple:
        seg, off = (int(x, 16) for x in self.syms.entries[name]["addr"].split(":"))
        return seg, off

    def _return_for(self, seg: int) -> int:
        """The HLT a call into the bank at `seg` returns to: crt0's in bank 1,
        the gates' in bank 2 (tools/banks.py)."""
        return self._where("_fw_return" if seg == B.region("rom").base >> 4 else "_fw_return2")[1]

    def __call__(self, name: str, *args: int, limit_s: float = 1.0) -> int:
        cpu = self.cpu
        saved = {r: cpu.reg(r) for r in ("ax", "bx", "cx", "dx", "si", "di", "bp", "sp", "cs", "ip", "flags")}
        was_halted = cpu.halted
        sp = (saved["sp"] - 0x80) & 0xFFFF
        ss = cpu.reg("ss")
        seg, ip = self._where(name)
        ret = self._return_for(seg)
        words = [a & 0xFFFF for a in reversed(args)] + [ret]
        for w in words:
            sp = (sp - 2) & 0xFFFF
            cpu.uc.mem_write((ss << 4) + sp, w.to_bytes(2, "little"))
        cpu.set_reg("sp", sp)
        cpu.set_reg("cs", seg)
        cpu.set_reg("ip", ip)
        cpu.halted = False
        before = cpu.busy_cycles
        self.machine.run(self.machine.clock.now + int(limit_s * MASTER_HZ),
                         stop=lambda: cpu.halted and cpu.cs_ip == (seg, ret + 1))
        if not (cpu.halted and cpu.cs_ip == (seg, ret + 1)):
            raise TimeoutError(f"{name} did not return within {limit_s} emulated s")
        self.cycles = cpu.busy_cycles - before
        result = cpu.reg("ax") | cpu.reg("dx") << 16        # bcc returns longs in DX:AX
        for r, v in saved.items():
            cpu.set_reg(r, v)
        cpu.halted = was_halted
        return result

    def write_longs(self, name: str, values) -> None:
        base = self.syms.linear(name)
        data = b"".join((v & 0xFFFFFFFF).to_bytes(4, "little") for v in values)
        self.cpu.uc.mem_write(base, data)

    def read_longs(self, name: str, n: int) -> list:
        raw = self.board.read_linear(self.syms.linear(name), 4 * n)
        return [int.from_bytes(raw[4 * i:4 * i + 4], "little", signed=True) for i in range(n)]
