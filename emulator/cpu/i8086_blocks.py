"""The 8086 core's block charging (a part of I8086: i8086.py; docs/timing.md)."""
from __future__ import annotations

import capstone
from capstone import x86_const as X
from unicorn import (UC_HOOK_CODE, UcError)
from unicorn import x86_const as U
from . import biu8086, eu8086, fasthook, isa8086, sem8086, timing8086
from .i8086_defs import _Block, _FAMILY, FLAG_TF, _Insn, _mark, MARK_OUT, _Raw, _REGS, _SHADOW_CODES, TRAP_CLOCKS
try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None


class BlockClock:
    """I8086's clock: one hook per translated block charges its clocks from
    the timing model through the bus interface unit; a block's branch and
    REP settled when the next one starts; the instructions Unicorn runs as
    a 386 would, carried out as the 8086 does (the special ones)."""

    # --- the clock: one hook per translated block -------------------------
    def _on_block(self, uc, addr, size, _):
        stepping = self._stepping
        if stepping is not None and addr != stepping:
            self._stop_requested = True          # (step(): the next instruction's block)
            uc.emu_stop()
            return
        if self._pending is not None:
            self._resolve_pending(addr)
        if self.cycles * self.tpc >= self.clock.horizon:
            self._stop_requested = True
            uc.emu_stop()
            return
        if (self.breakpoints or self.break_pending) and stepping is None and self._debug_stop(uc, addr):
            return
        if stepping is not None:
            size = min(size, self._step_len)     # (step(): the one instruction's clocks)
        blk = self._blocks.get(addr)
        if blk is None or blk.size != size or (not self._in_rom(addr) and blk.code != uc.mem_read(addr, size)):
            blk = self._decode_block(addr, size)
            if blk.rehook:
                # An 8086 form Unicorn lacks (or the instruction after a
                # mid-block OUT) is hooked now: this translation has no call
                # to it, so the block is translated again -- and is plain now.
                blk.rehook = False
                self._enter_native(addr, blk)
                uc.ctl_remove_cache(addr, addr + size)
                uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                return
        if self._io_raised:
            self._io_raised = False
        c = blk.static
        if blk.dyn:
            rd = self._rd
            self._blk_regs = regs = {r: rd(_REGS[r]) for r in blk.need}
            for _, t, consts in blk.dyn:
                c += timing8086.clocks(t, {**regs, **consts} if consts else regs) - t.static
        if stepping is not None:
            if self._step_charged:
                return                           # (the instruction started again: charged once)
            self._step_charged = True
        elif self._split is None and self.exact_boundary:
            # Interrupts at the instruction boundary: with one raised, the
            # block runs up to the instruction before which it is taken; a
            # block that would run past the horizon (an event that may raise
            # one) waits until the events up to there have fired.
            if self.nmi or self.intr:
                j = self._interrupt_point(blk)
                if j == 0:
                    self._stop_requested = True
                    uc.emu_stop()
                    return
                if j < blk.count and self._begin_split(blk, j):
                    uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                    return
            elif blk.count > 1 and (self.cycles + c) * self.tpc > self.clock.horizon:
                self._held = self._stop_requested = True
                uc.emu_stop()
                return
        if (self.breakpoints and stepping is None and self._split is None and blk.count > 1
                and self._cut_at_breakpoint(uc, addr, blk, c)):
            return
        tail = self._bp_tail
        if tail is not None and self._split is None:
            self._bp_tail = None
            if tail[0] == addr and tail[1] == blk.count and tail[2] == blk.addrs[-1]:
                c, tail_branch = tail[3], tail[4]
            else:
                tail_branch = blk.branch
        else:
            tail_branch = blk.branch
        self._blk_start = self.cycles
        self._blk = blk
        self._loop_sum, self._loop_at, self._loop_d = 0, None, 0
        if blk.rep is not None:
            c += self._rep_block(addr, blk)
        else:
            self._rep_active = None
        if tail_branch is not None:
            self._pending = ("branch",) + tail_branch
        self.cycles += c
        self.busy_cycles += c
        self.instructions += blk.count
        if blk.marks:
            self._shadow = blk.marks[-1]
        if blk.first is not None:
            self._run_special(blk.first, addr)               # (it writes IP: Unicorn leaves this translation)

    def _cut_at_breakpoint(self, uc, addr, blk, c) -> bool:
        """A breakpoint inside the block (gdb's `break f` past f's prologue,
        `b FB315h`): the block ends before it, so that the next block starts
        there and stops (_debug_stop).  The rest of the block, run as a
        block of its own when the stop is over, is charged what it costs
        here (its own translation would start its prefetch queue afresh):
        the run is the run that never stopped.  True: the block was cut."""
        j = next((k for k in range(1, blk.count) if blk.addrs[k] & 0xFFFFF in self.breakpoints), None)
        if j is None:
            return False
        starts = self._starts(blk)
        self._bp_tail = (blk.addrs[j], blk.count - j, blk.addrs[-1], c - starts[j], blk.branch)
        if not self._begin_split(blk, j):
            return False
        uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
        return True

    def _rep_block(self, addr, blk) -> int:
        """REP string iterations: Unicorn runs one iteration per block."""
        rep_addr, t = blk.rep
        uc = self.uc
        c = 0
        if blk.rep_at_start:
            first = self._rep_active != rep_addr
            if first:
                c += t.static                           # a REP's set-up, once
            self._rep_active = rep_addr
            rd = self._rd
            regs = {r: rd(_REGS[r]) for r in ("cx", "si", "di")}
            if regs["cx"]:
                c += timing8086.rep_iteration(t, regs, first)
            return c
        self._rep_active = rep_addr
        cx_known, fall = blk.rep_first
        if cx_known == "start":
            cx_known = uc.reg_read(U.UC_X86_REG_CX)
        self._pending = ("rep-first", rep_addr, t, (cx_known, fall))
        return 0

    def _resolve_pending(self, next_addr: int) -> None:
        p, self._pending = self._pending, None
        if p is None:
            return
        if p[0] == "branch":
            _, fall, extra = p
            if next_addr != fall:
                self.cycles += extra
                self.busy_cycles += extra
            return
        _, rep_addr, t, (cx_known, fall) = p
        rd = self._rd
        regs = {r: rd(_REGS[r]) for r in ("cx", "si", "di")}
        if next_addr == rep_addr:
            did = True
        elif cx_known is not None:
            did = cx_known > 0
        else:
            did = regs["cx"] != 0                       # stopped early by ZF: it did run
        if did:
            extra = timing8086.rep_iteration(t, regs, True)
            self.cycles += extra
            self.busy_cycles += extra

    def _hook_loop(self, lin: int, t) -> bool:
        """A multiply at `lin` charged its loop as it runs (fasthook.loop_at_run):
        the native hook where the code is EPROM and its table has room, else
        Python's (_on_loop, which reads the bytes again: code in RAM may
        change).  True if the address was not hooked yet."""
        if lin in self._loops:
            return False
        if self._native is not None and self._in_rom(lin) and self._native.add_loop(self.uc, lin, t):
            self._loops[lin] = "native"
            self.uc.ctl_remove_cache(lin, lin + 1)
            return True
        self._loops[lin] = "python"
        self._hook_code(lin, "loop")
        return True

    def _on_loop(self, addr: int) -> None:
        """A multiply's loop from the registers as it starts, less the
        estimate its block was charged (the native loop hook's rule)."""
        t = timing8086.decode(sem8086.code_at(self.uc, addr & 0xFFFFF))
        if not fasthook.loop_at_run(t):
            return
        rd = self._rd
        regs = {"ax": rd(U.UC_X86_REG_AX)}
        if t.muldiv[2] is not None:
            regs[t.muldiv[2]] = rd(_REGS[t.muldiv[2]])
        kind, bits, _, _, rep, _ = t.muldiv
        extra = timing8086.muldiv_clocks(kind, bits, *timing8086.muldiv_operands(t, regs), rep)[0] - t.muldiv_est
        self.charge(extra)
        self._loop_sum += extra
        self._loop_at, self._loop_d = addr, extra

    def _hook_code(self, lin: int, role: str) -> bool:
        """A code hook at `lin` for `role` ("special", "after_out" or
        "loop"); True if the address had none (translations holding it are
        dropped)."""
        if role == "after_out":
            if lin in self._after_out:
                return False
            self._after_out.add(lin)
        if lin in self._code_hooks:
            return False
        self._code_hooks[lin] = self.uc.hook_add(UC_HOOK_CODE, self._code_cb, None, lin, lin)
        self.uc.ctl_remove_cache(lin, lin + 1)
        return True

    def _on_code(self, uc, addr, size, _):
        """The code hooks at single addresses: a split's stop, the
        instruction after an OUT, a multiply (its loop), an instruction
        Unicorn would run as a 386."""
        split = self._split
        if split is not None and addr == split[0]:
            self._cut(split[1])
            self._stop_requested = True
            uc.emu_stop()
            return
        if self._io_raised and addr in self._after_out:
            # The OUT just run raised INTR or NMI: the block's time ends here,
            # and Unicorn leaves this translation for a new block from here
            # (whose block hook takes the interrupt at its boundary).
            self._io_raised = False
            blk = self._blk
            if blk is not None and addr in blk.offsets:
                self._cut(blk.addrs.index(addr))
                uc.reg_write(U.UC_X86_REG_EIP, (addr - (self._rd(U.UC_X86_REG_CS) << 4)) & 0xFFFF)
                return
        if self._loops.get(addr) == "python":
            self._on_loop(addr)
        if addr in self._special:
            # (the bytes here again: code in RAM may have changed since the hook)
            handler = sem8086.special(sem8086.code_at(uc, addr & 0xFFFFF))
            if handler is not None:
                self._run_special(handler, addr)

    def _run_special(self, handler, addr: int) -> None:
        """Carry out a sem8086 instruction; with TF set at its start, the
        single-step trap follows it (Unicorn, which raises the trap for the
        instructions it runs, never sees this one).  So the POPF that clears
        TF is followed by a trap, and the one that sets it is not (Intel:
        the trap is decided by TF as the instruction starts)."""
        tf = self._rd(U.UC_X86_REG_FLAGS) & FLAG_TF
        sem8086.run(handler, self, addr & 0xFFFFF)
        if tf and not self.stopped:
            self.cycles += TRAP_CLOCKS
            self.busy_cycles += TRAP_CLOCKS
            self._vector(1, self._rd(U.UC_X86_REG_IP))

    def charge(self, clocks: int) -> None:
        """Clocks an instruction costs beyond what its block was charged,
        known as it runs (a multiply's or divide's loop, a divide error's trap)."""
        self.cycles += clocks
        self.busy_cycles += clocks

    def _find_special(self, addr, size):
        """((offset, handler, bytes) of the block's first instruction that
        Unicorn would run differently from an 8086, or None; the timings of
        the instructions before it, by offset).  Up to there the 386 and
        the 8086 decode alike, so the 8086's lengths walk the block."""
        try:
            window = sem8086.code_at(self.uc, addr & 0xFFFFF, size + 8)    # (the block and what may follow it)
        except UcError:
            window = None
        off, cl = 0, None
        timings = {}
        while off < size:
            raw = window[off:off + 8] if window is not None else sem8086.code_at(self.uc, (addr + off) & 0xFFFFF)
            handler = sem8086.special(raw, cl)
            if handler is not None:
                return (off, handler, raw), timings
            # CL just set from a constant (bcc's MOV CL,#n before a shift): a
            # shift by it that stays below 32 is the 386's too, and unhooked.
            cl = raw[1] if raw[0] == 0xB1 else raw[1] if raw[0] == 0xB9 and not raw[2] else None
            t = timings[off] = timing8086.decode(raw)
            off += max(t.length, 1)
        return None, timings

    def _decode_block(self, addr, size) -> _Block:
        code = bytes(self.uc.mem_read(addr, size))
        blk = _Block()
        blk.size = size
        blk.code = code
        special, walked = self._find_special(addr, size)
        insns = self._insns(addr, code, special[0] if special else size, walked)
        if special is not None:
            # The block's time ends with the special instruction: it moves IP
            # itself, and Unicorn goes on from there in a new block.
            off, handler, raw = special
            lin = addr + off                   # (as Unicorn runs it: above 1 MB in the A20 alias)
            insns.append(_Raw(lin, raw[:timing8086.decode(raw).length], next(self._cs.disasm(raw, lin, 1), None)))
            if off == 0:
                # The block hook runs it before Unicorn does (no code hook, no
                # translation again: code made of such forms -- erased EPROM,
                # FF FF -- runs at block-hook speed).
                blk.first = handler
            elif self._special.get(lin) is not handler:
                self._special[lin] = handler
                self._hook_code(lin, "special")
                blk.rehook = True
        blk.count = len(insns)
        timings = []
        for ins in insns:
            t = walked.get(ins.address - addr)
            timings.append(t if t is not None and t.length == ins.size else timing8086.decode(bytes(ins.bytes)))
        costs, taken_extra = self._queue_costs(insns, timings)
        static = 0
        marks = []
        need = set()
        written = set()
        consts = {}
        for k, ins in enumerate(insns):
            t = timings[k]
            last = k == len(insns) - 1
            lacks = isa8086.lacks(bytes(ins.bytes))
            if lacks:
                # Said before the block runs (--strict stops here); it then runs
                # as an 8086 runs those bytes (sem8086), not as its author meant.
                self._fault_at("not-8086", ins.address & 0xFFFFF,
                               f"{ins.mnemonic} {ins.op_str}".strip() + f": {lacks}; run as the 8086 does")
            blk.offsets[ins.address] = static
            blk.addrs.append(ins.address)
            marks.append(_mark(bytes(ins.bytes)))
            before = static
            if t.string and t.rep and last:
                fall = ins.address + ins.size
                if k == 0:
                    blk.rep_at_start = True             # (its set-up is charged on first entry only)
                else:
                    static += t.static
                    if "cx" not in written:
                        blk.rep_first = ("start", fall)     # CX at the block's start is CX at the REP
                    else:
                        blk.rep_first = (consts.get("cx"), fall)
                blk.rep = (ins.address, t)
            else:
                static += costs[k]
                inputs = self._dynamic_inputs(t)
                if inputs:
                    known = {r: consts[r] for r in inputs if r in consts}
                    if t.per_bit and "cl" in consts:
                        known["cx"] = consts["cl"]
                    if all(r not in written or r in known for r in inputs):
                        blk.dyn.append((k, t, known))
                        need.update(r for r in inputs if r not in known)
            blk.each.append(static - before)
            if fasthook.loop_at_run(t) and self._hook_loop(ins.address, t):
                blk.rehook = True               # (this translation has no call to the hook yet)
            if last and t.branch:
                blk.branch = (ins.address + ins.size, taken_extra)
            # Track what the block has changed, and constants loaded by MOV r, imm.
            w = ins.written if type(ins) is not capstone.CsInsn else self._written(ins)
            for fam in w:
                if fam == "sp" and self._keeps_sp_parity(ins, t):
                    continue
                written.add(fam)
                consts.pop(fam, None)
                if fam == "cx":
                    consts.pop("cl", None)
            op = t.opcode
            if 0xB8 <= op <= 0xBF and t.length == len(ins.bytes):
                consts[("ax", "cx", "dx", "bx", "sp", "bp", "si", "di")[op - 0xB8]] = \
                    int.from_bytes(ins.bytes[-2:], "little")
            elif op == 0xB1:
                consts["cl"] = ins.bytes[-1]       # MOV CL, imm8: enough for a shift count
        io = [ins.address for ins in insns if ins.id in (X.X86_INS_IN, X.X86_INS_OUT)]
        if len(io) == 1:
            blk.io_offset = blk.offsets[io[0]]
        blk.marks = "".join(marks)
        for k, m in enumerate(blk.marks[:-1]):
            # An OUT that raises INTR ends the block's time there: the next
            # instruction's code hook cuts the block (_on_code).
            if m == MARK_OUT and self._hook_code(blk.addrs[k + 1], "after_out"):
                blk.rehook = True
        if not insns:
            static = 2
            blk.count = 0
        blk.static = static
        blk.need = tuple(sorted(need))
        self._blocks[addr] = blk
        self._enter_native(addr, blk)
        return blk

    def _insns(self, addr, code, stop, walked) -> list:
        """The block's instructions before offset `stop`, at the 8086's
        lengths (the walk's), each as Capstone decodes its bytes -- or, if
        Capstone reads any of them otherwise (another length, nothing),
        Capstone's own decode of the stretch, as it stands."""
        cache = self._insn_info
        out = []
        off = 0
        while off < stop:
            t = walked[off]
            end = off + max(t.length, 1)
            raw = code[off:end]
            info = cache.get(raw, False)
            if info is False:
                ins = next(self._cs.disasm(raw, 0, 1), None)
                info = cache[raw] = None if ins is None else (ins.id, ins.size, self._written(ins))
            if info is None or info[1] != t.length or end > len(code):
                return list(self._cs.disasm(code[:stop], addr))
            out.append(_Insn(addr + off, raw, info, self._cs))
            off = end
        return out

    @staticmethod
    def _written(ins) -> tuple:
        """The registers (as their 16-bit families, in Capstone's order) a
        Capstone instruction writes."""
        try:
            _, w = ins.regs_access()
        except (capstone.CsError, AttributeError):
            return ()
        return tuple(f for f in (_FAMILY.get(ins.reg_name(r)) for r in w) if f)

    def _queue_costs(self, insns, timings):
        """Each instruction's static clocks with the prefetch queue: the
        block runs through the bus interface unit (biu8086) from the state
        a jump to its start leaves (a block begins at a jump's target; one
        entered by falling through is taken as the same), with what its
        operands decide at their static guess (even addresses; a branch not
        taken).  The block's last conditional transfer: its extra when
        taken, from the same unit.  Instructions without an EU program
        (eu8086) cost their timing-model clocks and move the unit on as
        plain work.  `timings`: the instructions decoded.  Returns (costs,
        the taken branch's extra or None)."""
        if not self.prefetch_queue:
            return [t.static for t in timings], (timings[-1].taken_extra if timings else None)
        costs, taken_extra = [], None
        if not insns:
            return costs, taken_extra
        biu = biu8086.BIU.flushed(bool(insns[0].address & 1))
        for k, (ins, t) in enumerate(zip(insns, timings)):
            raw = bytes(ins.bytes)
            target = eu8086.direct_target(raw, t, ins.address)
            odd = bool(target & 1) if target is not None else False
            prog = eu8086.program(raw, t, t.static, target_odd=odd)
            taken_cost = None
            if k == len(insns) - 1 and t.branch:
                taken = eu8086.program(raw, t, t.static + t.taken_extra, taken=True, target_odd=odd)
                if prog is not None and taken is not None:
                    taken_cost = biu.copy().execute(taken)
                else:
                    taken_extra = t.taken_extra
            if prog is None:
                biu.execute(eu8086.stand_in(raw, t, t.static))
                costs.append(t.static)
            else:
                costs.append(biu.execute(prog))
                if taken_cost is not None:
                    taken_extra = taken_cost - costs[-1]
        return costs, taken_extra

    def _enter_native(self, addr, blk) -> None:
        """A plain block into the native hook's table (with the hold-off it leaves)."""
        if self._native is not None and self._plain(addr, blk):
            self._native.add(addr, blk, blk.branch, _SHADOW_CODES.get(blk.marks[-1], 0))

    def _in_rom(self, addr) -> bool:
        """Whether `addr` lies in an EPROM (code that cannot change)."""
        return addr >= self._rom_base or self._rom2[0] <= addr < self._rom2[1]

    def _plain(self, addr, blk) -> bool:
        """A block the native hook can charge as it is (fasthook.py)."""
        return (self._in_rom(addr) and blk.count > 0
                and (blk.rep is None or blk.rep_at_start or blk.rep_first is not None)
                and blk.first is None and not blk.rehook and blk.addrs[-1] not in self._special)

    @staticmethod
    def _keeps_sp_parity(ins, t) -> bool:
        """Stack operations move SP by whole words, and so do ADD/SUB SP with
        an even immediate (bcc's argument pops): SP's parity, all the word
        penalty needs, survives them."""
        b = bytes(ins.bytes)
        if t.stack_xfers:
            # ... except where SP is also the destination (POP SP, POP r/m = SP).
            return t.opcode != 0x5C and not (t.opcode == 0x8F and b[-1] == 0xC4)
        if t.opcode in (0x81, 0x83) and len(b) >= 3 and b[1] in (0xC4, 0xEC):
            return (b[2] & 1) == 0
        return False

    @staticmethod
    def _dynamic_inputs(t) -> tuple:
        regs = []
        if t.word and t.ea_xfers and t.ea_regs:
            regs.extend(t.ea_regs)
        if t.stack_xfers:
            regs.append("sp")
        if t.per_bit:
            regs.append("cx")
        if t.port_dx and t.word:
            regs.append("dx")
        if t.string and t.word:
            regs.extend(r for r, k in (("si", "s"), ("di", "d")) if k in t.string[1])
        return tuple(regs)
