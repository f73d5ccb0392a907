"""Scripts that drive the world as well as the console.

A `--script` file is console lines, typed one at a time when the firmware
next waits for input, and directives, carried out in emulated time:

    @input N on|off [at T]   external input N (1..8, the 8255's port A) on
                             or off: now, or at T emulated seconds after power-on
    @estop on|off [at T]     the E-stop chain opened (on: a button pressed)
                             or closed again
    @pendant KEY [hold S]    press a key of the teach pendant (docs/pendant.md):
                             1 2 3 4 + - SPEED MODE RECORD DELETE EXIT; a jog
                             key (+, -) held for S emulated seconds, the script
                             going on when it is let go
    @part [at T]             upstream drops a block into the work cell's infeed
                             nest (its part sensor: input 8), now or at T
    @fault KIND TARGET [VALUE ...] [at T] [for S]
                             break a part on purpose (emulator/inject.py):
                             now or at T, for S emulated seconds or to the end
    @wait S                  go on with the script S emulated seconds later
    @expect TEXT             go on once the console has shown TEXT (since the
                             last @expect); if it has not by the end of the
                             run (--seconds), the run fails

A directive takes effect as soon as the script reaches it, without waiting
for a prompt: `RUN PICK` then `@input 1 on at 5` turns the input on while
the program runs.  Lines starting `@#` are comments; every other line is
typed as it is, a blank one as a bare RETURN (what step mode waits for;
a program line may start with anything but @).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .clock import MASTER_HZ
from .pendant import PendantError, key_label
from .inject import FaultError, parse as parse_fault
from . import board as B


class ScriptError(ValueError):
    pass


def script_lines(text: str) -> list:
    """A script file's lines: split at LF (CR LF too) only -- not at the
    other bytes str.splitlines() takes for line ends (0Bh, 0Ch, 1Ch-1Eh,
    85h), which are characters a script may type."""
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return [line[:-1] if line.endswith("\r") else line for line in lines]


@dataclass
class Step:
    SNAPSHOT_VALUE = True     # (a pending timed step is in a snapshot's events)
    line: int                 # 1-based, in the script
    kind: str                 # "type", "input", "estop", "pendant", "part", "fault", "wait", "expect"
    text: str = ""            # what to type / expect
    number: int = 0           # the input
    on: bool = False
    at: float | None = None   # emulated seconds, for a timed input / E-stop
    seconds: float = 0.0      # for @wait, and a pendant key's hold
    key: str = ""             # the pendant's key


# The longest emulated time a run can name (about three years): master
# ticks past it would leave the clock's 64-bit range.
MAX_SECONDS = 1e8


def _seconds(word: str, where: str) -> float:
    try:
        v = float(word)
    except ValueError:
        raise ScriptError(f"{where}: '{word}' is not a number of seconds") from None
    if not math.isfinite(v) or not 0 <= v <= MAX_SECONDS:
        raise ScriptError(f"{where}: '{word}': give a finite number of seconds, 0 or more (at most {MAX_SECONDS:g})")
    return v


def parse(lines, name: str = "script") -> list:
    """The steps of a script; a malformed directive is an error naming its line."""
    steps = []
    for n, raw in enumerate(lines, 1):
        where = f"{name}:{n}"
        if not raw.startswith("@"):
            steps.append(Step(n, "type", text=raw))
            continue
        words = raw[1:].split()
        if not words or words[0].startswith("#"):
            continue
        d, args = words[0].lower(), words[1:]
        if d in ("input", "estop"):
            k = 0
            number = 0
            if d == "input":
                if not args or not args[0].isdigit() or not 1 <= int(args[0]) <= 8:
                    raise ScriptError(f"{where}: @input N on|off [at T]: N is an external input, 1..8")
                number, k = int(args[0]), 1
            if len(args) <= k or args[k].lower() not in ("on", "off"):
                raise ScriptError(f"{where}: @{d} {'N ' if d == 'input' else ''}on|off [at T]: expected on or off")
            on = args[k].lower() == "on"
            rest = args[k + 1:]
            at = None
            if rest:
                if len(rest) != 2 or rest[0].lower() != "at":
                    raise ScriptError(f"{where}: @{d}: after on|off only 'at T' (emulated seconds) may follow")
                at = _seconds(rest[1], where)
            steps.append(Step(n, d, number=number, on=on, at=at))
        elif d == "pendant":
            if not args:
                raise ScriptError(f"{where}: @pendant KEY [hold S]: which key "
                                  f"({' '.join(k.label for k in B.PENDANT_KEYS)})")
            try:
                key = key_label(args[0])
            except PendantError as e:
                raise ScriptError(f"{where}: @pendant: {e}") from None
            hold = 0.0
            if len(args) > 1:
                if len(args) != 3 or args[1].lower() != "hold":
                    raise ScriptError(f"{where}: @pendant KEY [hold S]: after the key only 'hold S' may follow")
                if key not in B.PENDANT_JOG_KEYS:
                    raise ScriptError(f"{where}: @pendant {key} hold: only the jog keys "
                                      f"({' '.join(B.PENDANT_JOG_KEYS)}) are held")
                hold = _seconds(args[2], where)
            steps.append(Step(n, "pendant", key=key, seconds=hold))
        elif d == "part":
            at = None
            if args:
                if len(args) != 2 or args[0].lower() != "at":
                    raise ScriptError(f"{where}: @part [at T]: only 'at T' (emulated seconds) may follow")
                at = _seconds(args[1], where)
            steps.append(Step(n, "part", at=at))
        elif d == "fault":
            text = " ".join(args)
            try:
                parse_fault(text, f"{where}: @fault")
            except FaultError as e:
                raise ScriptError(str(e)) from None
            steps.append(Step(n, "fault", text=text))
        elif d == "wait":
            if len(args) != 1:
                raise ScriptError(f"{where}: @wait S: one number of emulated seconds")
            steps.append(Step(n, "wait", seconds=_seconds(args[0], where)))
        elif d == "expect":
            text = raw[1:].split(None, 1)[1] if len(words) > 1 else ""
            if not text.strip():
                raise ScriptError(f"{where}: @expect TEXT: the text the console must show")
            steps.append(Step(n, "expect", text=text.strip()))
        else:
            raise ScriptError(f"{where}: unknown directive @{words[0]} "
                              "(known: @input, @estop, @pendant, @part, @fault, @wait, @expect)")
    return steps


class ScriptRunner:
    """Carries a script's steps out on a machine through its console session."""

    SNAPSHOT_EVENTS = ("_timed", "_deadline")

    def __init__(self, session, steps, name: str = "script"):
        self.session = session
        self.name = name
        self.error = None             # a step that could not be carried out (the run stops)
        self.machine = session.machine
        self.steps = list(steps)
        self.pending_events = 0
        self.failed = None            # the @expect that was not met, when the run ended
        self._wait_until = None
        self._expect_from = len(session.transcript)   # (what the console showed before the script does not count)

    def _world(self, step) -> None:
        inputs = self.machine.inputs
        if step.kind == "input":
            inputs.input(step.number, step.on)
        elif step.kind == "part":
            from scara86.sim.cell import CellError
            try:
                inputs.part()
            except CellError as e:
                self.error = f"{self.name}:{step.line}: @part: {e}"
        else:
            inputs.estop(not step.on)

    def _timed(self, step) -> None:
        self.pending_events -= 1
        self._world(step)

    def _deadline(self) -> None:
        """A wait's end as a clock event: the quantum ends there, and the next
        poll goes on at that time (however long the machine's quanta)."""

    def poll(self) -> bool:
        """Advance the script as far as it can go now; True when it is done
        (every step taken, no timed one pending) and the machine idles."""
        s, clock = self.session, self.machine.clock
        while self.steps:
            step = self.steps[0]
            if step.kind == "type":
                if not s.waiting_for_input():
                    return False
                s.board.nvram.checkpoint()       # (at the prompt the store is whole: kept now)
                s.type(step.text.encode("latin-1") + b"\r")
                self.steps.pop(0)
                return False                 # the next waits for this one to be taken
            if step.kind == "part" and self.machine.cell is None:
                self.error = f"{self.name}:{step.line}: @part: no work cell (the arm is not simulated)"
                return True
            if step.kind == "pendant":
                if self._wait_until is None:
                    pendant = self.machine.pendant
                    if step.seconds:
                        pendant.hold(step.key, step.seconds)
                        self._wait_until = clock.now + round(step.seconds * MASTER_HZ)
                        clock.schedule(self._wait_until, self._deadline)
                    else:
                        pendant.tap(step.key)
                if self._wait_until is not None:
                    if clock.now < self._wait_until:
                        return False
                    self._wait_until = None
                self.steps.pop(0)
                continue
            if step.kind == "fault":
                try:
                    self.machine.inputs.fault(step.text, f"{self.name}:{step.line}: @fault")
                except FaultError as e:
                    self.error = str(e)
                    return True
                self.steps.pop(0)
                continue
            if step.kind in ("input", "estop", "part"):
                if step.at is None or step.at * MASTER_HZ <= clock.now:
                    self._world(step)
                else:
                    self.pending_events += 1
                    clock.schedule(round(step.at * MASTER_HZ), self._timed, step)
            elif step.kind == "wait":
                if self._wait_until is None:
                    self._wait_until = clock.now + round(step.seconds * MASTER_HZ)
                    clock.schedule(self._wait_until, self._deadline)
                if clock.now < self._wait_until:
                    return False
                self._wait_until = None
            elif step.kind == "expect":
                k = s.transcript.find(step.text, self._expect_from)
                if k < 0:
                    self.failed = step
                    return False
                self._expect_from = k + len(step.text)
                self.failed = None
            self.steps.pop(0)
        if self.pending_events or not s.waiting_for_input():
            return False
        s.board.nvram.checkpoint()
        return True
