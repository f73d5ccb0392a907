"""Both boards on one clock: the servo board's map, its tick, the doorbell
both ways through the dual-port RAM, and exact interrupt timing."""
from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM, make_rom
from scara86.tools.asm85 import assemble

SERVO_ROM = MAIN_ROM.with_name("servo.rom")


def both():
    return Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                   servo_rom=load_servo(str(SERVO_ROM)))


def test_the_8086_rings_the_8085_answers_in_dual_port_ram_and_the_8086_sees_it():
    m = both()
    s = ConsoleSession(m)
    m.run(2 * MASTER_HZ, stop=lambda: "IRQ3 seen\n" in s.transcript)   # (the power-on PING's line, before POST)
    dp = m.servo.read_dpram(0, 0x30)
    L = B.DPRAM_LAYOUT
    assert dp[L["DP_CMD"]] == B.CMD_PING                        # the 8086 wrote the command ...
    assert dp[L["DP_REPLY"]] == B.CMD_PING | B.REPLY_DONE        # ... the 8085 answered ...
    assert dp[L["DP_REPLY_DATA"]] == 0x5A                        # ... with the 8086's token
    assert m.main.doorbell.rings == 1
    assert int.from_bytes(m.main.read_symbol("_servo_irqs"), "little") == 1   # ... and IRQ3 came
    tick = int.from_bytes(dp[L["DP_REPLY_DATA"] + 1:L["DP_REPLY_DATA"] + 3], "little")
    assert f"8085 answered PING at its tick {tick}, IRQ3 seen" in s.transcript
    # The same memory through the main board's window at E0000h:
    assert m.main.read_linear(0xE0000 + L["DP_REPLY"], 1)[0] == B.CMD_PING | B.REPLY_DONE


def test_servo_tick_is_2ms():
    m = both()
    m.run(MASTER_HZ)                          # one emulated second
    ticks = int.from_bytes(m.servo.read_dpram(B.DPRAM_LAYOUT["DP_TICKS"], 2), "little")
    # One tick per 6144 T-states since the ROM started the 8155's timer
    # (after building its tables, some milliseconds into the second).
    started = m.servo.i8155._start
    assert started > 0
    assert ticks == (m.servo.cpu.cycles - started) // B.SERVO_TICK_COUNT
    assert ticks > 480
    # The 8085's clock kept pace with the master: it stops at the first
    # instruction boundary at or after the second's end.
    assert 3_072_000 <= m.servo.cpu.cycles < 3_072_000 + 18


def test_rst75_lands_exactly_on_the_timer_edge():
    # Observed (the acknowledge's observer: through Python), and not (the
    # native loop takes them itself): the same run.
    m = both()
    core = m.servo.core
    taken = []
    core.on_ack = lambda which: taken.append((which, core.t))
    m.run(MASTER_HZ // 20)                    # 50 ms: the ROM starts its timer ~20 ms in
    t = [t for which, t in taken if which == "rst75"]
    assert len(t) >= 9
    assert {b - a for a, b in zip(t, t[1:])} == {B.SERVO_TICK_COUNT}   # halted between: exact
    plain = both()
    plain.run(MASTER_HZ // 20)
    assert (plain.servo.core.t, plain.servo.core.icount, plain.servo.core.pc) == (core.t, core.icount, core.pc)


def test_cycles_of_both_cpus_are_deterministic():
    runs = []
    for _ in range(2):
        m = both()
        s = ConsoleSession(m)
        done = s.run_script(["HELLO"], 3 * MASTER_HZ)
        runs.append((done, m.cycles(), m.main.cpu.instructions, m.servo.cpu.instructions, s.transcript))
    assert runs[0] == runs[1] and runs[0][0]


def test_servo_map_faults_are_reported():
    src = """
        ORG 0
        MVI A,55H
        STA 0010H        ; the EPROM: dropped
        LDA 4000H        ; nothing there
        STA 2800H        ; RAM
        LDA 0C080H       ; a hole in the servo I/O block
        OUT 30H          ; no port
        HLT
"""
    rom = assemble(src).image(size=0x2000, base=0)
    m = Machine(make_rom(b"\xf4"), servo_rom=rom)
    m.run(MASTER_HZ // 1000)
    kinds = [(f.kind, f.where, f.cpu) for f in m.faults]
    assert kinds == [("rom-write", 0x0010, "i8085"), ("unmapped-memory", 0x4000, "i8085"),
                     ("unmapped-memory", 0xC080, "i8085"), ("unknown-port", 0x30, "i8085")]
    assert m.servo.mem[0x0010] == rom[0x10] and m.servo.mem[0x2800] == 0xFF
    assert "8085" in str(m.faults[0])


def test_servo_io_block_from_8085_code():
    src = """
        ORG 0
        LDA 0C010H       ; J2 encoder low (latches)
        MOV B,A
        LDA 0C011H
        MOV C,A
        MVI A,00H
        STA 0C002H       ; J1 DAC low
        MVI A,0CH
        STA 0C003H       ; J1 DAC high: +5 V
        HLT
"""
    rom = assemble(src).image(size=0x2000, base=0)
    m = Machine(make_rom(b"\xf4"), servo_rom=rom)
    m.servo.io.set_encoder(1, 0xBEEF)
    m.run(MASTER_HZ // 1000)
    assert (m.servo.core.b, m.servo.core.c) == (0xEF, 0xBE)
    assert abs(m.servo.io.dac_volts(0) - 5.0) < 1e-9
    assert not m.faults
