"""A debugger for the 8086 (and a look at the 8085): the bench's in-circuit
emulator, as a Python API (`scara86 boot --debug` is its command line).

    dbg = Debugger(machine)
    dbg.break_at("mlib_ik")              # a symbol (bcc's _ optional, +offh), SEG:OFF or linear FB312h
    dbg.watch("_kin_joint", 4)           # writes into these bytes (or reads: access="r")
    dbg.watch_port(0x20, "w", 0x20)      # the 8259A's EOI written
    dbg.break_on_interrupt(0x20)         # an 8086 vector (INT 20h: the 10 ms tick)
    dbg.break_at_time(12.5)              # emulated seconds
    stop = dbg.cont(until_s=60)          # runs; returns why it stopped (or None: the time ran out)
    dbg.regs(), dbg.word("ss:sp+2"), dbg.finish(), dbg.step(), dbg.backtrace(), dbg.disassemble()

How it stops: a breakpoint is checked where the 8086's clock model already
looks, at the start of each translated block (a function's entry, a jump's
target: where a C-level breakpoint falls), before the block runs or is
charged; the machine then returns in the middle of its quantum with the
8086 standing there and the 8085 not yet run up to the same time
(Machine.run finishes that quantum when it goes on).  So a run that stops
and goes on executes the same instructions at the same clocks as one that
never stopped.  A watchpoint is a Unicorn memory hook: the access is
recorded (address, value, the instruction that made it) and the run stops
at the next block start.  `step` runs one instruction (I8086.step) and can
change where later blocks begin, so a run that was stepped may differ from
one that was not by the clocks of a split block; breakpoints, `finish`
(a breakpoint at the return address), watchpoints and `cont` do not.

The 8085: registers, memory and its disassembly can be read at any stop;
it has breakpoints of its own (break85, step85), and stops as the 8086 does.
"""
from __future__ import annotations

import collections

import capstone
from unicorn import UC_HOOK_BLOCK, UC_HOOK_MEM_READ, UC_HOOK_MEM_WRITE, UC_MEM_WRITE, UcError

from . import board as B
from .clock import MASTER_HZ

REGS = ("ax", "bx", "cx", "dx", "si", "di", "bp", "sp", "cs", "ds", "es", "ss", "ip", "flags")
FLAG_NAMES = ((11, "O"), (10, "D"), (9, "I"), (8, "T"), (7, "S"), (6, "Z"), (4, "A"), (2, "P"), (0, "C"))


class Stop:
    """Why the machine stopped: `kind` (breakpoint, watch, interrupt,
    time, fault, step, finish), where (linear address) and what."""

    def __init__(self, kind, where, detail=""):
        self.kind, self.where, self.detail = kind, where, detail

    def __repr__(self):
        return f"Stop({self.kind}, {self.where:05X}h, {self.detail!r})"


class _WatchedPorts:
    """The 8086's port bus with a debugger's port watchpoints in front."""

    def __init__(self, bus, debugger):
        self.bus = bus
        self.debugger = debugger
        self.watches = []

    def read(self, port: int) -> int:
        v = self.bus.read(port)
        for p, access, value in self.watches:
            if p == port and "r" in access and (value is None or value == v):
                self.debugger._port_hit(port, v, False)
        return v

    def write(self, port: int, v: int) -> None:
        self.bus.write(port, v)
        for p, access, value in self.watches:
            if p == port and "w" in access and (value is None or value == v):
                self.debugger._port_hit(port, v, True)

    def __getattr__(self, name):
        return getattr(self.bus, name)


