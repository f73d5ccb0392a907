"""Grammar-based fuzzing of the console: lines made from the language's
own examples (docs/icode.md) and the monitor's commands, mutated (tokens
swapped, numbers stretched, characters dropped or doubled, control bytes,
over-long lines), typed at the editor and at the monitor one at a time.

For every line: the firmware answers within a watchdog (the next prompt),
no emulator fault, and a line it refuses says why ("? ...").  At the end
of each program the store holds exactly the lines it took, and for the
monitor, the store equals a replay of only the lines it took.
"""
from __future__ import annotations

import random
import re

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM, ROOT
from scara86.tools import icode

DOC = (ROOT / "docs" / "icode.md").read_text()
PROGRAM_LINES = [src for src, _ in re.findall(r"^\| `([^`]+)` \| `([0-9A-F ]+)` \|$", DOC, re.M)]
MONITOR_LINES = ["LSET P = 500, 300, 50, 0", "LSET Q = -200.5, 400, 10, -90", "LDIR", "SPEED 50", "SPEED",
                 "LLIMIT 1, -100", "ULIMIT 3, 150", "LLIMIT", "LDELETE P", "FDIR", "FDEL AB", "HELP",
                 "HERE R", "ULIMIT 2, 90.5"]
WORDS = ["MOVE", "TO", "STEP", "BY", "IF", "THEN", "GOTO", "FOR", "NEXT", "SET", "SETI", "SIGNAL", "P", "Q",
         "I", "J", "X", "=", ",", "+", "-", "*", "/", "(", ")", "<", ">", "<=", "<>", "100", "99999", "-32768",
         "65535", "1.5", ".", "0", "ABCDEF", ""]
CONTROL = [b"\x00", b"\x01", b"\x07", b"\x08", b"\x09", b"\x0a", b"\x0b", b"\x0c", b"\x15", b"\x1b",
           b"\x7f", b"\x80", b"\xff"]
LINE_MAX = 72
WATCHDOG = 10 * MASTER_HZ            # emulated time the firmware has to answer one line


def mutate(rng: random.Random, line: str) -> bytes:
    tokens = re.findall(r"\d+\.?\d*|\w+|\S", line)
    for _ in range(rng.choice((0, 1, 1, 2, 3))):
        k = rng.randrange(len(tokens) + 1)
        r = rng.random()
        if r < 0.3 and tokens:
            tokens[min(k, len(tokens) - 1)] = rng.choice(WORDS)
        elif r < 0.5:
            tokens.insert(k, rng.choice(WORDS))
        elif r < 0.65 and tokens:
            del tokens[min(k, len(tokens) - 1)]
        elif r < 0.75 and tokens:
            t = tokens[min(k, len(tokens) - 1)]
            tokens[min(k, len(tokens) - 1)] = t * rng.randint(2, 12)
        else:
            tokens.insert(k, str(rng.randint(-10 ** 6, 10 ** 6)))
    text = " ".join(t for t in tokens if t).encode("latin-1")
    if rng.random() < 0.15:
        at = rng.randrange(len(text) + 1)
        text = text[:at] + rng.choice(CONTROL) + text[at:]
    if rng.random() < 0.03:
        text += b" " * rng.randint(60, 90) + b"00"
    return text


def effective(typed: bytes) -> str | None:
    """What the console's line discipline keeps of `typed` (conio.c):
    BS / DEL erase, Ctrl-U starts over, other control bytes and 80h-FFh
    are ignored; None when it runs over LINE_MAX (the line is refused)."""
    out, over = [], False
    for b in typed:
        if b in (0x08, 0x7F):
            if out:
                out.pop()
        elif b == 0x15:
            out, over = [], False
        elif 0x20 <= b < 0x7F:
            if len(out) < LINE_MAX:
                out.append(chr(b))
            else:
                over = True
    return None if over else "".join(out)


def is_editor_command(line: str) -> bool:
    s = line.strip().upper()
    return bool(s) and ((s[0] in "DLIQET" and (len(s) == 1 or s[1] in " \t")) or
                        (s[:2] == "TS" and (len(s) == 2 or s[2] in " \t")))


class Console:
    def __init__(self):
        self.m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)))
        self.s = ConsoleSession(self.m)
        assert self.s.run_script([], 10 * MASTER_HZ)

    def type(self, data: bytes) -> str:
        """Type one line; the console's answer up to the next prompt."""
        start = len(self.s.out)
        self.s.type(data + b"\r")
        self.m.run(self.m.clock.now + WATCHDOG, self.s.waiting_for_input)
        answer = self.s.out[start:].decode("latin-1")
        if not self.s.waiting_for_input():
            raise AssertionError(f"no answer within {WATCHDOG / MASTER_HZ} s to {data!r}: {answer[-200:]!r}")
        if self.m.faults:
            raise AssertionError(f"{data!r}: emulator faults {self.m.faults}")
        return answer

    def store(self) -> bytes:
        return icode.store_bytes(self.m.main)


def refused(answer: str) -> bool:
    return "\n? " in "\n" + answer.replace("\r", "")


def fuzz_editor(rng: random.Random, n_lines: int, per_program: int = 40) -> dict:
    c = Console()
    counts = {"typed": 0, "taken": 0, "refused": 0, "over_long": 0}
    prog = 0
    while counts["typed"] < n_lines:
        name = "F" + "ABCDEFGHIJKLMNOP"[prog % 16]
        prog += 1
        assert "EDIT " + name in c.type(f"EDIT {name}".encode())
        taken = []
        for _ in range(min(per_program, n_lines - counts["typed"])):
            while True:
                typed = mutate(rng, rng.choice(PROGRAM_LINES))
                line = effective(typed)
                if line is None or (line.strip() and not is_editor_command(line)):
                    break
            answer = c.type(typed)
            counts["typed"] += 1
            if line is None:
                assert "longer than 72 characters" in answer, (typed, answer)
                counts["over_long"] += 1
                counts["refused"] += 1
            elif refused(answer):
                counts["refused"] += 1
            else:
                taken.append(line.strip().upper())
                counts["taken"] += 1
        answer = c.type(b"E")
        if "is full" in answer or "saved" not in answer:
            c.type(b"Q")
            continue
        image = icode.programs(c.store())[name]
        stored = [src for _, src, _ in icode.lines(image)]
        assert stored == taken, (name, stored, taken)
        c.type(f"FDEL {name}".encode())          # (room for the next one)
    return counts


def fuzz_monitor(rng: random.Random, n_lines: int) -> dict:
    c = Console()
    counts = {"typed": 0, "taken": 0, "refused": 0}
    taken = []
    for _ in range(n_lines):
        while True:
            typed = mutate(rng, rng.choice(MONITOR_LINES))
            line = effective(typed)
            # (not the commands that change mode or ask: EDIT, RUN, INITIAL, TEACH)
            if line is None or not re.match(r"\s*(EDIT|RUN|INITIAL|TEACH)\b", line, re.I):
                break
        answer = c.type(typed)
        counts["typed"] += 1
        if line is None or refused(answer) or "unknown command" in answer:
            counts["refused"] += 1
        else:
            taken.append(line)
            counts["taken"] += 1
    replay = Console()
    for line in taken:
        replay.type(line.encode("latin-1"))
    heap = icode.store_layout()["ST_HEAP"]
    assert c.store()[:heap] == replay.store()[:heap], "the store differs from a replay of the lines taken"
    return counts
