"""`scara86 boot --debug`: the debugger's command line (emulator/debugger.py).

The machine stops before its first instruction; commands come from the
terminal (or a pipe), one a line; the console's output is shown as it
comes, and its input is the --script's lines (typed at the prompts, as in a
scripted run) or what `type` gives.

    b WHERE          break at a symbol (mlib_ik, _mlib_ik, _mcom_lset+12Bh), SEG:OFF (F000:BC52)
                     or a linear hex address (FBC52h, 0xFBC52, FBC52: as bt and dis print it)
    d WHERE          delete that breakpoint
    w WHERE [N] [r|w|rw] [=V]   watch N bytes (default 1, writes; =V: that value)
    wp PORT [r|w|rw] [=V]       watch an 8086 I/O port (hex)
    int VEC|LINE     break at the handler of INT VEC (hex: 23h) or of a line (SERVO, IRQ3, 3)
    until T          break at T emulated seconds;  cycles N: after N more 8086 clocks
    c                continue;  s  one instruction;  n  over a CALL;  f  finish (to the return)
    r                registers and flags;  r85  the 8085's
    b85 WHERE / d85 WHERE / s85   the 8085: break at a servo.map.json label or hex address, delete, one instruction
    x WHERE [N]      N bytes from WHERE (ds:si+4, ss:sp, a symbol ...);  dis [WHERE] [N];  dis85 [ADDR] [N]
    bt               backtrace (bcc's BP chain);  last [N]  the last N instructions run (32 kept)
    type TEXT        type TEXT and Enter at the console
    q                leave (the run ends there)
"""
from __future__ import annotations

import shlex
import sys

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.debugger import Debugger


