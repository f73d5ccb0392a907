"""What the controller made of a fault made on purpose: the observer a
sweep's fault cell runs (tools/sweep_cell.py), and its one result.

Watched from outside, as a test rig would: every physics step after the
fault's begin, the servo board's DP_FAULT, the main board's trip relay (the
E-stop chain it opens itself), the amplifiers' enable bits and supply, the
tool's position; the console for what it said.  Then the fault log read
from the CMOS store (tools/elog.py).

    detected      the controller found it (a stop: DP_FAULT or the trip; a
                  warning: its message on the console)
    stops         it was a stop (a warning leaves the arm working: no
                  amplifiers off, nothing moved to measure)
    detect_ms     from the fault's begin to then
    amps_off_ms   from the fault's begin to every axis' amplifier off (or
                  the supply cut)
    moved_mm      how far the tool went from where it was at detection,
                  at most, in the next MOVED_WINDOW_S
    message       the console's line that told it
    logged        the fault log's entries made since the fault began
A dead battery is found at the next power-on: `next_power_on` boots the
store as the battery left it and says what the controller reported.
"""
from __future__ import annotations

import math

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.native import ROW_AMP

MOVED_WINDOW_S = 2.0


# What the console says of a finding: each fault's text, and the E-stop's.
TEXTS = [text for _, _, text, _ in B.DIAG_FAULTS] + ["E-stop"]


class FaultWatch:
    def __init__(self, machine):
        self.m = machine
        self.session = None
        self.begin = None           # master tick the fault began
        self.detected = None
        self.amps_off = None
        self.at_detect = None       # the tool (x, y, z mm) then
        self.stops = False          # the finding stopped the arm (else: a warning)
        self.moved = 0.0
        self.mark = 0               # the console output's length (bytes) when the fault began
        self.log_before = []        # the fault log's entries then
        self._steps = 0
        self._dp_fault = B.DPRAM_LAYOUT["DP_FAULT"]

    def attach(self, session) -> None:
        self.session = session
        self.m.bridge.observers.append(self.step)

    def _tool(self):
        t = self.m.bridge.arm.tool()
        return t["x"], t["y"], t["z"]

    def step(self, bridge) -> None:
        m = self.m
        now = m.clock.now
        if self.begin is None:
            begun = [h["t"] for h in m.inject.history if h["event"] == "begin"]
            if not begun:
                return
            self.begin = begun[0]
            self.mark = len(self.session.out)
            self.log_before = _log(m)
        if self.detected is None:
            self._steps += 1
            stop = m.servo.dpram[self._dp_fault] != 0 or m.main.estop.tripped or not m.main.estop.closed
            said = self._steps % 20 == 0 and self._message() is not None
            if stop or said:
                self.detected = now
                self.stops = bool(stop)
                self.at_detect = self._tool()
        if self.detected is not None and self.stops:      # (a warning leaves the arm working)
            regs = m.servo.io.regs
            if self.amps_off is None and (not m.servo.io.powered or
                                          all(not regs[ROW_AMP, i] & B.AMP_ON for i in range(B.NAXES))):
                self.amps_off = now
            if now - self.detected <= MOVED_WINDOW_S * MASTER_HZ:
                self.moved = max(self.moved, math.dist(self._tool(), self.at_detect))

    def _message(self) -> str | None:
        """The console's first line since the fault began that names a fault."""
        text = bytes(self.session.out[self.mark:]).decode("latin-1").replace("\r\n", "\n")   # (as transcript)
        best = None
        for t in TEXTS:
            k = text.find(t)
            if k >= 0 and (best is None or k < best):
                best = k
        if best is None:
            return None
        start = text.rfind("\n", 0, best) + 1
        end = text.find("\n", best)
        return text[start:end if end >= 0 else len(text)].strip()

    def result(self) -> dict:
        def ms(t):
            return None if t is None or self.begin is None else round((t - self.begin) * 1000 / MASTER_HZ, 1)
        begin_s = None if self.begin is None else self.begin / MASTER_HZ
        logged = []
        if begin_s is not None:
            # (the entries the log did not hold as the fault began: its times
            # count from the firmware's first tick, not from power-on)
            before = list(self.log_before)
            for e in _log(self.m):
                if e in before:
                    before.remove(e)
                elif not e.get("damaged"):
                    logged.append((e["part"] + ": " if e["part"] else "") + e["fault"])
        out = {"injected_s": None if begin_s is None else round(begin_s, 3),
               "detected": self.detected is not None, "detect_ms": ms(self.detected),
               "stops": self.stops,
               "amps_off_ms": ms(self.amps_off), "moved_mm": round(self.moved, 2) if self.stops else None,
               "message": self._message() if self.session is not None and self.begin is not None else None,
               "logged": logged}
        if self.m.main.nvram.battery == "dead":
            out["next_power_on"] = next_power_on(self.m)
            out["detected"] = out["next_power_on"]["lost_told"]
        return out


def _log(machine) -> list:
    """The fault log's entries as the CMOS store holds them now."""
    from scara86.tools.elog import entries
    log = entries(bytes(machine.main.nvram.data))
    return [] if log is None else log["entries"]


def next_power_on(machine, seconds: float = 4.0) -> dict:
    """The store as a dead battery leaves it, booted again: what the
    controller says of it (it asks whether to format: Y)."""
    from scara86.emulator.chips.nvram import lost_contents
    from scara86.emulator.console import ConsoleSession
    from scara86.emulator.machine import Machine
    m = Machine(machine.main.image(), symbols=machine.main.symbols, servo_rom=machine.servo.rom)
    m.main.nvram.data[:] = lost_contents(len(m.main.nvram.data))
    m.main.nvram.set_battery("low")                 # (still the dead battery: its comparator says so)
    s = ConsoleSession(m)
    s.run_script(["Y", "ELOG"], int(seconds * MASTER_HZ))
    text = s.transcript
    line = next((ln for ln in text.split("\n") if "CMOS store: lost" in ln), None)
    lost = next(text for code, name, text, _ in B.DIAG_FAULTS if name == "STORE_LOST")
    listed = text[text.rfind("ELOG"):]              # (the log as ELOG lists it, after the format)
    return {"lost_told": line is not None, "message": line, "logged": lost in listed, "console": text[-600:]}
