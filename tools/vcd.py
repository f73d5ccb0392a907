"""Waveforms: `scara86 boot ... --vcd FILE.vcd`, for GTKWave or any VCD viewer.

Time is emulated nanoseconds (timescale 1 ns).  The signals, all derived
from the probe's records (`emulator/probe.py`):

    servo.J1 .. servo.J4   dac (real, volts: what the converter puts out),
                           position (the encoder count extended to 32 bits,
                           AX_ACTUAL) and setpoint (AX_SETPT, 16 bits signed),
                           both read from the dual-port RAM as each servo
                           tick starts
    servo.TRAP RST7_5 RST6_5 RST5_5    the 8085's interrupt pins
    servo.tick_handler     1 while the RST 7.5 handler runs (acknowledge to
                           its return); doorbell_handler for RST 6.5
    servo.gripper          1 = the valve closes the jaws (slot 4, amplifier bit 0)
    servo.brake            1 = the Z brake holds (Z's amplifier byte, bit 1 clear)
    main.IRQ0 .. IRQ4      the 8259A's inputs (a pulse, such as IRQ3, is
                           drawn 1 us wide)
    main.tick_handler      1 while the 8086's IRQ0 handler runs (to its IRET);
                           console_handler IRQ1, pendant_handler IRQ2, servo_handler
                           IRQ3, estop_handler IRQ4 (board.MAIN_IRQS' names)
    console.tx / rx, pendant.tx / rx   the byte the firmware wrote to (read
                           from) the 8251A's data register, for one character
                           time; z between characters (and for 1 ns before a
                           byte that repeats the one before)
    ppi.inputs             port A as the 8086 last read it (the external inputs)
    ppi.outputs            port B as last written (the external outputs)
    ppi.port_c             port C (brake release, E-stop chain) as last accessed
"""
from __future__ import annotations

import heapq

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.chips import servo_io as SIO

PULSE_NS = 1000
_PINS = {"TRAP": "TRAP", "RST7.5": "RST7_5", "RST6.5": "RST6_5", "RST5.5": "RST5_5"}
_SERVO_SPANS = {"RST7.5": "tick_handler", "RST6.5": "doorbell_handler"}
# The 8086's handler spans, named for the board description's lines (IRQ_TICK: tick_handler ...).
_MAIN_SPANS = {f"IRQ{irq.n}": f"{irq.name.lower()}_handler" for irq in B.MAIN_IRQS}
_UART_PORTS = {("8251A console", "transmit data"): ("console", "tx"), ("8251A console", "receive data"): ("console",
                                                                                                          "rx"),
               ("8251A pendant", "transmit data"): ("pendant", "tx"), ("8251A pendant", "receive data"): ("pendant",
                                                                                                          "rx")}


