"""The 8086 core's interrupt boundary (a part of I8086: i8086.py; docs/timing.md)."""
from __future__ import annotations

from unicorn import (UC_HOOK_CODE)
from unicorn import x86_const as U
from . import sem8086, timing8086
from .fasthook import (PY)
from .i8086_defs import FLAG_IF, FLAG_TF, INTR_CLOCKS, MARK_CLI, MARK_SEG, MARK_STI, NMI_CLOCKS, TRAP_CLOCKS
try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None


class InterruptBoundary:
    """I8086's interrupts: INTR and NMI taken at the instruction boundary
    (a block split where one is due: the held block), the vector through
    the table in RAM, the divide error."""

    # --- interrupts -------------------------------------------------------
    def set_intr(self, level: bool) -> None:
        level = bool(level)
        if level and not self.intr:
            self._intr_since = self.clock.now
            if self._in_io:
                self._io_raised = True
            if self._native is not None:
                self._native.a[PY] = 1             # (the next block goes to the Python hook)
        self.intr = level

    def set_nmi(self, level: bool) -> None:
        """NMI is edge-triggered: a rising edge is latched until taken."""
        level = bool(level)
        if level and not self._nmi_level:
            self.nmi = True
            self._nmi_since = self.clock.now
            if self._in_io:
                self._io_raised = True
            if self._native is not None:
                self._native.a[PY] = 1
        self._nmi_level = level

    def _due(self, flags: int, shadow: str, at: int):
        """The interrupt taken at a boundary at master tick `at`, with these
        FLAGS and after an instruction marked `shadow`: "nmi", "intr" or None."""
        if shadow == MARK_SEG:
            return None
        if self.nmi and at >= self._nmi_since:
            return "nmi"
        if self.intr and self.intr_source is not None and flags & FLAG_IF and shadow != MARK_STI \
                and at >= self._intr_since:
            return "intr"
        return None

    def _take_interrupt(self) -> bool:
        if not (self.nmi or self.intr):
            return False
        kind = self._due(self._rd(U.UC_X86_REG_FLAGS), self._shadow, self.time)
        if kind is None:
            return False
        self._resolve_pending(self._linear_ip())
        if kind == "nmi":
            self.nmi = False
            vector, clocks = 2, NMI_CLOCKS
        else:
            vector, clocks = self.intr_source.acknowledge(), INTR_CLOCKS
        if self.on_ack is not None:
            self.on_ack(vector)
        self._vector(vector, self._return_ip())
        self.cycles += clocks
        self.busy_cycles += clocks
        return True

    def _return_ip(self) -> int:
        """The IP an interrupt pushes.  Inside a REP string instruction the
        8086 pushes the address of its last prefix, so with two or more
        (REP and a segment override, LOCK) the rest are lost when it
        resumes: the 8086/8088's known flaw (Intel, The 8086 Family User's
        Manual, string instructions: "... interrupted ... will not resume
        properly" with multiple prefixes), kept as silicon has it."""
        ip = self._rd(U.UC_X86_REG_IP)
        lin = self._linear_ip() & 0xFFFFF
        if self._rep_active is None or self._rep_active & 0xFFFFF != lin:
            return ip
        code = sem8086.code_at(self.uc, lin)
        n = 0
        while n < len(code) and code[n] in (0x26, 0x2E, 0x36, 0x3E, 0xF0, 0xF2, 0xF3):
            n += 1
        return (ip + max(n - 1, 0)) & 0xFFFF

    def _interrupt_point(self, blk) -> int:
        """The index of the instruction in `blk` before which a raised INTR
        or NMI is taken (0: before the block; blk.count: not in it).  IF
        and the hold-off after STI or a segment load are followed through
        the block: the data sheet's rule, boundary by boundary."""
        flags = self._rd(U.UC_X86_REG_FLAGS)
        shadow = self._shadow
        starts = self._starts(blk)
        base, tpc = self.cycles * self.tpc, self.tpc
        for j, m in enumerate(blk.marks):
            if self._due(flags, shadow, base + starts[j] * tpc):
                return j
            if m == MARK_STI:
                flags |= FLAG_IF
            elif m == MARK_CLI:
                flags &= ~FLAG_IF
            shadow = m
        return blk.count

    def _starts(self, blk) -> list:
        """Each instruction's start in clocks from the block's start (and the
        block's end), with the operand-dependent costs of this execution."""
        extra = [0] * (blk.count + 1)
        regs = self._blk_regs
        for k, t, consts in blk.dyn:
            extra[k] += timing8086.clocks(t, {**regs, **consts} if consts else regs) - t.static
        out, at = [], 0
        for k, each in enumerate(blk.each):
            out.append(at)
            at += each + extra[k]
        out.append(at)
        return out

    def _cut(self, j: int) -> None:
        """The running block stops before its instruction `j`: take back the
        clocks and instructions charged for the rest of it."""
        blk = self._blk
        # (with the multiplies' clocks run before `j`: one at `j` itself has
        # not run, though its hook may have charged it)
        loops = self._loop_sum - (self._loop_d if self._loop_at == blk.addrs[j] else 0)
        end = self._blk_start + self._starts(blk)[j] + loops
        self.busy_cycles -= self.cycles - end
        self.cycles = end
        self.instructions -= blk.count - j
        self._pending = None
        self._rep_active = None
        if j:
            self._shadow = blk.marks[j - 1]

    def _begin_split(self, blk, j: int) -> bool:
        """Make Unicorn stop before instruction `j` of `blk`.  True if the
        block must be translated again first (a code hook was added there
        for this alone)."""
        target = blk.addrs[j]
        self._split = (target, j)
        if target in self._code_hooks:
            return False
        self._split_hook = self.uc.hook_add(UC_HOOK_CODE, self._code_cb, None, target, target)
        self.uc.ctl_remove_cache(target, target + 1)
        return True

    def _end_split(self) -> None:
        target, _ = self._split
        self._split = None
        if self._split_hook is not None:
            self.uc.hook_del(self._split_hook)
            self._split_hook = None
            self.uc.ctl_remove_cache(target, target + 1)

    def _vector(self, n: int, return_ip: int) -> None:
        """Push FLAGS, CS, IP; clear IF and TF; CS:IP from the table at 4n."""
        uc, rd, wr = self.uc, self._rd, self._wr
        flags = (rd(U.UC_X86_REG_FLAGS) & 0x0FD5) | 0xF002   # 8086: bits 12-15 read 1
        cs = rd(U.UC_X86_REG_CS)
        ss = rd(U.UC_X86_REG_SS)
        sp = rd(U.UC_X86_REG_SP)
        base = ss << 4
        if sp >= 6 and base + sp <= 0x100000:
            # (the three words at once: IP, CS, FLAGS upward from the new SP)
            sp -= 6
            uc.mem_write(base + sp, return_ip.to_bytes(2, "little") + cs.to_bytes(2, "little")
                         + flags.to_bytes(2, "little"))
        else:
            for v in (flags, cs, return_ip):
                sp = (sp - 2) & 0xFFFF
                uc.mem_write((base + sp) & 0xFFFFF, v.to_bytes(2, "little"))
        wr(U.UC_X86_REG_SP, sp)
        wr(U.UC_X86_REG_FLAGS, flags & ~(FLAG_IF | FLAG_TF))
        self._shadow = ""
        ivt = uc.mem_read(n * 4, 4)
        wr(U.UC_X86_REG_CS, ivt[2] | ivt[3] << 8)
        wr(U.UC_X86_REG_EIP, ivt[0] | ivt[1] << 8)

    def _on_interrupt(self, uc, intno, _):
        cs = self._rd(U.UC_X86_REG_CS)
        ip = self._rd(U.UC_X86_REG_IP)
        lin = (cs << 4) + ip

        def byte(a):
            return uc.mem_read(a & 0xFFFFF, 1)[0]
        software = (ip >= 2 and byte(lin - 2) == 0xCD and byte(lin - 1) == intno) or \
                   (intno == 3 and byte(lin - 1) == 0xCC) or (intno == 4 and byte(lin - 1) == 0xCE)
        if software:
            self._vector(intno, ip)
            return
        if intno == 1 and uc.reg_read(U.UC_X86_REG_FLAGS) & FLAG_TF:
            # The single-step trap, after the instruction (IP: the next one).
            self.cycles += TRAP_CLOCKS
            self.busy_cycles += TRAP_CLOCKS
            self._vector(1, ip)
            return
        if intno == 0:
            # Divide error (AAM 0; DIV and IDIV are sem8086's): the next instruction's address.
            code = bytes(uc.mem_read(lin & 0xFFFFF, 8))
            self.divide_error((ip + timing8086.decode(code).length) & 0xFFFF)
            return
        self._halt_cpu(f"{cs:04X}:{ip:04X}: exception {intno} (an instruction the 8086 "
                       "does not have; see `scara86 lint`)")
        uc.emu_stop()

    def divide_error(self, return_ip: int) -> None:
        """Type 0: pushed with the address of the next instruction, as the 8086 does
        (its trap's clocks after the microcode's: timing8086.divide_error_clocks)."""
        self.charge(timing8086.divide_error_clocks(self._rd(U.UC_X86_REG_SP)))
        self._vector(0, return_ip)