class Debugger:
    def __init__(self, machine, history: int = 0, servo_map: str | None = None):
        """`history`: keep the 8086's last N instructions (a block hook
        filling a ring; 0 costs nothing).  `servo_map`: the servo ROM's
        asm85 symbol map, for the 8085's names."""
        self.m = machine
        self.servo_symbols = {}
        if servo_map:
            from .symbols import load_asm85_map
            self.servo_symbols = {name.upper(): addr for name, addr in load_asm85_map(servo_map)[0].items()}
        if machine.servo is not None:
            machine.servo.core.on_break = self._on_break85
        self.cpu = machine.main.cpu
        self.symbols = machine.main.symbols
        self.stop = None
        self.poll = None             # the last cont's poll(), kept for the next
        self.watch_hits = []
        self._watches = {}           # (linear, size, access) -> Unicorn hook handles
        self._cs = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_16)
        self.cpu.on_break = self._on_break
        self._ring = collections.deque(maxlen=history) if history else None
        if history:
            self.cpu.uc.hook_add(UC_HOOK_BLOCK, self._record_block)
        faults = machine.faults
        before = getattr(faults, "on_append", None)

        def on_fault(fault):
            if before is not None:
                before(fault)
            self._ask(Stop("fault", fault.where, str(fault)))
        faults.on_append = on_fault

    # --- where to stop ------------------------------------------------------
    def address(self, where) -> int:
        return self.symbols.resolve(where)

    def break_at(self, where) -> int:
        lin = self.address(where)
        self.cpu.breakpoints.add(lin)
        return lin

    def delete(self, where) -> None:
        self.cpu.breakpoints.discard(self.address(where))

    def watch(self, where, size: int = 1, access: str = "w", value: int | None = None) -> int:
        """Stop after an access to [where, where+size): "w" writes, "r"
        reads, "rw" both; with `value`, only a write of that value."""
        lin = self.address(where)
        kinds = (UC_HOOK_MEM_WRITE if "w" in access else 0) | (UC_HOOK_MEM_READ if "r" in access else 0)
        uc = self.cpu.uc

        def hit(uc, kind, address, size_, val, _):
            write = kind == UC_MEM_WRITE
            if value is not None and (not write or val != value):
                return
            ip = self.cpu.cs_ip
            self.watch_hits.append({"address": address & 0xFFFFF, "size": size_, "value": val,
                                    "write": write, "by": (ip[0] << 4) + ip[1], "cycles": self.cpu.now_cycles()})
            self.cpu.request_break("watch")
        handles = [uc.hook_add(kinds, hit, None, base, base + size - 1)
                   for base in ((lin, lin + 0x100000) if lin < 0x10000 else (lin,))]
        self._watches.setdefault((lin, size, access), []).extend(handles)
        uc.ctl_remove_cache(0, 0x110000)          # (translations made before the hook lack its call)
        return lin

    def watch_port(self, port: int, access: str = "w", value: int | None = None) -> None:
        """Stop after the 8086 reads ("r") or writes ("w", "rw": both) I/O
        port `port` (with `value`: only a write of it, or a read that gave
        it).  The access is recorded in `watch_hits` as a memory one is."""
        cpu = self.cpu
        if not isinstance(cpu.bus, _WatchedPorts):
            cpu.bus = _WatchedPorts(cpu.bus, self)
        cpu.bus.watches.append((port & 0xFFFF, access, value))

    def _port_hit(self, port: int, value: int, write: bool) -> None:
        cs, ip = self.cpu.cs_ip
        self.watch_hits.append({"address": port, "size": 1, "value": value, "write": write, "port": True,
                                "by": (cs << 4) + ip, "cycles": self.cpu.now_cycles()})
        self.cpu.request_break("watch")

    def unwatch(self, where, size: int = 1, access: str = "w") -> None:
        for h in self._watches.pop((self.address(where), size, access), ()):
            self.cpu.uc.hook_del(h)

    def break_on_interrupt(self, vector) -> int:
        """Stop at the handler of an interrupt: its vector (int), or its
        line by name or number ("SERVO", "IRQ3", 3 as "3"): board.MAIN_IRQS
        through the 8259A's vector base.  Returns the vector."""
        if isinstance(vector, str):
            name = vector.upper().removeprefix("IRQ")
            irq = next((q for q in B.MAIN_IRQS if q.name == name or str(q.n) == name), None)
            if irq is None:
                raise KeyError(f"{vector!r}: no such interrupt line (the lines: "
                               + ", ".join(f"IRQ{q.n} {q.name}" for q in B.MAIN_IRQS) + ")")
            vector = B.PIC_VECTOR_BASE + irq.n
        before = self.cpu.on_ack

        def ack(v):
            if before is not None:
                before(v)
            if v == vector:
                self.cpu.request_break(f"interrupt {v:02X}h")
        self.cpu.on_ack = ack
        return vector

    def break_at_time(self, seconds: float) -> None:
        self.m.clock.schedule(round(seconds * MASTER_HZ), self._ask, Stop("time", 0, f"{seconds} s"))

    def break_after_cycles(self, n: int) -> None:
        self.m.clock.schedule((self.cpu.cycles + n) * self.cpu.tpc, self._ask, Stop("time", 0, f"+{n} clocks"))

    # --- running -------------------------------------------------------------
    def cont(self, until_s: float | None = None, poll=None):
        """Run until a stop or `until_s` emulated seconds (default: a minute
        more); returns the Stop, or None.  `poll()`: called between quanta
        (a console script's runner typing at the prompts)."""
        self.stop = None
        if poll is not None:
            self.poll = poll
        until = self.m.clock.now + 60 * MASTER_HZ if until_s is None else round(until_s * MASTER_HZ)

        def stop():
            if self.poll is not None:
                self.poll()
            return self.stop is not None
        self.m.run(until, stop=stop)
        return self.stop

    def finish(self, until_s: float | None = None):
        """Run until the function it stands in returns: to the return address
        ([SP] at its first instruction, else [BP+2] of its bcc frame)."""
        here = self.linear_ip()
        at_entry = self.symbols.name_at(here, reach=0) != ""
        ret = self.word("ss:sp") if at_entry else self.word("ss:bp+2")
        target = (self.cpu.reg("cs") << 4) + ret
        fresh = target not in self.cpu.breakpoints
        self.cpu.breakpoints.add(target)
        try:
            stop = self.cont(until_s)
        finally:
            if fresh:
                self.cpu.breakpoints.discard(target)
        if stop is not None and stop.where == target and stop.kind == "breakpoint":
            stop.kind = "finish"
        return stop

    def step(self):
        """One 8086 instruction."""
        self.cpu.step()
        self.stop = Stop("step", self.linear_ip())
        return self.stop

    # --- reading ---------------------------------------------------------------
    def regs(self) -> dict:
        return {r: self.cpu.reg(r) & 0xFFFF for r in REGS}

    def flags(self) -> str:
        f = self.cpu.reg("flags")
        return "".join(name if f >> bit & 1 else "-" for bit, name in FLAG_NAMES)

    def linear_ip(self) -> int:
        cs, ip = self.cpu.cs_ip
        return ((cs << 4) + ip) & 0xFFFFF

    def _linear(self, where) -> int:
        """"seg:off" with registers and +/- offsets ("ss:sp+2", "ds:1234"),
        or what `address` takes."""
        if isinstance(where, str) and ":" in where:
            seg, off = where.split(":", 1)
            return ((self._value(seg) << 4) + self._value(off)) & 0xFFFFF
        return self.address(where)

    def _value(self, text: str) -> int:
        total, sign, term = 0, 1, ""
        for ch in text.replace(" ", "") + "+":
            if ch in "+-":
                if term:
                    t = term.lower()
                    total += sign * (self.cpu.reg(t) & 0xFFFF if t in REGS else int(t.rstrip("h"), 16))
                sign, term = (1 if ch == "+" else -1), ""
            else:
                term += ch
        return total & 0xFFFF

    def read(self, where, n: int) -> bytes:
        lin = self._linear(where)
        if not 0 < n <= 0x10000:
            raise ValueError(f"{n} bytes: give 1 to 65536")
        if lin + n > 0x100000:
            raise ValueError(f"{lin:05X}h + {n}: beyond the 8086's 1 MB")
        try:
            return bytes(self.cpu.uc.mem_read(lin, n))
        except UcError:
            raise ValueError(f"{lin:05X}h..{lin + n - 1:05X}h: nothing is there (no memory on the board's "
                             "map: docs/board.md)") from None

    def word(self, where) -> int:
        return int.from_bytes(self.read(where, 2), "little")

    def long(self, where, signed: bool = True) -> int:
        return int.from_bytes(self.read(where, 4), "little", signed=signed)

    def arg(self, k: int) -> int:
        """The k-th (0-based) word argument of a bcc function standing at its
        first instruction (cdecl: [SP] is the return address)."""
        return self.word(f"ss:sp+{2 + 2 * k:x}")

    def _gate_returns(self):
        """A call through an EPROM bank's gate (tools/banks.py) returns near
        into the gate's shim, which far-returns to the address it keeps on
        the gate stack.  {shim's linear address: the segment it returns
        to}, and a reader of the gate stack's k-th address from the top."""
        names = {"gate1_back": B.region("rom2").base >> 4, "gate2_back": B.region("rom").base >> 4}
        shims = {self.symbols.linear(n): seg for n, seg in names.items() if n in self.symbols}
        if not shims or "_gate_sp" not in self.symbols:
            return {}, None
        top = self.word(self.symbols.linear("_gate_sp"))
        ds = self.symbols.linear("_gate_sp") - int(self.symbols.entries["_gate_sp"]["addr"].split(":")[1], 16)
        return shims, (lambda k: self.word(ds + ((top - 2 * (k + 1)) & 0xFFFF)))

    def backtrace(self, depth: int = 16) -> list:
        """[(linear address, "function+off")] from here up bcc's BP chain,
        through the EPROM banks' gates (their shims are left out: the caller
        on the other side is the frame)."""
        cs = self.cpu.reg("cs")
        out = [(self.linear_ip(), self.symbols.name_at(self.linear_ip()))]
        bp = self.cpu.reg("bp")
        shims, gate_stack = self._gate_returns()
        crossed = 0

        def caller(ret_off):
            nonlocal cs, crossed
            ret = (cs << 4) + ret_off
            if ret in shims:                                 # through a gate: the address it keeps
                cs = shims[ret]
                ret = (cs << 4) + gate_stack(crossed)
                crossed += 1
            return ret
        if self.symbols.name_at(self.linear_ip(), reach=0):
            ret = caller(self.word("ss:sp"))                 # (at a function's entry: no frame yet)
            out.append((ret, self.symbols.name_at(ret)))
        seen = set()
        while bp and bp not in seen and len(out) < depth:
            seen.add(bp)
            ret = caller(self.word(f"ss:{bp:x}+2"))
            if not self.symbols.name_at(ret):
                break
            out.append((ret, self.symbols.name_at(ret)))
            bp = self.word(f"ss:{bp:x}")
        return out

    def disassemble(self, where=None, count: int = 8) -> list:
        """[(linear, "label: mnemonic operands")] from `where` (default: here)."""
        lin = self.linear_ip() if where is None else self._linear(where)
        if count < 1:
            raise ValueError(f"{count} instructions: give 1 or more")
        code = self.read(lin, min(count * 6, 0x100000 - lin))
        out = []
        for ins in self._cs.disasm(code, lin & 0xFFFF):
            a = (lin & ~0xFFFF) + ins.address
            label = self.symbols.name_at(a, reach=0)
            out.append((a, (f"{label}: " if label else "") + f"{ins.mnemonic} {ins.op_str}".strip()))
            if len(out) == count:
                break
        return out

    def history(self) -> list:
        """The 8086's last instructions, oldest first (Debugger(history=N))."""
        out = []
        for addr in self._ring or ():
            blk = self.cpu._blocks.get(addr)
            out.extend(blk.addrs if blk is not None else [addr])
        return out[-(self._ring.maxlen if self._ring else 0):]

    # --- the 8085 -------------------------------------------------------------
    def address85(self, where) -> int:
        if isinstance(where, int):
            return where & 0xFFFF
        text = where.strip()
        if text.upper() in self.servo_symbols:
            return self.servo_symbols[text.upper()]
        try:
            return int(text.rstrip("hH"), 16) & 0xFFFF
        except ValueError:
            raise KeyError(f"{where!r}: no such 8085 symbol or address (give a name from servo.map.json "
                           "or a hex address)") from None

    def name85(self, pc: int) -> str:
        best = max(((a, n) for n, a in self.servo_symbols.items() if a <= pc), default=None)
        if best is None or pc - best[0] > 0x400:
            return ""
        return best[1] if best[0] == pc else f"{best[1]}+{pc - best[0]:X}h"

    def break85(self, where) -> int:
        pc = self.address85(where)
        self.m.servo.core.breakpoints.add(pc)
        return pc

    def delete85(self, where) -> None:
        self.m.servo.core.breakpoints.discard(self.address85(where))

    def step85(self):
        """One 8085 instruction (the 8086 stays where it stands)."""
        self.m.servo.core.step()
        self.stop = Stop("step85", self.m.servo.core.pc, self.name85(self.m.servo.core.pc))
        return self.stop

    def disassemble85(self, pc: int | None = None, count: int = 8) -> list:
        from scara86.emulator.cpu.i8085_ops import OPS
        from .strict import disassemble85
        core = self.m.servo.core
        pc = core.pc if pc is None else self.address85(pc)
        out = []
        for _ in range(count):
            label = self.name85(pc)
            out.append((pc, (f"{label}: " if label and "+" not in label else "") + disassemble85(core.mem, pc)))
            pc = (pc + OPS[core.mem[pc]].size) & 0xFFFF
        return out

    def _on_break85(self, pc: int) -> None:
        self.stop = Stop("breakpoint85", pc, self.name85(pc))
        self.m.breaking = True

    def regs85(self) -> dict:
        core = self.m.servo.core
        return {r: getattr(core, r) for r in ("a", "b", "c", "d", "e", "h", "l", "sp", "pc", "f")}

    # --- inside ---------------------------------------------------------------
    def _record_block(self, uc, addr, size, _):
        self._ring.append(addr)

    def _ask(self, stop: Stop) -> None:
        if self.stop is None:
            self.stop = stop

    def _on_break(self, reason: str, lin: int) -> None:
        kind = reason.split()[0]
        detail = self.symbols.name_at(lin)
        if kind == "watch" and self.watch_hits:
            h = self.watch_hits[-1]
            at = f"port {h['address']:02X}h" if h.get("port") else f"{h['address']:05X}h"
            detail = f"{'write' if h['write'] else 'read'} of {h['value']:X}h at {at} " \
                     f"by {h['by']:05X}h {self.symbols.name_at(h['by'])}"
        self.stop = Stop(kind, lin, detail)
        self.m.breaking = True
