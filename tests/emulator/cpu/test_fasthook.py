"""The native paths -- the 8086's block hook (emulator/cpu/fasthook.py) and
the 8085's loop (emulator/cpu/i8085_native.py) -- against the Python ones,
the reference: the same firmware, the same inputs, the same run."""
import hashlib

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.cpu import fasthook
from scara86.emulator.script import script_lines
from tests.conftest import ROOT
from tests.emulator.test_probe import machine


def run(reference: bool, seconds: float):
    with fasthook.path(reference):
        m = machine()
    assert (m.main.cpu._native is None) == reference
    assert m.servo.core.native == (not reference)         # the 8085's native loop (i8085_native.py) likewise
    polls = []                                 # the 8086's console status reads that reached the chip
    usart = m.main.console
    read_status = usart.read_status

    def counted():
        if m.main.cpu._running:                # (not the host's wait-for-input check)
            polls.append(1)
        return read_status()
    usart.read_status = counted
    m.polls = polls
    lines = script_lines((ROOT / "examples" / "palletize.txt").read_text())
    ConsoleSession(m).run_script(lines, int(seconds * MASTER_HZ))
    c86, c85 = m.main.cpu, m.servo.cpu
    return m, (c86.cycles, c86.busy_cycles, c86.instructions, c85.cycles, c85.instructions,
               hashlib.sha256(bytes(m.main.ram) + bytes(m.main.nvram.data)).hexdigest(), m.bridge.arm.q())


def test_the_native_hook_runs_the_firmware_cycle_for_cycle_as_the_python_one():
    # Homing, then the palletizing program's first blocks: the planner's C,
    # the console, the servo ring, interrupts held and cut, REP string moves.
    native, a = run(False, 22)
    reference, b = run(True, 22)
    assert a == b
    # The console's status polls: the native IN hook answered most of them
    # from the value Python last read (a quiet port), the same run all the same.
    assert len(reference.polls) > 20_000
    assert len(native.polls) < len(reference.polls) / 5
    cpu = native.main.cpu
    plain = len(cpu._native.blocks)
    assert plain > 0.8 * len(cpu._blocks)        # most blocks are the native hook's
    assert native.main.cpu._native.a[fasthook.NTERMS] > 0       # operand-dependent costs among them