class VCDSink:
    needs = {"io", "mmio", "irq", "ack", "ret"}

    def __init__(self, path: str, machine):
        self.machine = machine
        self._f = open(path, "w")
        self.w = None                    # (made at the first record: its time and values are the run's there)
        self.vars = {}
        self.last = {}
        self._dac_low = [0] * len(SIO.AXES)
        self._raised = {}
        self._later = []                 # (t, seq, var key, value): changes drawn after their cause
        self._seq = 0
        self._dp = B.DPRAM_LAYOUT["DP_AXIS"]
        self._ax = B.DPRAM_AXIS
        self._t = 0

    _SERVO_REGS = frozenset(SIO.SLOT_REGS[r] for r in (SIO.DAC_LO, SIO.DAC_HI, SIO.AMP))

    def may_keep(self, rec: dict) -> bool:
        """Which accesses the waveforms are drawn from (the probe taps only
        those): the servo I/O block's DAC and amplifier writes, the UARTs'
        data registers and the 8255's ports; every interrupt record.  (A
        field not known yet may be anything.)"""
        kind = rec.get("kind")
        dev, reg = rec.get("dev"), rec.get("reg")
        if kind == "mem":
            if rec.get("cpu", "i8085") != "i8085" or rec.get("dir", "w") != "w":
                return False
            return dev is None or (dev.startswith("servo I/O ") and reg in self._SERVO_REGS)
        if kind == "io":
            return dev is None or (dev, reg) in _UART_PORTS or (dev == "8255A ppi" and reg.startswith("port "))
        return True

    def _now_values(self) -> dict:
        """The signals' values as the machine holds them now -- a run
        resumed from a state file starts with its axes, DACs, gripper,
        brake and ports where they stand, not at power-on's zeros."""
        m, out = self.machine, {}
        if m.servo is not None:
            io, dp = m.servo.io, m.servo.dpram
            for n, axis in enumerate(B.AXIS_NAMES):
                base = self._dp + n * self._ax["AX_SIZE"]
                a, sp = base + self._ax["AX_ACTUAL"], base + self._ax["AX_SETPT"]
                out[f"{axis}.dac"] = io.dac_volts(n)
                out[f"{axis}.position"] = int.from_bytes(dp[a:a + 4], "little", signed=True)
                out[f"{axis}.setpoint"] = int.from_bytes(dp[sp:sp + 2], "little", signed=True)
            out["gripper"] = int(io.amp[SIO.AXES.index("GRIP")]) & 1
            out["brake"] = 0 if int(io.amp[SIO.AXES.index("Z")]) & 2 else 1
        ppi = m.main.ppi
        out["ppi.A"], out["ppi.B"], out["ppi.C"] = ppi.pins["A"], ppi.latch["B"], ppi.latch["C"]
        return out

    def begin(self) -> None:
        """The run goes on from a state file (--load-state): the waveforms
        start here, with the machine's values (called once it is loaded)."""
        if self.w is None:
            self._open(self.machine.clock.now * 1_000_000_000 // MASTER_HZ)

    def _open(self, t: int) -> None:
        from vcd import VCDWriter
        self.w = VCDWriter(self._f, timescale="1 ns", date="emulated", version="scara86", init_timestamp=t)
        now = self._now_values() if t > 0 else {}
        reg = self.w.register_var

        def var(key, scope, name, kind, size, init):
            init = now.get(key, init)
            self.vars[key] = reg(scope, name, kind, size=size, init=init) if size else reg(scope, name, kind, init=init)
            self.last[key] = init
        for axis in B.AXIS_NAMES:
            var(f"{axis}.dac", f"servo.{axis}", "dac", "real", None, 0.0)
            var(f"{axis}.position", f"servo.{axis}", "position", "integer", 32, 0)
            var(f"{axis}.setpoint", f"servo.{axis}", "setpoint", "integer", 16, 0)
        for line, name in _PINS.items():
            var(line, "servo", name, "wire", 1, 0)
        for line, name in _SERVO_SPANS.items():
            var(("span", "i8085", line), "servo", name, "wire", 1, 0)
        var("gripper", "servo", "gripper", "wire", 1, 0)
        var("brake", "servo", "brake", "wire", 1, 1)
        for irq in B.MAIN_IRQS:
            var(f"IRQ{irq.n}", "main", f"IRQ{irq.n}", "wire", 1, 0)
        for line, name in _MAIN_SPANS.items():
            var(("span", "i8086", line), "main", name, "wire", 1, 0)
        for dev, d in (("console", "tx"), ("console", "rx"), ("pendant", "tx"), ("pendant", "rx")):
            var((dev, d), dev, d, "reg", 8, "z")
        var("ppi.A", "ppi", "inputs", "reg", 8, 0)
        var("ppi.B", "ppi", "outputs", "reg", 8, 0)
        var("ppi.C", "ppi", "port_c", "reg", 8, 0)
        self._t = t

    def _set(self, t: int, key, value) -> None:
        if self.last.get(key, None) == value:
            return
        self.last[key] = value
        self.w.change(self.vars[key], t, value)

    def _defer(self, t: int, key, value) -> None:
        self._seq += 1
        heapq.heappush(self._later, (t, self._seq, key, value))

    def _catch_up(self, t: int) -> None:
        later = self._later
        while later and later[0][0] <= t:
            tl, _, key, value = heapq.heappop(later)
            self._set(tl, key, value)

    def _sample_axes(self, t: int) -> None:
        dp = self.machine.servo.dpram
        for n, axis in enumerate(B.AXIS_NAMES):
            base = self._dp + n * self._ax["AX_SIZE"]
            a = base + self._ax["AX_ACTUAL"]
            s = base + self._ax["AX_SETPT"]
            self._set(t, f"{axis}.position", int.from_bytes(dp[a:a + 4], "little", signed=True))
            self._set(t, f"{axis}.setpoint", int.from_bytes(dp[s:s + 2], "little", signed=True))

    def record(self, rec: dict) -> None:
        t = rec["t_ns"]
        if self.w is None:
            self._open(0)
        self._catch_up(t)
        k = rec["kind"]
        if k == "mem" and rec["cpu"] == "i8085" and rec["dir"] == "w" and rec["dev"].startswith("servo I/O "):
            axis = SIO.AXES.index(rec["dev"][len("servo I/O "):])
            reg = rec["reg"]
            if reg == SIO.SLOT_REGS[SIO.DAC_LO]:
                self._dac_low[axis] = rec["value"]
            elif reg == SIO.SLOT_REGS[SIO.DAC_HI] and axis < len(B.AXIS_NAMES):
                code = SIO.dac_code(self._dac_low[axis], rec["value"])
                self._set(t, f"{B.AXIS_NAMES[axis]}.dac", SIO.code_volts(code))
            elif reg == SIO.SLOT_REGS[SIO.AMP]:
                if SIO.AXES[axis] == "GRIP":
                    self._set(t, "gripper", rec["value"] & 1)
                elif SIO.AXES[axis] == "Z":
                    self._set(t, "brake", 0 if rec["value"] & 2 else 1)
        elif k == "io":
            key = (rec["dev"], rec["reg"])
            if key in _UART_PORTS:
                var = _UART_PORTS[key]
                if self.last.get(var) == rec["value"]:
                    self._set(t, var, "z")                   # a repeated byte: a gap of 1 ns before it
                    self._defer(t + 1, var, rec["value"])
                else:
                    self._set(t, var, rec["value"])
                usart = getattr(self.machine.main, var[0])
                try:
                    width = usart.char_ticks() * 1_000_000_000 // MASTER_HZ
                except RuntimeError:
                    width = PULSE_NS
                self._defer(t + max(width, 1), var, "z")
            elif rec["dev"] == "8255A ppi" and rec["reg"].startswith("port "):
                port = rec["reg"][-1]
                if (port == "A" and rec["dir"] == "r") or (port == "B" and rec["dir"] == "w") or port == "C":
                    self._set(t, f"ppi.{port}", rec["value"])
        elif k == "irq":
            line = rec["line"]
            key = line
            if key not in self.vars:
                return
            if rec["level"]:
                self._raised[key] = t
                self._set(t, key, 1)
            elif self._raised.get(key) == t:
                self._defer(t + PULSE_NS, key, 0)       # a pulse: drawn 1 us wide
            else:
                self._set(t, key, 0)
        elif k in ("ack", "ret"):
            key = ("span", rec["cpu"], rec["line"])
            if key in self.vars:
                self._set(t, key, 1 if k == "ack" else 0)
            if k == "ack" and rec["cpu"] == "i8085" and rec["line"] == "RST7.5" and self.machine.servo is not None:
                self._sample_axes(t)
        self._t = t

    def close(self) -> None:
        if self.w is None:
            self._open(0)
        self._catch_up(1 << 62)
        # (the waveforms run to where the run stopped, not to its last record)
        self.w.close(max(self._t, self.machine.clock.now * 1_000_000_000 // MASTER_HZ))
        self._f.close()


# --- reading one back ---------------------------------------------------------
def read_vcd(path: str) -> dict:
    """{'scope.name': [(t_ns, value), ...]} from a VCD file: values as int
    (integer variables signed), float, or the string 'z' / 'x'."""
    ids = {}
    signed = {}
    scope = []
    out = {}
    t = 0
    with open(path) as f:
        text = f.read()
    head, _, body = text.partition("$enddefinitions")
    toks = head.split()
    i = 0
    while i < len(toks):
        tok = toks[i]
        if tok == "$scope":
            scope.append(toks[i + 2])
            i += 3
        elif tok == "$upscope":
            scope.pop()
            i += 1
        elif tok == "$var":
            kind, size, ident, name = toks[i + 1:i + 5]
            if kind == "integer":
                signed[ident] = int(size)
            full = ".".join(scope + [name])
            ids.setdefault(ident, []).append(full)
            out[full] = []
            i += 5
        else:
            i += 1

    def put(ident, value):
        for name in ids.get(ident, ()):
            out[name].append((t, value))

    for line in body.split("\n")[1:]:
        line = line.strip()
        if not line or line.startswith("$"):
            continue
        c = line[0]
        if c == "#":
            t = int(line[1:])
        elif c in "01xzXZ" and len(line) > 1 and " " not in line:
            put(line[1:], int(c) if c in "01" else c.lower())
        elif c in "bB":
            bits, ident = line[1:].split()
            if set(bits) <= {"0", "1"}:
                v = int(bits, 2)
                size = signed.get(ident)
                if size and len(bits) == size and bits[0] == "1":
                    v -= 1 << size
                put(ident, v)
            else:
                put(ident, bits.lower())
        elif c in "rR":
            v, ident = line[1:].split()
            put(ident, float(v))
    return out
