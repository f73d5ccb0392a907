"""The 8085 core's block compiler and code cache (a part of I8085: i8085.py)."""
from __future__ import annotations

from .i8085_ops import OPS
from .i8085_codegen import ADDF, ANDF, DAA, DCRF, gen, INRF, ORF, _REGS, _SMC_EXIT, SUBF, SZP, _WORD


class Block:
    __slots__ = ("fn", "tmax", "pages", "count", "source", "offsets", "lo", "length")


class BlockCache:
    """I8085's compiled code: a run of straight-line instructions compiled into
    one Python function (i8085_codegen.gen per instruction), kept per start
    address, dropped when a store lands in its bytes."""

    # --- memory helpers for the generated code ----------------------------
    def wr(self, addr, value, t):
        page = addr >> 8
        starts = self._code_pages.get(page)
        if starts is not None:
            plain = self.wk[page] == 2               # RAM that only holds compiled code
            if not plain:
                self._invalidate_page(page)          # (a device's page: the device decides what it holds)
            elif self.mem[addr] != value:
                # Only the blocks whose bytes hold this address are dropped
                # (data beside a loop in its page keeps the loop compiled);
                # a byte written with the value it has changes nothing.
                if (addr - self._run_lo) & 0xFFFF < self._run_len:
                    self.smc = True                  # into the block being run: it stops after this instruction
                self._invalidate_at(page, starts, addr)
            if plain:
                self.mem[addr] = value
                return
        self.on_write(addr, value, t)

    def _drop(self, cache: dict, start: int) -> None:
        blk = cache.pop(start, None)
        if blk is None:
            return
        cm = self.code_map
        for k in range(blk.length):
            a = (blk.lo + k) & 0xFFFF
            if 0 < cm[a] < 255:              # (a saturated count stays: the slow path, always right)
                cm[a] -= 1

    def _invalidate_at(self, page: int, starts: set, addr: int) -> None:
        for start in list(starts):
            for cache in (self._blocks, self._singles):
                blk = cache.get(start)
                if blk is not None and (addr - blk.lo) & 0xFFFF < blk.length:
                    self._drop(cache, start)
            if start not in self._blocks and start not in self._singles:
                starts.discard(start)
        if not starts:
            del self._code_pages[page]
            if self.wk[page] == 2:
                self.wk[page] = 0

    def write_memory(self, addr: int, data: bytes) -> None:
        """Host-side write (loading programs): drops compiled code it covers."""
        for i, byte in enumerate(data):
            a = (addr + i) & 0xFFFF
            if (a >> 8) in self._code_pages:
                self._invalidate_page(a >> 8)
            self.mem[a] = byte

    def _span(self, lo: int, n: int) -> bytes:
        end = lo + n
        if end <= 0x10000:
            return bytes(self.mem[lo:end])
        return bytes(self.mem[lo:]) + bytes(self.mem[:end - 0x10000])

    def _exec(self, blk) -> None:
        """Run a compiled block; a store into its own bytes ends it after
        that instruction (the generated code looks at `smc`)."""
        self._run_lo, self._run_len = blk.lo, blk.length
        blk.fn(self)
        self._run_len = 0

    def _single(self, pc):
        blk = self._singles.get(pc)
        if blk is None:
            blk = self._compile(pc, 1)
            self._singles[pc] = blk
        return blk

    # --- the block compiler -----------------------------------------------
    def _compile(self, pc: int, max_len: int) -> Block:
        mem = self.mem
        lines = []
        off = 0
        tmax = 0
        n = 0
        p = pc
        ended = False
        pages = set()
        offsets = {}                                 # T-states into the block -> the instruction's address
        while n < max_len:
            offsets[off] = p
            op = OPS[mem[p]]
            b1, b2 = mem[(p + 1) & 0xFFFF], mem[(p + 2) & 0xFFFF]
            for k in range(op.size):
                pages.add(((p + k) & 0xFFFF) >> 8)
            body, ended = gen(op, p, b1, b2, off)
            lines.extend(body)
            n += 1
            tmax = off + max(op.t, op.t_taken)
            off += op.t
            p = (p + op.size) & 0xFFFF
            if ended:
                break
            if any("wr(" in x for x in body):
                # A store that patched this block's bytes: the block ends after
                # this instruction, and the next instruction is fetched again.
                lines.append(f"if cpu.smc: {_SMC_EXIT} {p} {off} {n}")
        if not ended:
            lines += [f"npc = {p}", f"dt = {off}"]
        used = sorted(set(_WORD.findall("\n".join(lines))), key=_REGS.index)
        back = "; ".join(f"cpu.{r} = {r}" for r in used)
        for k, x in enumerate(lines):
            if _SMC_EXIT in x:
                npc, dt, done = x.split(_SMC_EXIT)[1].split()
                lines[k] = (f"if cpu.smc: cpu.smc = False; {back + '; ' if back else ''}cpu.pc = {npc}; "
                            f"cpu.t = t + {dt}; cpu.icount += {done}; return")
        src = ["def block(cpu):"]
        src += [f"    {r} = cpu.{r}" for r in used]
        src += ["    t = cpu.t", "    mem = cpu.mem", "    RK = cpu.rk", "    WK = cpu.wk", "    CODE = cpu.code_map",
                "    rd = cpu.on_read", "    wr = cpu.wr"]
        src += ["    " + x for x in lines]
        src += [f"    cpu.{r} = {r}" for r in used]
        src += ["    cpu.pc = npc", "    cpu.t = t + dt", f"    cpu.icount += {n}"]
        code = "\n".join(src)
        env = {"SZP": SZP, "ADDF": ADDF, "SUBF": SUBF, "INRF": INRF, "DCRF": DCRF,
               "ANDF": ANDF, "ORF": ORF, "DAA": DAA}
        exec(compile(code, f"<8085 block {pc:04X}>", "exec"), env)
        blk = Block()
        blk.fn = env["block"]
        blk.tmax = tmax
        blk.count = n
        blk.source = code
        blk.pages = pages
        blk.offsets = offsets
        blk.lo, blk.length = pc, (p - pc) & 0xFFFF
        cm = self.code_map
        for k in range(blk.length):
            a = (pc + k) & 0xFFFF
            if cm[a] < 255:
                cm[a] += 1
        for page in pages:
            self._code_pages.setdefault(page, set()).add(pc)
            if self.wk[page] == 0:
                self.wk[page] = 2                    # a write here must drop this code
        return blk

    def _invalidate_page(self, page: int) -> None:
        for start in self._code_pages.pop(page, ()):
            self._drop(self._blocks, start)
            self._drop(self._singles, start)
        if self.wk[page] == 2:
            self.wk[page] = 0
