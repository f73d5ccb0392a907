"""The 8086 core's single step and break (a part of I8086: i8086.py; emulator/debugger.py)."""
from __future__ import annotations

from unicorn import (UC_HOOK_CODE, UcError)
from . import sem8086, timing8086
from .fasthook import (PY)
try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None


class StepSupport:
    """I8086's support for a debugger: one instruction at a time, a stop
    asked for between two blocks."""

    def step(self) -> None:
        """Execute exactly one instruction (tests and debuggers; slow).

        A REP string instruction runs with Unicorn's count=1 (each REP
        iteration counts as one).  Any other runs until the next
        instruction's address is reached (a jump to itself: its second
        start): a store into the code just ahead of it makes Unicorn drop
        the translation and start the instruction again, which count=1 would
        stop before (it would not run at all), and its block is charged once."""
        cs, ip = self.cs_ip
        start = (cs << 4) + ip
        raw = sem8086.code_at(self.uc, start & 0xFFFFF)
        t = timing8086.decode(raw)
        saved = self.clock.horizon
        self.clock.horizon = 1 << 62
        if sem8086.special(raw) is not None:
            # An instruction the CPU carries out itself: the block hook's work,
            # for a block of this one instruction, without Unicorn.
            try:
                self._on_block(self.uc, start, t.length, None)
            finally:
                self.clock.horizon = saved
            self._resolve_pending(self._linear_ip())
            return
        # A block translated before the step's hook was added has no call to
        # it and would run to its end (a "step" from a function's entry
        # landing at the call ending its block): translated again, hooked.
        # (Again after, so that a run that goes on runs uninstrumented code.)
        self.uc.ctl_remove_cache(start, start + t.length)
        if not t.rep:
            self._stepping, self._step_charged, self._step_len = start, False, t.length
            seen = [0]

            def stop_after(uc, address, size, _):
                # The next instruction (a jump to itself: its second start).
                # A branch's target block may be an old translation without
                # this hook: the block hook stops there (_on_block).
                seen[0] += 1
                if address != start or (t.branch and seen[0] > 1):
                    uc.emu_stop()
            hook = self.uc.hook_add(UC_HOOK_CODE, stop_after)
            try:
                self._emu_synced(start)
            except UcError as e:
                self._halt_cpu(f"Unicorn stopped at {cs:04X}:{ip:04X}: {e}")
            finally:
                self.uc.hook_del(hook)
                self.uc.ctl_remove_cache(start, start + t.length)
                self._stepping = None
                self.clock.horizon = saved
            self._resolve_pending(self._linear_ip())
            return
        try:
            for _ in range(0x10002 if t.rep else 1):
                try:
                    self._emu_synced((cs << 4) + ip, count=1)
                except UcError as e:
                    self._halt_cpu(f"Unicorn stopped at {cs:04X}:{ip:04X}: {e}")
                    break
                # Unicorn counts each REP iteration (and the final CX = 0
                # check) as an instruction: go on until IP leaves the REP.
                if self.cs_ip != (cs, ip) or self.stopped:
                    break
        finally:
            self.clock.horizon = saved
        self._resolve_pending(self._linear_ip())

    def request_break(self, reason: str) -> None:
        """A debugger's stop at the next block start (from any hook: with the
        native block hook on, the next block goes to the Python one)."""
        self.break_pending = reason
        if self._native is not None:
            self._native.a[PY] = 1

    def _debug_stop(self, uc, addr) -> bool:
        """Stop before this block for the debugger: a breakpoint here (once:
        resuming runs it), or a stop asked for since the last block."""
        lin = addr & 0xFFFFF
        if self._resume_at == lin:
            self._resume_at = None
            return False
        if lin not in self.breakpoints and not self.break_pending:
            return False
        self._resume_at = lin
        reason, self.break_pending = self.break_pending or "breakpoint", None
        self._held = self._stop_requested = True     # (run_until returns with the CPU where it stands)
        uc.emu_stop()
        if self.on_break is not None:
            self.on_break(reason, lin)
        return True
