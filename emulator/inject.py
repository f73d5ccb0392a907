"""Faults made on purpose, in emulated time: any part of the controller
broken at an exact moment, again and again.

    KIND TARGET [VALUE ...] [at T] [for S]

in a script (`@fault ...`), on the command line (`--fault "..."`) or as a
sweep's axis.  T: emulated seconds after power-on (a script's default: when
the script reaches the line; the command line's: power-on); S: how long the
part stays broken (default: to the end of the run).  A fault acts where the
part is -- the physics' encoder, converter, amplifier, brake and switches
(sim/stepper.py's fault table), the 8085's HOLD pin, a memory cell, the
CMOS battery's comparator, the console's receive line -- never on either
firmware's state: the firmware finds it as it would on the real board.
A fault is an input like a key press (emulator/inputs.py records it); what
it changed is part of the machine, so a snapshot carries it.
"""
from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

from . import board as B
from .timebase import MASTER_HZ
from .native import DAC_ZERO, VOLTS_PER_LSB


class FaultError(ValueError):
    pass


@dataclass(frozen=True)
class Param:
    name: str
    default: object = None            # None: must be given
    choices: tuple = ()               # the words it may be (else a number)
    low: float = -math.inf
    high: float = math.inf
    integer: bool = False


@dataclass(frozen=True)
class Kind:
    name: str
    target: str            # "axis", "brake" (an axis with a brake), "address", "8085", "cmos", "line"
    part: str              # where it acts
    doc: str
    params: tuple = ()
    once: bool = False     # an event, not a state: no `for`


_AXIS_WORDS = "J1, J2, Z, J4"
_COUNTS = dict(low=-32768, high=32767, integer=True)

# The kinds, declared once: the parser, the help text and the sweep's axis
# all read this table.
KINDS = {k.name: k for k in (
    Kind("encoder-dead", "axis", "the encoder", "no counts: the counter holds, and misses what the joint moves"),
    Kind("encoder-stuck", "axis", "the encoder", "the counter's output reads COUNT whatever the joint does",
         (Param("COUNT", 0, low=0, high=0xFFFF, integer=True),)),
    Kind("encoder-noise", "axis", "the encoder", "each reading off by a random -N..+N counts",
         (Param("N", 50, low=1, high=32767, integer=True),)),
    Kind("encoder-jump", "axis", "the encoder", "the count jumps by N and counts on from there",
         (Param("N", 1000, **_COUNTS),), once=True),
    Kind("dac-stuck", "axis", "the converter", "the converter's output stuck at VOLTS",
         (Param("VOLTS", 0.0, low=-10.0, high=10.0),)),
    Kind("amp-fault", "axis", "the amplifier", "the amplifier trips: no output, its fault line made"),
    Kind("brake-stuck", "brake", "the brake", "the Z brake does not release"),
    Kind("switch-stuck", "axis", "the switches", "a switch stuck made (on) or open (off)",
         (Param("SWITCH", choices=("home", "lower", "upper")), Param("STATE", choices=("on", "off")))),
    Kind("overload", "axis", "the joint", "extra drag in the joint: TIMES its own viscous friction",
         (Param("TIMES", 30.0, low=0.0, high=1e6),)),
    Kind("servo-hung", "8085", "the servo CPU", "the 8085's HOLD pin stuck high: it executes nothing"),
    Kind("bitflip", "address", "the memory", "bit BIT of the byte at ADDRESS (hex, the 8086's map) flipped",
         (Param("BIT", 0, low=0, high=7, integer=True),), once=True),
    Kind("battery-low", "cmos", "the CMOS battery", "the battery's comparator says low (the store still keeps)"),
    Kind("battery-dead", "cmos", "the CMOS battery", "the store is lost at power-off (and the comparator says low)"),
    Kind("console-noise", "line", "the serial line", "noise bursts on the line's receive wire: framing errors",
         (Param("PER_SECOND", 20.0, low=0.1, high=1000.0),)),
)}
LINES = ("console", "pendant")


def kinds_help() -> str:
    """The kinds, one line each, for --help and the docs."""
    out = []
    for k in KINDS.values():
        target = {"axis": "AXIS", "brake": "Z", "address": "ADDRESS", "8085": "8085", "cmos": "CMOS",
                  "line": "console|pendant"}[k.target]
        args = " ".join(("|".join(p.choices) if p.choices else p.name) if p.default is None
                        else f"[{p.name}={p.default}]" for p in k.params)
        out.append(f"  {k.name} {target} {args}".rstrip() + f"  -- {k.doc}")
    return "\n".join(out)