class DebugCLI:
    def __init__(self, machine, session, runner, out=None, limit_s: float = 600.0, servo_map=None):
        self.m = machine
        self.session = session
        self.runner = runner
        self.out = out or sys.stdout
        self.limit_s = limit_s
        self.dbg = Debugger(machine, history=32, servo_map=servo_map)
        self._shown = 0

    def say(self, text: str) -> None:
        self.out.write(text + "\n")
        self.out.flush()

    def console(self) -> None:
        """What the firmware printed since last time."""
        new = bytes(self.session.out[self._shown:])
        self._shown = len(self.session.out)
        if new:
            self.say(new.decode("latin-1").replace("\r\n", "\n").rstrip("\n"))

    def where(self) -> str:
        lin = self.dbg.linear_ip()
        cs, ip = self.m.main.cpu.cs_ip
        name = self.dbg.symbols.name_at(lin)
        t = self.m.main.cpu.time / MASTER_HZ
        return f"{cs:04X}:{ip:04X} {name}  (8086 clock {self.m.main.cpu.cycles}, {t:.6f} s)"

    def report(self, stop) -> None:
        self.console()
        if stop is None:
            self.say(f"[no stop by {self.limit_s} s] {self.where()}")
        elif stop.kind.endswith("85"):
            core = self.m.servo.core
            self.say(f"[{stop.kind}{': ' + stop.detail if stop.detail else ''}] 8085 at {core.pc:04X} "
                     f"(T-state {core.t}, {core.t * self.m.servo.cpu.tpc / MASTER_HZ:.6f} s)")
            for a, text in self.dbg.disassemble85(count=1):
                self.say(f"  {a:04X}  {text}")
            return
        else:
            self.say(f"[{stop.kind}{': ' + stop.detail if stop.detail else ''}] {self.where()}")
        for a, text in self.dbg.disassemble(count=1):
            self.say(f"  {a:05X}  {text}")

    def step_report(self) -> None:
        """One instruction, and what it cost."""
        before = self.m.main.cpu.cycles
        stop = self.dbg.step()
        self.console()
        self.say(f"[step: {self.m.main.cpu.cycles - before} clocks] {self.where()}")
        for a, text in self.dbg.disassemble(count=1):
            self.say(f"  {a:05X}  {text}")
        return stop

    def run(self, lines) -> int:
        self.say(f"scara86 debugger: stopped at power-on, {self.where()}; 'help' lists the commands")
        for line in lines:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            self.say(f"(dbg) {line}")
            try:
                if self.command(line) == "quit":
                    break
            except (KeyError, ValueError) as e:
                self.say(f"? {e.args[0] if e.args else e}")
            except IndexError:
                self.say(f"? {line.split()[0]}: an argument is missing ('help' lists the forms)")
        self.console()
        return 0

    def command(self, line: str):
        words = shlex.split(line)
        cmd, rest = words[0].lower(), words[1:]
        if cmd in ("q", "quit"):
            return "quit"
        do = self._COMMANDS.get(cmd)
        if do is None:
            raise ValueError(f"unknown command {cmd!r} ('help' lists them)")
        getattr(self, do)(rest)
        return None

    def _cont(self) -> dict:
        """cont()'s arguments: to the session's limit, the script typed on."""
        return dict(until_s=self.limit_s, poll=self.runner.poll if self.runner else None)

    # (each command's words after its name: `rest`)
    def _do_help(self, rest):
        self.say(__doc__.split("\n\n", 2)[2].rstrip())

    def _do_b(self, rest):
        d = self.dbg
        self.say(f"breakpoint at {d.break_at(rest[0]):05X}h {d.symbols.name_at(d.address(rest[0]))}")

    def _do_d(self, rest):
        d = self.dbg
        d.delete(rest[0])

    def _do_wp(self, rest):
        d = self.dbg
        port = int(rest[0].rstrip("hH"), 16)
        access = next((w for w in rest[1:] if w in ("r", "w", "rw")), "w")
        value = next((int(w[1:], 0) for w in rest[1:] if w.startswith("=")), None)
        d.watch_port(port, access, value)
        self.say(f"watching port {port:02X}h ({access})")

    def _do_w(self, rest):
        d = self.dbg
        n = int(rest[1]) if len(rest) > 1 and rest[1].isdigit() else 1
        access = next((w for w in rest[1:] if w in ("r", "w", "rw")), "w")
        value = next((int(w[1:], 0) for w in rest[1:] if w.startswith("=")), None)
        self.say(f"watching {n} byte(s) at {d.watch(rest[0], n, access, value):05X}h ({access})")

    def _do_int(self, rest):
        d = self.dbg
        arg = rest[0]
        hexa = arg[:-1] if arg[-1:] in "hH" else arg[2:] if arg.lower().startswith("0x") else None
        v = d.break_on_interrupt(int(hexa, 16) if hexa is not None else arg)
        self.say(f"break at the handler of INT {v:02X}h")

    def _do_until(self, rest):
        d = self.dbg
        t = float(rest[0])
        now = self.m.main.cpu.time / MASTER_HZ
        if not now < t <= 1e8:
            raise ValueError(f"until {rest[0]}: give a time after now ({now:.6f} s) in emulated seconds")
        d.break_at_time(t)
        self.say(f"will stop at {t:.6f} s (now {now:.6f} s)")

    def _do_cycles(self, rest):
        d = self.dbg
        n = int(rest[0], 0)
        if n < 1:
            raise ValueError(f"cycles {rest[0]}: give 1 or more 8086 clocks")
        d.break_after_cycles(n)
        self.say(f"will stop after {n} more 8086 clocks (at clock {self.m.main.cpu.cycles + n})")

    def _do_c(self, rest):
        d = self.dbg
        cont = self._cont()
        self.report(d.cont(**cont))

    def _do_s(self, rest):
        self.step_report()

    def _do_n(self, rest):
        d = self.dbg
        cont = self._cont()
        here = d.disassemble(count=2)
        if here and here[0][1].split(": ")[-1].startswith("call") and len(here) > 1:
            nxt = here[1][0]
            fresh = nxt not in self.m.main.cpu.breakpoints
            d.break_at(nxt)
            try:
                self.report(d.cont(**cont))
            finally:
                if fresh:
                    d.delete(nxt)
        else:
            self.step_report()

    def _do_f(self, rest):
        d = self.dbg
        self.report(d.finish(self.limit_s))

    def _do_r(self, rest):
        d = self.dbg
        r = d.regs()
        self.say("  ".join(f"{k.upper()}={r[k]:04X}" for k in r if k != "flags") + f"  flags {d.flags()}")

    def _do_r85(self, rest):
        d = self.dbg
        r = d.regs85()
        self.say("  ".join(f"{k.upper()}={v:02X}" if k not in ("sp", "pc") else f"{k.upper()}={v:04X}"
                           for k, v in r.items()))

    def _do_x(self, rest):
        d = self.dbg
        n = int(rest[1], 0) if len(rest) > 1 else 16
        data = d.read(rest[0], n)
        for k in range(0, n, 16):
            self.say(f"  {data[k:k + 16].hex(' ')}")

    def _do_dis(self, rest):
        d = self.dbg
        where = rest[0] if rest else None
        for a, text in d.disassemble(where, int(rest[1]) if len(rest) > 1 else 8):
            self.say(f"  {a:05X}  {text}")

    def _do_b85(self, rest):
        d = self.dbg
        pc = d.break85(rest[0])
        self.say(f"8085 breakpoint at {pc:04X}h {d.name85(pc)}")

    def _do_d85(self, rest):
        d = self.dbg
        d.delete85(rest[0])

    def _do_s85(self, rest):
        d = self.dbg
        self.report(d.step85())

    def _do_dis85(self, rest):
        d = self.dbg
        for pc, text in d.disassemble85(rest[0] if rest else None, int(rest[1]) if len(rest) > 1 else 8):
            self.say(f"  {pc:04X}  {text}")

    def _do_bt(self, rest):
        d = self.dbg
        for k, (a, name) in enumerate(d.backtrace()):
            self.say(f"  #{k} {a:05X}h {name}")

    def _do_last(self, rest):
        d = self.dbg
        n = int(rest[0], 0) if rest else 32
        if n < 1:
            raise ValueError(f"last {rest[0]}: give 1 or more")
        for a in d.history()[-n:]:
            self.say(f"  {a & 0xFFFFF:05X}  {d.disassemble(a, 1)[0][1]}")

    def _do_type(self, rest):
        self.session.type((" ".join(rest) + "\r").encode("latin-1"))

    _COMMANDS = {"help": "_do_help", "b": "_do_b", "d": "_do_d", "wp": "_do_wp", "w": "_do_w", "int": "_do_int",
                 "until": "_do_until", "cycles": "_do_cycles", "c": "_do_c", "continue": "_do_c", "s": "_do_s",
                 "step": "_do_s", "n": "_do_n", "next": "_do_n", "f": "_do_f", "finish": "_do_f", "r": "_do_r",
                 "r85": "_do_r85", "x": "_do_x", "dis": "_do_dis", "b85": "_do_b85", "d85": "_do_d85",
                 "s85": "_do_s85", "dis85": "_do_dis85", "bt": "_do_bt", "last": "_do_last", "type": "_do_type"}
