"""Unicorn's translation buffer is bounded (a long run's memory stays flat:
benchmarks/motion_memory.py), which means it is flushed whole when full.
A flush must not change the run: the same blocks are translated again."""
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.cpu import i8086
from tests.emulator.test_snapshot import machine


def run(flush_every_quantum: bool):
    m = machine(arm=True)
    s = ConsoleSession(m)
    r = s.script(["ZERO-RETURN", "LSET A = 400, 100, 50, 0", "MOVE A"])
    uc = m.main.cpu.uc

    def after():
        if flush_every_quantum:
            uc.ctl_flush_tb()
        r.poll()
        return False
    m.run(3 * MASTER_HZ, after)
    return m.cycles(), s.transcript, m.bridge.state()["tool_mm"]


def test_the_buffer_is_bounded():
    assert machine().main.cpu.uc.ctl_get_tcg_buffer_size() == i8086.TCG_BUFFER <= 16 << 20


def test_a_run_whose_translations_are_flushed_every_quantum_is_the_same_run():
    plain, flushed = run(False), run(True)
    assert "ZERO-RETURN J1" in plain[1]
    assert flushed == plain