@dataclass
class Fault:
    SNAPSHOT_VALUE = True
    kind: str
    target: str               # canonical: the axis' name, the address in hex, 8085, CMOS, console|pendant
    args: tuple = ()          # the values, in KINDS' order
    at: float | None = None   # emulated seconds after power-on (None: now)
    seconds: float | None = None
    n: int = 0                # its number in the run (the injector's)

    @property
    def text(self) -> str:
        words = [self.kind, self.target, *(str(a) for a in self.args)]
        if self.at is not None:
            words += ["at", f"{self.at:g}"]
        if self.seconds is not None:
            words += ["for", f"{self.seconds:g}"]
        return " ".join(words)

    @property
    def axis(self) -> int:
        return B.AXIS_NAMES.index(self.target)


def _number(word: str, p: Param, where: str):
    if p.choices:
        if word.lower() not in p.choices:
            raise FaultError(f"{where}: {p.name} is one of {', '.join(p.choices)}, not '{word}'")
        return word.lower()
    try:
        v = int(word, 0) if p.integer else float(word)
    except ValueError:
        raise FaultError(f"{where}: {p.name} '{word}' is not {'a whole number' if p.integer else 'a number'}") from None
    if not (math.isfinite(v) and p.low <= v <= p.high):
        raise FaultError(f"{where}: {p.name} {word} is out of range ({p.low:g}..{p.high:g})")
    return v


def _seconds(word: str, what: str, where: str) -> float:
    try:
        v = float(word)
    except ValueError:
        raise FaultError(f"{where}: '{word}' after '{what}' is not a number of seconds") from None
    if not (math.isfinite(v) and 0 <= v <= 1e8):
        raise FaultError(f"{where}: '{what} {word}': give a finite number of seconds, 0 or more")
    return v


def _target(kind: Kind, word: str, where: str) -> str:
    w = word.upper()
    if kind.target in ("axis", "brake"):
        if w not in B.AXIS_NAMES:
            raise FaultError(f"{where}: {kind.name}: '{word}' is not an axis ({_AXIS_WORDS})")
        if kind.target == "brake" and w != "Z":
            raise FaultError(f"{where}: {kind.name}: only Z has a brake, not {w}")
        return w
    if kind.target == "address":
        try:
            a = int(word, 16)
        except ValueError:
            raise FaultError(f"{where}: bitflip: '{word}' is not an address in hex (e.g. 0F123)") from None
        region = next((r for r in B.MAIN_MEMORY if r.base <= a < r.end), None)
        if region is None:
            names = ", ".join(f"{r.name} {r.base:05X}-{r.end - 1:05X}" for r in B.MAIN_MEMORY)
            raise FaultError(f"{where}: bitflip: {a:05X}h is no memory of the main board ({names})")
        return f"{a:05X}"
    if kind.target == "line":
        if word.lower() not in LINES:
            raise FaultError(f"{where}: {kind.name}: '{word}' is not a serial line ({', '.join(LINES)})")
        return word.lower()
    want = {"8085": "8085", "cmos": "CMOS"}[kind.target]
    if w != want:
        raise FaultError(f"{where}: {kind.name}: the target is {want}, not '{word}'")
    return want


