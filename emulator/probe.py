"""The instruments' tap on the machine: a logic analyser across both boards.

A `Probe` turns what the machine does into records, one per event, in
emulated time order:

    io    a port access (IN/OUT) of either CPU
    mem   a memory-mapped I/O access: the servo I/O block (8085), the
          dual-port RAM (from either side)
    irq   an interrupt line changing level (the 8259A's IR0-7, the 8085's
          TRAP / RST 7.5 / 6.5 / 5.5 / INTR)
    ack   a CPU acknowledging an interrupt (the vector it takes)
    eoi   the 8259A ending a level's service
    ret   a handler returning: the instruction that restores the PC and SP
          the acknowledge saved (found by the stack, so any image works)

Each record is a dict: `tick` (master ticks), `t_ns`, `cpu`, `cycle` (that
CPU's clock count), `pc`, `kind`, and per kind `space`, `addr`, `value`,
`width`, `dir`, `dev`, `reg` / `line`, `level` / `vector` / `start_tick`.
Devices and registers are named by the chips themselves
(`register_name`), the servo I/O block's slot table and the dual-port
layout of `board.py`: no second table here.

Sinks (the trace file, the VCD, the servo-timing figures) say which kinds
they need (`needs`, a set of the names in `SOURCES`); only those taps are
installed, each by replacing a callback, so a machine without a probe runs
exactly the code it runs without instruments.  A sink may also say, by
`may_keep(fields)`, whether a record with those fields (the others not yet
known) could be one it keeps: the probe asks it for each CPU, port,
register and interrupt line before tapping, and taps only those (a trace
filtered to `cpu=8085 dev=DAC` leaves every other access to the native
loops, and records nothing it would throw away).  Records are produced out of
order (the 8086 runs its quantum before the 8085 runs the same one) and
handed to the sinks sorted, once no CPU or event can produce an earlier one.
"""
from __future__ import annotations

from . import board as B
from .clock import MASTER_HZ
from .chips.servo_io import ServoIO

# What a sink can ask for ("doorbell": just the 8086's OUT C0h, as an io
# record, for a sink that needs no other port).
SOURCES = ("io", "doorbell", "mmio", "dpram86", "dpram85", "irq", "ack", "eoi", "ret")

# The 8085's interrupt pins: their trace names and restart addresses
# (8085A data sheet: TRAP 24h, RST 7.5 3Ch, RST 6.5 34h, RST 5.5 2Ch).
PIN_LINES = {"trap": "TRAP", "rst75": "RST7.5", "rst65": "RST6.5", "rst55": "RST5.5", "intr": "INTR"}
PIN_VECTORS = {"trap": 0x24, "rst75": 0x3C, "rst65": 0x34, "rst55": 0x2C}


def ns(tick: int) -> int:
    """Master ticks as whole nanoseconds (rounded down)."""
    return tick * 1_000_000_000 // MASTER_HZ


def port_label(bus, port: int, direction: str, value: int) -> tuple:
    """(device, register) of a port on a board's bus, as the chip names it."""
    entry = bus.table.get(port)
    if entry is None:
        return "(nothing)", f"port {port:02X}h"
    dev, off, name = entry
    part = getattr(dev, "PART", name)
    label = part if name.lower() in (part.lower(), "i" + part.lower()) else f"{part} {name}"
    return label, dev.register_name(off, direction, value)


