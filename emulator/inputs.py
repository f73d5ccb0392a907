"""Every input from outside the boards, in one place, so that a run can be
recorded and replayed.

The console's bytes, the pendant's bytes, the external inputs, the E-stop
chain and upstream's block deliveries all reach the machine through
`machine.inputs` -- from a script, the interactive terminal, the pendant
model or a test.  `record(path)` writes each with the emulated time it was
applied (JSON lines after a header that names the ROM images and holds the
CMOS store as it was at power-on); `Replay` applies a recording's inputs
at their times again, in the same place of the run loop, so the run is
the same cycle for cycle: the same transcript and the same I/O trace.
What the work cell's sensor sees is not an input: the physics makes it
again.
"""
from __future__ import annotations

import base64
import hashlib
import json

FORMAT = "scara86-record-1"


class ReplayError(ValueError):
    pass


def image_hash(data) -> str:
    return hashlib.sha256(bytes(data)).hexdigest()[:16]


class Inputs:
    def __init__(self, machine):
        self.machine = machine
        self._out = None
        self._before = []         # faults given at power-on, before a recording began (it starts with them)

    # --- recording ----------------------------------------------------------
    def record(self, path: str, step: int | None = None) -> None:
        """Write every input from now on into `path`.  `step`: the run loop
        advances the machine in steps of this many ticks (the interactive
        console), else in one run (a script)."""
        m = self.machine
        self._out = open(path, "w")
        header = {"format": FORMAT, "rom": image_hash(m.main.image()),
                  "servo_rom": image_hash(m.servo.rom) if m.servo is not None else None,
                  "arm": m.bridge is not None, "step": step,
                  "nvram": base64.b64encode(bytes(m.main.nvram.data)).decode("ascii")}
        self._out.write(json.dumps(header) + "\n")
        for spec in self._before:
            self._out.write(json.dumps({"t": 0, "kind": "fault", "spec": spec}) + "\n")

    def _log(self, kind: str, **what) -> None:
        if self._out is not None:
            self._out.write(json.dumps({"t": self.machine.clock.now, "kind": kind, **what}) + "\n")

    def end(self) -> None:
        """The run is over: its last time, and the file closed."""
        if self._out is not None:
            self._log("end")
            self._out.close()
            self._out = None

    # --- the inputs -----------------------------------------------------------
    def console(self, data: bytes) -> None:
        self._log("console", data=bytes(data).hex())
        self.machine.main.console.receive(data)

    def pendant(self, data: bytes) -> None:
        self._log("pendant", data=bytes(data).hex())
        self.machine.main.pendant.receive(data)

    def input(self, n: int, on: bool) -> None:
        """External input n (1..8): the 8255's port A."""
        self._log("input", n=n, on=bool(on))
        self.machine.main.ppi.set_input_bit("A", n - 1, on)

    def estop(self, closed: bool) -> None:
        self._log("estop", closed=bool(closed))
        self.machine.main.estop.set_closed(closed)

    def fault(self, text: str, where: str = "--fault"):
        """A part broken on purpose (emulator/inject.py's words)."""
        from .inject import parse
        fault = parse(text, where)
        self.machine.inject.check(fault, where)
        self._log("fault", spec=fault.text)
        if self._out is None and self.machine.clock.now == 0:
            self._before.append(fault.text)
        return self.machine.inject.inject(fault, where)

    def part(self) -> None:
        """Upstream drops the next block into the infeed nest."""
        from scara86.emulator.clock import MASTER_HZ
        self.machine.cell.deliver(self.machine.clock.now / MASTER_HZ)   # (kept only if it was delivered)
        self._log("part")


class Replay:
    """A recording, to run again on a machine built from the same images."""

    def __init__(self, path: str):
        try:
            with open(path) as f:
                rows = [json.loads(line) for line in f if line.strip()]
        except (OSError, ValueError) as e:
            raise ReplayError(f"{path}: not a scara86 recording ({e})") from None
        if not rows or rows[0].get("format") != FORMAT:
            raise ReplayError(f"{path}: not a scara86 recording (no '{FORMAT}' header)")
        self.path = path
        self.header = rows[0]
        self.events = rows[1:]
        if not self.events or self.events[-1].get("kind") != "end":
            raise ReplayError(f"{path}: the recording has no end (the run that made it did not finish?)")
        self.end = self.events.pop()["t"]
        self.nvram = base64.b64decode(self.header["nvram"])
        self._next = 0

    def check(self, machine) -> None:
        """The machine must be the one the recording was made on."""
        h = self.header
        if image_hash(machine.main.image()) != h["rom"]:
            raise ReplayError(f"{self.path}: recorded with another main ROM (give the same --rom)")
        servo = image_hash(machine.servo.rom) if machine.servo is not None else None
        if servo != h["servo_rom"]:
            raise ReplayError(f"{self.path}: recorded with another servo ROM (or without one)")
        if (machine.bridge is not None) != h["arm"]:
            raise ReplayError(f"{self.path}: recorded {'with' if h['arm'] else 'without'} the arm")

    def apply_due(self, machine) -> None:
        """Apply every recorded input due by now, as the recording's run loop did."""
        inputs = machine.inputs
        while self._next < len(self.events) and self.events[self._next]["t"] <= machine.clock.now:
            e = self.events[self._next]
            self._next += 1
            kind = e["kind"]
            if kind == "console":
                inputs.console(bytes.fromhex(e["data"]))
            elif kind == "pendant":
                inputs.pendant(bytes.fromhex(e["data"]))
            elif kind == "input":
                inputs.input(e["n"], e["on"])
            elif kind == "estop":
                inputs.estop(e["closed"])
            elif kind == "part":
                inputs.part()
            elif kind == "fault":
                inputs.fault(e["spec"], f"{self.path}: fault")
            else:
                raise ReplayError(f"{self.path}: an input of an unknown kind {kind!r}")

    def run(self, machine, stop=None) -> None:
        """The whole recorded run, from power-on to its end."""
        step = self.header.get("step")
        for e in self.events:                     # (each input's time a horizon, as it was)
            machine.clock.schedule(e["t"], machine.clock.mark)
        if step:
            while machine.clock.now < self.end:
                self.apply_due(machine)
                machine.run(min(machine.clock.now + step, self.end))
        else:
            def after_quantum():
                self.apply_due(machine)
                return stop() if stop is not None else False
            self.apply_due(machine)
            machine.run(self.end, after_quantum)