def parse(text: str, where: str = "--fault") -> Fault:
    """A fault from its words; a mistake is an error naming `where`."""
    words = text.split()
    if not words:
        raise FaultError(f"{where}: KIND TARGET [VALUE ...] [at T] [for S]: which fault "
                         f"({', '.join(KINDS)})")
    kind = KINDS.get(words[0].lower())
    if kind is None:
        raise FaultError(f"{where}: unknown fault '{words[0]}' (known: {', '.join(KINDS)})")
    if len(words) < 2:
        raise FaultError(f"{where}: {kind.name}: which part (its target)\n{kinds_help()}")
    target = _target(kind, words[1], where)
    rest = words[2:]
    at = seconds = None
    values = []
    while rest:
        w = rest.pop(0)
        if w.lower() in ("at", "for"):
            if not rest:
                raise FaultError(f"{where}: '{w}' wants a number of seconds after it")
            v = _seconds(rest.pop(0), w.lower(), where)
            if w.lower() == "at":
                if at is not None:
                    raise FaultError(f"{where}: 'at' given twice")
                at = v
            else:
                if kind.once:
                    raise FaultError(f"{where}: {kind.name} happens once: it takes no 'for'")
                if seconds is not None:
                    raise FaultError(f"{where}: 'for' given twice")
                if v == 0:
                    raise FaultError(f"{where}: 'for 0': a fault that lasts no time breaks nothing")
                seconds = v
        elif at is not None or seconds is not None:
            raise FaultError(f"{where}: '{w}': the values come before 'at' and 'for'")
        else:
            values.append(w)
    if len(values) > len(kind.params):
        raise FaultError(f"{where}: {kind.name} takes {len(kind.params) or 'no'} value(s) after its target, "
                         f"not '{' '.join(values)}'")
    args = []
    for i, p in enumerate(kind.params):
        if i < len(values):
            args.append(_number(values[i], p, where))
        elif p.default is None:
            raise FaultError(f"{where}: {kind.name} {target}: {p.name} is missing ({'|'.join(p.choices)})")
        else:
            args.append(p.default)
    return Fault(kind.name, target, tuple(args), at, seconds)