class Probe:
    def __init__(self, machine, sinks):
        self.machine = machine
        self.sinks = list(sinks)
        self.needs = set()
        for s in self.sinks:
            self.needs |= set(s.needs)
        unknown = self.needs - set(SOURCES)
        if unknown:
            raise ValueError(f"probe: unknown sources {sorted(unknown)}")
        self._buf = []
        self._seq = 0
        self._frames86 = []          # (return linear, SS, SP, line, ack tick, CS:IP) per nested interrupt
        self._frames85 = []          # (return PC, SP, line, ack tick)
        self.clock = machine.clock
        self.main = machine.main
        self.servo = machine.servo
        self._asked = {}
        self._tpc86 = machine.main.cpu.tpc
        self._tpc85 = machine.servo.cpu.tpc if machine.servo is not None else 1
        self._attach()
        machine.probe = self

    # --- records ------------------------------------------------------------
    def emit(self, tick: int, rec: dict) -> None:
        rec["tick"] = tick
        self._seq += 1
        self._buf.append((tick, self._seq, rec))

    def flush(self, safe: int | None = None) -> None:
        """Hand the sinks every record up to master tick `safe` (all, if None)
        -- and before a PIT fall still to be carried out at its time (its
        record comes then: chips/i8253.py)."""
        buf = self._buf
        if not buf:
            return
        if safe is not None:
            for c in self.main.pit.counters:
                fall = c.pending_fall_tick()
                if fall is not None and fall <= safe:
                    safe = fall - 1
        buf.sort()
        if safe is None:
            out, self._buf = buf, []
        else:
            k = 0
            while k < len(buf) and buf[k][0] <= safe:
                k += 1
            if not k:
                return
            out, self._buf = buf[:k], buf[k:]
        for _, _, rec in out:
            rec["t_ns"] = ns(rec["tick"])
            for s in self.sinks:
                s.record(rec)

    def close(self) -> None:
        for c in self.main.pit.counters:
            c.settle()                       # (a fall due by now, carried out late: its record too)
        self.flush()
        for s in self.sinks:
            s.close()
        self.machine.probe = None

    # --- where each CPU is --------------------------------------------------
    def _at86(self) -> tuple:
        cpu = self.main.cpu
        cs, ip = cpu.cs_ip
        return cpu.now_cycles(), f"{cs:04X}:{ip:04X}"

    def _pc85(self, t: int) -> str:
        core = self.servo.core
        off = t - core.t
        blk = core._blocks.get(core.pc)
        pc = blk.offsets.get(off) if blk is not None else None
        if pc is None:
            pc = core.pc
        return f"{pc:04X}"

    # --- installing the taps ------------------------------------------------
    def _keeps(self, source: str, fields: dict) -> bool:
        """Whether any sink that needs `source` may keep a record with these
        fields (a sink without `may_keep` keeps all it needs)."""
        key = (source, tuple(sorted(fields.items())))
        got = self._asked.get(key)
        if got is None:
            got = self._asked[key] = self._wanted(source, fields)
        return got

    def _wanted(self, source: str, fields: dict) -> bool:
        return any(source in s.needs and (not hasattr(s, "may_keep") or s.may_keep(fields)) for s in self.sinks)

    def _lines(self, source: str, cpu: str, kind: str, lines) -> set:
        """The interrupt lines of `lines` some sink may keep a `kind` record of."""
        return {ln for ln in lines if self._keeps(source, {"cpu": cpu, "kind": kind, "line": ln})}

    def _attach(self) -> None:
        need = self.needs
        if "io" in need:
            self._tap_bus(self.main.bus, "i8086", 0x10000)
            if self.servo is not None:
                self._tap_bus(self.servo.bus, "i8085", 0x100)
        elif "doorbell" in need:
            self._tap_doorbell()
        if "dpram86" in need:
            self._tap_dpram86()
        if self.servo is not None and need & {"mmio", "dpram85"}:
            self._tap_servo_memory("mmio" in need, "dpram85" in need)
        if "irq" in need:
            self._tap_irq_lines()
        if need & {"ack", "ret"}:
            self._tap_acks()
        if "eoi" in need and self._lines("eoi", "i8086", "eoi", [f"IRQ{n}" for n in range(8)]):
            self.main.pic.on_eoi = self._eoi

    def _tap_bus(self, bus, cpu_name: str, ports: int) -> None:
        read, write = bus.read, bus.write
        main = cpu_name == "i8086"
        kept = {}             # (port, "r") or (port, value written) -> a sink may keep its record

        def keeps(port, direction, value):
            key = (port, direction if direction == "r" else value)
            got = kept.get(key)
            if got is None:
                dev, reg = port_label(bus, port, direction, value)
                got = kept[key] = self._keeps("io", {"cpu": cpu_name, "kind": "io", "addr": port,
                                                     "dir": direction, "dev": dev, "reg": reg})
            return got

        def any_kept():
            if not self._keeps("io", {"cpu": cpu_name, "kind": "io"}):
                return False
            for port in range(ports):
                if port not in bus.table:
                    # (no device: one name whatever the value; not cached, 64 K of them)
                    dev, reg = port_label(bus, port, "r", 0)
                    if any(self._wanted("io", {"cpu": cpu_name, "kind": "io", "addr": port, "dir": d,
                                               "dev": dev, "reg": reg}) for d in "rw"):
                        return True
                    continue
                if keeps(port, "r", 0):
                    return True
                # (a register's name may depend on the value written: every byte)
                if any(keeps(port, "w", value) for value in range(256)):
                    return True
            return False
        if not any_kept():
            return

        def where():
            if main:
                return self._at86()
            t = self.clock.now // self._tpc85
            return t, self._pc85(t)

        def traced_read(port):
            if not keeps(port, "r", 0):
                return read(port)
            dev, reg = port_label(bus, port, "r", 0)
            value = read(port)
            cycle, pc = where()
            self.emit(self.clock.now, {"cpu": cpu_name, "cycle": cycle, "pc": pc, "kind": "io", "space": "io",
                                       "addr": port, "value": value, "width": 1, "dir": "r",
                                       "dev": dev, "reg": reg})
            return value

        def traced_write(port, value):
            if not keeps(port, "w", value & 0xFF):
                write(port, value)
                return
            dev, reg = port_label(bus, port, "w", value)
            cycle, pc = where()
            self.emit(self.clock.now, {"cpu": cpu_name, "cycle": cycle, "pc": pc, "kind": "io", "space": "io",
                                       "addr": port, "value": value & 0xFF, "width": 1, "dir": "w",
                                       "dev": dev, "reg": reg})
            write(port, value)

        bus.read, bus.write = traced_read, traced_write

    def _tap_doorbell(self) -> None:
        bell = self.main.doorbell
        port = next(p.base for p in B.MAIN_PORTS if p.device == "doorbell")
        write = bell.write

        def traced_write(offset, value):
            cycle, pc = self._at86()
            self.emit(self.clock.now, {"cpu": "i8086", "cycle": cycle, "pc": pc, "kind": "io", "space": "io",
                                       "addr": port + offset, "value": value & 0xFF, "width": 1, "dir": "w",
                                       "dev": "doorbell", "reg": bell.register_name(offset, "w", value)})
            write(offset, value)
        bell.write = traced_write

    def _dpram_kept(self, cpu: str, dp) -> set:
        """(offset, direction) of the dual-port RAM's bytes some sink may keep
        `cpu`'s access records of."""
        return {(off, d) for off in range(dp.size) for d in "rw"
                if self._keeps("dpram86" if cpu == "i8086" else "dpram85",
                               {"cpu": cpu, "kind": "mem", "addr": dp.base + off, "dir": d,
                                "dev": "dual-port RAM", "reg": B.dpram_field(off)})}

    def _tap_dpram86(self) -> None:
        from unicorn import UC_HOOK_MEM_READ, UC_HOOK_MEM_WRITE
        cpu = self.main.cpu
        dp = B.region("dpram")
        base = dp.base
        kept = self._dpram_kept("i8086", dp)
        if not kept:
            return
        lo, hi = min(o for o, _ in kept), max(o for o, _ in kept)
        # Unicorn brings IP up to date for an access only where a memory hook
        # covers it: this empty one makes the MMIO callback see the very
        # instruction (and so its clock), not its block's start.
        cpu.uc.hook_add(UC_HOOK_MEM_READ | UC_HOOK_MEM_WRITE, lambda *a: None, None, base + lo, base + hi)
        cpu.uc.ctl_remove_cache(0, 0x110000)

        def access(direction, linear, size, value):
            if not any((linear - base + i, direction) in kept for i in range(size)):
                return
            cpu._sync_clock()
            cycle, pc = self._at86()
            self.emit(self.clock.now, {"cpu": "i8086", "cycle": cycle, "pc": pc, "kind": "mem", "space": "mem",
                                       "addr": linear, "value": value, "width": size, "dir": direction,
                                       "dev": "dual-port RAM", "reg": B.dpram_field(linear - base)})
        cpu.on_mmio = access

    def _tap_servo_memory(self, mmio: bool, dpram: bool) -> None:
        core = self.servo.core
        tpc = self._tpc85
        dp = B.region("dpram", B.SERVO_MEMORY)
        io = B.region("servo_io", B.SERVO_MEMORY)
        read, write = core.on_read, core.on_write
        io_kept = {(off, d) for off in range(io.size) for d in "rw" if mmio and self._keeps(
            "mmio", {"cpu": "i8085", "kind": "mem", "addr": io.base + off, "dir": d,
                     "dev": ServoIO.register_name(off)[0], "reg": ServoIO.register_name(off)[1]})}
        dp_kept = self._dpram_kept("i8085", dp) if dpram else set()
        if not io_kept and not dp_kept:
            return
        if io_kept:
            # Those registers' accesses through the tap below; the native
            # loop keeps the rest of the block.
            self.servo.io.observed = frozenset(io_kept)
            core._nat = None
        if dp_kept:
            # (all its pages: the board's pending writes then land through
            # its _read / _write, which a page left native would miss)
            self.servo.traced = True
            for page in range(dp.base >> 8, dp.end >> 8):
                core.rk[page] = 1
                core.wk[page] = 1

        def rec(direction, addr, value, t):
            off = addr - (dp.base if dp.base <= addr < dp.end else io.base)
            if (off, direction) not in (dp_kept if dp.base <= addr < dp.end else io_kept):
                return
            if dp.base <= addr < dp.end:
                dev, reg = "dual-port RAM", B.dpram_field(addr - dp.base)
            else:
                dev, reg = ServoIO.register_name(addr - io.base)
            self.emit(t * tpc, {"cpu": "i8085", "cycle": t, "pc": self._pc85(t), "kind": "mem", "space": "mem",
                                "addr": addr, "value": value, "width": 1, "dir": direction,
                                "dev": dev, "reg": reg})

        def traced_read(addr, t):
            if dp.base <= addr < dp.end:
                value = read(addr, t)
                rec("r", addr, value, t)
                return value
            value = read(addr, t)
            if io_kept and io.base <= addr < io.end:
                rec("r", addr, value, t)
            return value

        def traced_write(addr, value, t):
            if dp.base <= addr < dp.end:
                rec("w", addr, value, t)
                write(addr, value, t)
                return
            if io_kept and io.base <= addr < io.end:
                rec("w", addr, value, t)
            write(addr, value, t)

        core.on_read, core.on_write = traced_read, traced_write

    def _tap_irq_lines(self) -> None:
        pic = self.main.pic
        set_irq = pic.set_irq
        tpc86 = self._tpc86
        cpu86 = self.main.cpu
        kept86 = self._lines("irq", "i8086", "irq", [f"IRQ{n}" for n in range(8)])

        def traced_set_irq(n, level):
            if bool(pic._pins >> n & 1) != bool(level) and f"IRQ{n}" in kept86:
                now = self.clock.now
                # `cycle`: where the 8086's own clock stands as the line changes
                # (ahead of the record's time when it ran on in its quantum).
                cycle = cpu86.now_cycles() if cpu86._running else max(cpu86.cycles, now // tpc86)
                self.emit(now, {"cpu": "i8086", "cycle": cycle, "pc": None, "kind": "irq",
                                "line": f"IRQ{n}", "level": 1 if level else 0})
            set_irq(n, level)
        if kept86:
            pic.set_irq = traced_set_irq
        if self.servo is None:
            return
        core = self.servo.core
        set_pin = core.set_pin
        tpc85 = self._tpc85
        kept85 = self._lines("irq", "i8085", "irq", PIN_LINES.values())
        if not kept85:
            return

        def traced_set_pin(name, level):
            if core.pins[name] != bool(level) and PIN_LINES[name] in kept85:
                now = self.clock.now
                self.emit(now, {"cpu": "i8085", "cycle": max(core.t, now // tpc85), "pc": None, "kind": "irq",
                                "line": PIN_LINES[name], "level": 1 if level else 0})
            set_pin(name, level)
        core.set_pin = traced_set_pin
        if PIN_LINES["rst75"] in kept85:
            self.servo.i8155.watch_edges(True)      # (the timer's falls at their own times, as records)

    def _tap_acks(self) -> None:
        from unicorn import UC_HOOK_BLOCK
        from unicorn import x86_const as U
        cpu = self.main.cpu
        pic = self.main.pic
        tpc86 = self._tpc86
        lines86 = [f"IRQ{n}" for n in range(8)] + [f"INT {v:02X}h" for v in range(256)]
        acks86 = self._lines("ack", "i8086", "ack", lines86)
        rets86 = self._lines("ret", "i8086", "ret", lines86)

        def line86(vector):
            n = vector - (pic.vector_base & 0xF8)
            return f"IRQ{n}" if 0 <= n < 8 else f"INT {vector:02X}h"

        frames = self._frames86

        def returned86(lin, at):
            """Pop (and record) every open handler whose return lands here."""
            rd = cpu._rd
            sp, ss = rd(U.UC_X86_REG_SP), rd(U.UC_X86_REG_SS)
            while frames and frames[-1][0] == lin and frames[-1][2] == sp and frames[-1][1] == ss:
                _, _, _, line, start, pc = frames.pop()
                if line in rets86:
                    self.emit(at * tpc86, {"cpu": "i8086", "cycle": at, "pc": pc, "kind": "ret", "line": line,
                                           "start_tick": start})

        def ack86(vector):
            cs, ip = cpu.cs_ip
            if rets86 and frames:
                # A handler's IRET can end the run just before the block it
                # returns to (the clock hook stops there, and the hooks after
                # it are not called): the return is seen here instead.
                returned86((cs << 4) + ip, cpu.cycles)
            tick = cpu.cycles * tpc86
            line = line86(vector)
            if line in acks86:
                self.emit(tick, {"cpu": "i8086", "cycle": cpu.cycles, "pc": f"{cs:04X}:{ip:04X}", "kind": "ack",
                                 "line": line, "vector": vector})
            if rets86:
                rd = cpu._rd
                self._frames86.append(((cs << 4) + ip, rd(U.UC_X86_REG_SS), rd(U.UC_X86_REG_SP), line, tick,
                                       f"{cs:04X}:{ip:04X}"))
        if acks86 or rets86:
            cpu.on_ack = ack86
        if rets86:
            def block86(uc, addr, size, _):
                if frames and addr == frames[-1][0]:
                    # The clock hook ran first: the block's start is where the return ended.
                    returned86(addr, cpu.block_start())
            cpu.uc.hook_add(UC_HOOK_BLOCK, block86)
            cpu.uc.ctl_remove_cache(0, 0x110000)
        if self.servo is None:
            return
        core = self.servo.core
        tpc85 = self._tpc85
        frames85 = self._frames85
        acks85 = self._lines("ack", "i8085", "ack", PIN_LINES.values())
        rets85 = self._lines("ret", "i8085", "ret", PIN_LINES.values())

        def rewatch():
            # (the core calls block85 at the boundary where the innermost
            # open handler returns -- natively watched, no Python per block)
            core.watch_pc, core.watch_sp = frames85[-1][:2] if frames85 else (-1, -1)

        def block85():
            while frames85 and core.pc == frames85[-1][0] and core.sp == frames85[-1][1]:
                pc, sp, line, start = frames85.pop()
                if line in rets85:
                    self.emit(core.t * tpc85, {"cpu": "i8085", "cycle": core.t, "pc": f"{pc:04X}",
                                               "kind": "ret", "line": line, "start_tick": start})
            rewatch()

        def ack85(which):
            tick = core.t * tpc85
            line = PIN_LINES[which]
            if line in acks85:
                self.emit(tick, {"cpu": "i8085", "cycle": core.t, "pc": f"{core.pc:04X}", "kind": "ack",
                                 "line": line, "vector": PIN_VECTORS.get(which)})
            if rets85:
                block85()                    # a return just before this acknowledge
                frames85.append((core.pc, core.sp, line, tick))
                rewatch()
        if acks85 or rets85:
            core.on_ack = ack85
        if rets85:
            core.on_watch = block85
            rewatch()

    def _eoi(self, level: int) -> None:
        cycle, pc = self._at86()
        self.emit(self.clock.now, {"cpu": "i8086", "cycle": cycle, "pc": pc, "kind": "eoi", "line": f"IRQ{level}"})


class OpenHandlers:
    """The interrupt handlers the probe has seen begin and not yet end (its
    frames), as a snapshot keeps them: a run resumed inside a handler then
    records that handler's return as the run that never stopped did.  A
    root of a snapshot beside the session (tools/boot.py); loading puts
    the saved frames back into the probe."""

    SNAPSHOT_SKIP = ("_probe",)
    SNAPSHOT_OPTIONAL = True      # (a state saved without the probe: nothing open to put back)

    def __init__(self, probe):
        self._probe = probe

    def snapshot_extra(self) -> dict:
        return {"f86": [list(f) for f in self._probe._frames86], "f85": [list(f) for f in self._probe._frames85]}

    @staticmethod
    def snapshot_check(saved) -> None:
        ok = isinstance(saved, dict) and sorted(saved) == ["f85", "f86"] and all(
            isinstance(fs, list) and all(isinstance(f, list) and len(f) <= 8 and all(
                type(v) in (int, str) for v in f) for f in fs) for fs in saved.values())
        if not ok:
            raise ValueError("the probe's open handlers are not lists of numbers and names")

    def restore_extra(self, saved: dict) -> None:
        probe = self._probe
        probe._frames86[:] = [tuple(f) for f in saved["f86"]]
        probe._frames85[:] = [tuple(f) for f in saved["f85"]]
        if probe.servo is not None and probe._frames85 and probe.servo.core.on_watch is not None:
            core = probe.servo.core                  # (the innermost one's return watched again)
            core.watch_pc, core.watch_sp = probe._frames85[-1][:2]