class Injector:
    """The machine's faults: each scheduled on the clock, begun and ended
    where its part is.  `history`: what happened when, for a report."""

    SNAPSHOT_EVENTS = ("_begin", "_end", "_burst")
    # (the EPROM's bytes are the image's, not a state file's: the flips in
    # them are saved by snapshot_extra and made again on loading)
    SNAPSHOT_SKIP = ("_rom_flips",)

    def __init__(self, machine):
        self.machine = machine
        self.standing = []        # the faults in effect now
        self.history = []         # {"t": master tick, "fault": text, "event": "begin" | "end"}
        self.count = 0
        self._rom_flips = []      # [address, bit] flipped in an EPROM, in order

    def snapshot_extra(self) -> list:
        return [list(f) for f in self._rom_flips]

    @staticmethod
    def snapshot_check(saved) -> None:
        roms = [r for r in B.MAIN_MEMORY if r.kind == "rom"]
        if not isinstance(saved, list) or not all(
                isinstance(f, list) and len(f) == 2 and all(type(v) is int for v in f)
                and any(r.base <= f[0] < r.end for r in roms) and 0 <= f[1] <= 7 for f in saved):
            raise ValueError("the EPROM bit flips are not [address in an EPROM, bit 0..7] pairs")

    def restore_extra(self, saved: list) -> None:
        for addr, bit in saved:
            self._flip(addr, bit)

    # --- scheduling ---------------------------------------------------------
    def check(self, fault: Fault, where: str = "--fault") -> None:
        """Can this machine take it?  (The arm's faults need the arm ...)"""
        m = self.machine
        target = KINDS[fault.kind].target
        if target in ("axis", "brake") and m.bridge is None:
            raise FaultError(f"{where}: {fault.kind}: the arm is not simulated, so it has no {fault.target} to break")
        if target == "8085" and m.servo is None:
            raise FaultError(f"{where}: servo-hung: there is no servo board (no servo ROM)")

    def inject(self, fault: Fault, where: str = "--fault") -> Fault:
        self.check(fault, where)
        clock = self.machine.clock
        self.count += 1
        fault.n = self.count
        begin = clock.now if fault.at is None else max(clock.now, round(fault.at * MASTER_HZ))
        if begin <= clock.now:
            self._begin(fault)
        else:
            clock.schedule(begin, self._begin, fault)
        if fault.seconds is not None:
            clock.schedule(begin + round(fault.seconds * MASTER_HZ), self._end, fault)
        return fault

    def _begin(self, fault: Fault) -> None:
        self._settle()
        self.standing.append(fault)
        self.history.append({"t": self.machine.clock.now, "fault": fault.text, "event": "begin"})
        getattr(self, "_" + fault.kind.replace("-", "_"))(fault, True)

    def _end(self, fault: Fault) -> None:
        if fault not in self.standing:
            return
        self._settle()
        self.standing.remove(fault)
        self.history.append({"t": self.machine.clock.now, "fault": fault.text, "event": "end"})
        getattr(self, "_" + fault.kind.replace("-", "_"))(fault, False)

    def _settle(self) -> None:
        """The arm brought up to now, so that the steps before the fault run
        without it (an event's time has it already; a script's line may not)."""
        if self.machine.bridge is not None:
            self.machine.bridge.catch_up(self.machine.clock.now)

    # --- the physics' parts (sim/stepper.py's fault table) ------------------
    def _row(self, fault):
        return self.machine.bridge.broken[fault.axis]

    def _encoder_dead(self, fault, on):
        from scara86.sim import stepper as S
        self._row(fault)[S.F_ENC] = S.ENC_DEAD if on else S.ENC_OK

    def _encoder_stuck(self, fault, on):
        from scara86.sim import stepper as S
        row = self._row(fault)
        row[S.F_ENC], row[S.F_ARG] = (S.ENC_STUCK, fault.args[0]) if on else (S.ENC_OK, 0)

    def _encoder_noise(self, fault, on):
        from scara86.sim import stepper as S
        row = self._row(fault)
        row[S.F_ENC], row[S.F_ARG] = (S.ENC_NOISY, fault.args[0]) if on else (S.ENC_OK, 0)
        row[S.F_RNG] = zlib.crc32(f"{fault.n} {fault.text}".encode()) & 0x7FFFFFFF

    def _encoder_jump(self, fault, on):
        from scara86.sim import stepper as S
        self._row(fault)[S.F_OFFS] += fault.args[0]

    def _dac_stuck(self, fault, on):
        from scara86.sim import stepper as S
        row = self._row(fault)
        code = min(0xFFF, max(0, DAC_ZERO + round(fault.args[0] / VOLTS_PER_LSB)))
        row[S.F_DAC], row[S.F_DAC_CODE] = (1, code) if on else (0, 0)

    def _amp_fault(self, fault, on):
        from scara86.sim import stepper as S
        self._row(fault)[S.F_AMP] = 1 if on else 0

    def _brake_stuck(self, fault, on):
        from scara86.sim import stepper as S
        self._row(fault)[S.F_BRAKE] = 1 if on else 0

    def _switch_stuck(self, fault, on):
        from scara86.sim import stepper as S
        row = self._row(fault)
        bit = {"home": B.SW_HOME, "lower": B.SW_LOWER, "upper": B.SW_UPPER}[fault.args[0]]
        col = S.F_SW_ON if fault.args[1] == "on" else S.F_SW_OFF
        row[col] = row[col] | bit if on else row[col] & ~bit

    def _overload(self, fault, on):
        from scara86.sim import stepper as S
        bridge = self.machine.bridge
        drag = fault.args[0] * bridge.drives[fault.axis].viscous
        self._row(fault)[S.F_DRAG] = round(drag / S.DRAG_UNIT) if on else 0
        if not on:
            bridge.drag_ended(fault.axis)

    # --- the boards' parts ----------------------------------------------------
    def _servo_hung(self, fault, on):
        self.machine.servo.cpu.hold = on

    def _bitflip(self, fault, on):
        self._flip(int(fault.target, 16), fault.args[0])

    def _flip(self, addr: int, bit: int) -> None:
        main = self.machine.main
        main.cpu.patch(addr, bytes([main.read_linear(addr, 1)[0] ^ (1 << bit)]))
        region = next(r for r in B.MAIN_MEMORY if r.base <= addr < r.end)
        if region.kind == "rom":
            self._rom_flips.append([addr, bit])
        elif region.name == "ram":
            main.parity.corrupt(addr)          # (its parity bit was not flipped with it)

    def _battery_low(self, fault, on):
        self.machine.main.nvram.set_battery("low" if on else "good")

    def _battery_dead(self, fault, on):
        self.machine.main.nvram.set_battery("dead" if on else "good")

    def _console_noise(self, fault, on):
        if on:
            self._burst(fault, zlib.crc32(fault.text.encode()) & 0x7FFFFFFF)

    def _burst(self, fault, x: int) -> None:
        """One burst of noise on the line, and the next one's time."""
        if fault not in self.standing:
            return
        x = (x * 1103515245 + 12345) & 0x7FFFFFFF          # ANSI C's example rand() (X3.159-1989, 4.10.2.2)
        usart = getattr(self.machine.main, fault.target)
        usart.line_noise(x >> 16 | 1)
        self.machine.clock.schedule_in(round(MASTER_HZ / fault.args[0]), self._burst, fault, x)
