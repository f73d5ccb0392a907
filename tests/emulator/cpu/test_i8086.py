"""The 8086 core on the main board: interrupts, HLT, memory map, ports and
clock counting, each shown by a small hand-assembled ROM."""
import time

import pytest

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.machine import Machine
from tests.conftest import make_rom

# Common prologue: DS = SS = 0, SP = 1000h.
PROLOGUE = bytes([0xB8, 0x00, 0x00, 0x8E, 0xD8, 0x8E, 0xD0, 0xBC, 0x00, 0x10])
FAR_JMP_CLOCKS = 15          # the reset vector's JMP FAR

# Clock sums by the data sheet: the accounting, without the queue (conftest).
pytestmark = pytest.mark.usefixtures("data_sheet_timing")


def machine(code: bytes, extra=None) -> Machine:
    rom = bytearray(make_rom(code))
    for at, blob in (extra or {}).items():
        rom[at:at + len(blob)] = blob
    from scara86.emulator.romimage import checksum_fix
    checksum_fix(rom)
    return Machine(bytes(rom))


def run_ms(m, ms):
    m.run(m.clock.now + MASTER_HZ * ms // 1000)


def setvec(n, off, seg=0xF000):
    return bytes([0xC7, 0x06, (n * 4) & 0xFF, (n * 4) >> 8, off & 0xFF, off >> 8,
                  0xC7, 0x06, (n * 4 + 2) & 0xFF, (n * 4 + 2) >> 8, seg & 0xFF, seg >> 8])


def out(port, value):
    return bytes([0xB0, value, 0xE6, port])


TICK_SETUP = (out(0x43, 0x34) + out(0x40, 0xE2) + out(0x40, 0x04)       # ch0 mode 2, 1 ms
              + out(0x20, 0x13) + out(0x21, 0x20) + out(0x21, 0x01) + out(0x21, 0xFE))
# IRQ0 handler at F000:0100: INC BYTE [0500h]; EOI; IRET
HANDLER = {0x100: bytes([0xFE, 0x06, 0x00, 0x05]) + out(0x20, 0x20) + bytes([0xCF])}


def test_hardware_interrupts_go_through_the_8259a_and_the_vector_table():
    code = PROLOGUE + setvec(0x20, 0x100) + TICK_SETUP + bytes([0xFB, 0xF4, 0xEB, 0xFD])
    m = machine(code, HANDLER)
    run_ms(m, 20)
    assert m.main.ram[0x500] in (19, 20)         # one per millisecond
    assert m.main.pic.isr == 0                    # every one was acknowledged and ended
    assert not m.faults


def test_interrupts_wait_while_if_is_clear():
    code = PROLOGUE + setvec(0x20, 0x100) + TICK_SETUP + bytes([0xFA, 0xEB, 0xFE])   # CLI; JMP $
    m = machine(code, HANDLER)
    run_ms(m, 20)
    assert m.main.ram[0x500] == 0
    assert m.main.pic.int_pending                 # requested, not taken


def test_hlt_waits_without_spinning():
    code = PROLOGUE + setvec(0x20, 0x100) + TICK_SETUP + bytes([0xFB, 0xF4, 0xEB, 0xFD])
    m = machine(code, HANDLER)
    t0 = time.perf_counter()
    run_ms(m, 1000)
    wall = time.perf_counter() - t0
    cpu = m.main.cpu
    assert cpu.cycles >= 5_000_000               # a full emulated second went by ...
    assert cpu.busy_cycles < 0.05 * cpu.cycles   # ... nearly all of it asleep in HLT
    assert m.main.ram[0x500] in (999 % 256, 1000 % 256)
    assert wall < 30                             # not a timing target: a guard against spinning


def test_software_int_is_vectored_and_returns_after_the_instruction():
    # INT 60h -> F000:0200: MOV [0502h],SP (the stack after the push); IRET.  Then HLT.
    code = PROLOGUE + setvec(0x60, 0x200) + bytes([0xCD, 0x60, 0xC6, 0x06, 0x01, 0x05, 0x77, 0xF4])
    handler = {0x200: bytes([0x89, 0x26, 0x02, 0x05, 0xCF])}
    m = machine(code, handler)
    run_ms(m, 1)
    ram = m.main.ram
    assert ram[0x501] == 0x77                    # came back and went on
    assert ram[0x502] | ram[0x503] << 8 == 0x1000 - 6   # FLAGS, CS, IP were pushed
    assert m.main.cpu.halted


def test_divide_error_returns_past_the_div_like_an_8086():
    # MOV BL,0; DIV BL -> INT 0 handler at F000:0300 sets [0504h]; after IRET, MOV [0505h],1; HLT
    code = PROLOGUE + setvec(0, 0x300) + bytes([0xB3, 0x00, 0xF6, 0xF3,
                                                0xC6, 0x06, 0x05, 0x05, 0x01, 0xF4])
    handler = {0x300: bytes([0xC6, 0x06, 0x04, 0x05, 0x01, 0xCF])}
    m = machine(code, handler)
    run_ms(m, 1)
    assert m.main.ram[0x504] == 1 and m.main.ram[0x505] == 1


def test_rom_writes_are_reported_and_dropped():
    # MOV AX,F000; MOV DS,AX; MOV BYTE [0010h],55h; HLT
    code = bytes([0xB8, 0x00, 0xF0, 0x8E, 0xD8, 0xC6, 0x06, 0x10, 0x00, 0x55, 0xF4])
    m = machine(code)
    before = m.main.rom[0x10]
    run_ms(m, 1)
    assert m.main.rom[0x10] == before
    (f,) = m.faults
    assert f.kind == "rom-write" and f.where == 0xF0010 and f.cs == 0xF000
    assert f.cycle > 0 and "F000:" in str(f)


def test_addresses_wrap_at_one_megabyte():
    # MOV AX,FFFF; MOV ES,AX; MOV BYTE [ES:0012h],A5h; HLT  -> linear 100002h = 00002h
    code = bytes([0xB8, 0xFF, 0xFF, 0x8E, 0xC0, 0x26, 0xC6, 0x06, 0x12, 0x00, 0xA5, 0xF4])
    m = machine(code)
    run_ms(m, 1)
    assert m.main.ram[0x0002] == 0xA5
    assert not m.faults


def test_unmapped_memory_is_reported_and_reads_open_bus():
    # MOV AX,2000; MOV DS,AX; MOV AL,[0000h]; MOV CX,0; MOV DS,CX; MOV [0500h],AL; HLT
    code = bytes([0xB8, 0x00, 0x20, 0x8E, 0xD8, 0xA0, 0x00, 0x00,
                  0xB9, 0x00, 0x00, 0x8E, 0xD9, 0xA2, 0x00, 0x05, 0xF4])
    m = machine(code)
    run_ms(m, 1)
    assert m.main.ram[0x500] == 0xFF
    (f,) = m.faults
    assert f.kind == "unmapped-memory" and f.where == 0x20000 and (f.cs, f.ip) == (0xF000, 5)


@pytest.mark.parametrize("reference", (False, True), ids=("native", "reference"))
def test_dual_port_ram_window_and_its_unmapped_rest(reference):
    # MOV AX,E000; MOV DS,AX; MOV BYTE [07FFh],3Ch; MOV BYTE [0800h],1;
    # MOV AX,[07FEh]; MOV [0010h],AX (a word read and written in the window);
    # MOV BL,[0900h] (the hole reads open bus); HLT
    code = bytes([0xB8, 0x00, 0xE0, 0x8E, 0xD8, 0xC6, 0x06, 0xFF, 0x07, 0x3C,
                  0xC6, 0x06, 0x00, 0x08, 0x01, 0xA1, 0xFE, 0x07, 0xA3, 0x10, 0x00,
                  0x8A, 0x1E, 0x00, 0x09, 0xF4])
    from scara86.emulator.cpu import fasthook
    with fasthook.path(reference):
        m = machine(code)
    assert m.main.cpu._small_native == (not reference)      # (native: the page's callbacks in numba)
    m.main.dpram[0x7FE] = 0x5A
    run_ms(m, 1)
    assert m.main.dpram[0x7FF] == 0x3C
    assert m.main.dpram[0x10:0x12] == bytes([0x5A, 0x3C])
    assert m.main.cpu.reg("bx") & 0xFF == 0xFF
    assert [(f.kind, f.where) for f in m.faults] == [("unmapped-memory", 0xE0800), ("unmapped-memory", 0xE0900)]
    assert "write of 1 byte(s)" in m.faults[0].detail and "read of 1 byte(s)" in m.faults[1].detail


def test_unknown_port_is_reported_with_cs_ip_and_cycle():
    code = bytes([0xE4, 0x99, 0xF4])               # IN AL,99h; HLT
    m = machine(code)
    run_ms(m, 1)
    (f,) = m.faults
    assert f.kind == "unknown-port" and f.where == 0x99 and (f.cs, f.ip) == (0xF000, 0)
    assert f.cycle == FAR_JMP_CLOCKS               # stamped at the start of the IN


def test_clock_count_of_a_loop_matches_the_data_sheet():
    # MOV CX,100; LOOP $; HLT  ->  4 + 99 x 17 + 5 + 2
    code = bytes([0xB9, 100, 0x00, 0xE2, 0xFE, 0xF4])
    m = machine(code)
    run_ms(m, 5)
    assert m.main.cpu.busy_cycles == FAR_JMP_CLOCKS + 4 + 99 * 17 + 5 + 2


def test_a_rep_with_a_segment_override_pays_the_prefix_once():
    # MOV CX,20; XOR SI,SI; XOR DI,DI; CS: REP LODSB; HLT -- the override's 2
    # clocks are the set-up's (9 + 2), not each iteration's (13).
    code = bytes([0xB9, 20, 0x00, 0x31, 0xF6, 0x31, 0xFF, 0x2E, 0xF3, 0xAC, 0xF4])
    m = machine(code)
    run_ms(m, 5)
    assert m.main.cpu.busy_cycles == FAR_JMP_CLOCKS + 4 + 3 + 3 + (9 + 2) + 20 * 13 + 2 + 2


def test_clock_count_of_rep_stosb_and_stosw():
    # MOV CX,50; XOR DI,DI; REP STOSB; MOV CX,10; MOV DI,1; REP STOSW; HLT
    code = bytes([0xB9, 50, 0x00, 0x31, 0xFF, 0xF3, 0xAA,
                  0xB9, 10, 0x00, 0xBF, 0x01, 0x00, 0xF3, 0xAB, 0xF4])
    m = machine(code)
    run_ms(m, 5)
    # set-up 9, each iteration 10 (+4 at an odd DI), the end 2 (silicon's)
    stosb = 9 + 50 * 10 + 2
    stosw_odd = 9 + 10 * (10 + 4) + 2
    assert m.main.cpu.busy_cycles == FAR_JMP_CLOCKS + 4 + 3 + stosb + 4 + 4 + stosw_odd + 2


def test_odd_stack_pointer_costs_the_word_penalty():
    # MOV SP,1001h; JMP $+2 (a new block reads SP); PUSH AX; PUSH AX; HLT
    def clocks(sp):
        m = machine(bytes([0xBC, sp & 0xFF, sp >> 8, 0xEB, 0x00, 0x50, 0x50, 0xF4]))
        run_ms(m, 1)
        return m.main.cpu.busy_cycles
    assert clocks(0x1001) - clocks(0x1000) == 8


def test_same_rom_same_cycles():
    code = PROLOGUE + setvec(0x20, 0x100) + TICK_SETUP + bytes([0xFB, 0xF4, 0xEB, 0xFD])
    runs = []
    for _ in range(2):
        m = machine(code, HANDLER)
        run_ms(m, 50)
        runs.append((m.main.cpu.cycles, m.main.cpu.busy_cycles, m.main.cpu.instructions))
    assert runs[0] == runs[1]


def test_forms_unicorn_lacks_run_as_on_an_8086_in_the_middle_of_a_block():
    # PROLOGUE; MOV AX,1234h; PUSH SP (54h: the 8086 pushes the decremented
    # SP); POP BX; INC AX; 64h (JZ alias: not taken, ZF clear); 02; 40h 40h
    # (skipped if it were taken); C6 /3 (MOV byte, reg field ignored) [0600h],
    # 5Ah; INC AX; CALL to a C1h (RET alias: a shift on a 386); INC AX; HLT
    code = PROLOGUE + bytes([0xB8, 0x34, 0x12, 0x54, 0x5B, 0x40, 0x64, 0x02, 0x40, 0x40,
                             0xC6, 0x1E, 0x00, 0x06, 0x5A, 0x40, 0xE8, 0x02, 0x00, 0x40, 0xF4, 0xC1])
    m = machine(code)
    run_ms(m, 1)
    cpu = m.main.cpu
    assert cpu.reg("bx") == 0x0FFE                       # PUSH SP pushed SP - 2 (a 386 pushes 1000h)
    assert cpu.reg("ax") == 0x1234 + 5                   # each INC ran once, the JZ fell through
    assert m.main.ram[0x600] == 0x5A                     # the C6 /3 stored (a 386 raises #UD)
    assert cpu.reg("sp") == 0x1000 and cpu.halted and not cpu.stopped
    assert cpu.reg("flags") & 0xF000 == 0xF000           # bits 12-15 read 1 on an 8086
    # The block's clocks end at each such instruction, so every one is charged once:
    from scara86.emulator.cpu import timing8086
    expected, at = FAR_JMP_CLOCKS, 0
    while at < len(code) - 1:                            # (the RET alias at the end runs once, via the CALL)
        t = timing8086.decode(code[at:at + 8])
        expected += t.static + (t.taken_extra if code[at] == 0xE8 else 0)
        at += t.length
    expected += timing8086.decode(bytes([0xC1])).static
    assert cpu.busy_cycles == expected


def bare_cpu():
    """An 8086 with 1 MB of RAM and nothing on its ports: (cpu, memory)."""
    from scara86.emulator.board import Region
    from scara86.emulator.clock import Clock, Domain
    from scara86.emulator.cpu.i8086 import I8086

    class NoPorts:
        def read(self, port):
            return 0xFF

        def write(self, port, value):
            pass
    mem = bytearray(0x100000)
    return I8086(Clock(), Domain("i8086", 5_000_000), (Region("ram", 0, 0x100000, "ram"),), {"ram": mem},
                 NoPorts()), mem


def test_step_runs_an_instruction_that_stores_into_the_code_just_ahead():
    cpu, mem = bare_cpu()
    mem[0x1000:0x1003] = bytes([0xA2, 0xC8, 0x10])      # MOV [10C8h], AL: 200 bytes ahead of itself
    for r, v in (("cs", 0), ("ds", 0), ("ip", 0x1000), ("ax", 0x77)):
        cpu.set_reg(r, v)
    cpu.step()
    assert mem[0x10C8] == 0x77 and cpu.reg("ip") == 0x1003
    assert cpu.cycles == timing8086_static(bytes([0xA2, 0xC8, 0x10]))


def timing8086_static(code):
    from scara86.emulator.cpu import timing8086
    return timing8086.decode(code).static


def test_bcd_adjustments_are_the_8086s_where_later_cpus_differ():
    def one(op, ax, flags):
        cpu, mem = bare_cpu()
        mem[0x1000] = op
        for r, v in (("cs", 0), ("ip", 0x1000), ("ax", ax), ("flags", flags)):
            cpu.set_reg(r, v)
        cpu.step()
        return cpu.reg("ax"), cpu.reg("flags")
    AF, CF = 0x10, 0x01
    assert one(0x27, 0x009A, 0xF002 | AF)[0] & 0xFF == 0xA0     # DAA: a 386 gives 00h
    assert one(0x27, 0x009A, 0xF002)[0] & 0xFF == 0x00           # (without AF: 9Ah is above 99h)
    ax, f = one(0x37, 0x01FA, 0xF002 | AF)                       # AAA: AH + 1, not + 2
    assert ax == 0x0200 and f & (AF | CF) == AF | CF
    assert one(0x3F, 0x0205, 0xF002 | AF)[0] == 0x010F           # AAS: 05h - 6 = FFh -> 0Fh, AH - 1


def test_a_shift_by_cl_is_not_masked_to_five_bits():
    cpu, mem = bare_cpu()
    mem[0x1000:0x1002] = bytes([0xD3, 0xE0])            # SHL AX, CL
    for r, v in (("cs", 0), ("ip", 0x1000), ("ax", 0x8001), ("cx", 32), ("flags", 0xF002)):
        cpu.set_reg(r, v)
    cpu.step()
    assert cpu.reg("ax") == 0 and cpu.reg("flags") & 0x41 == 0x40   # 32 shifts: all out, CF 0, ZF 1 (a 386: none)
    mem[0x1002:0x1004] = bytes([0xD2, 0xD0])            # RCL AL, CL with CL = 33: 33 mod 9 = 6 steps
    cpu.set_reg("ax", 0x0081)
    cpu.set_reg("cx", 33)
    cpu.set_reg("flags", 0xF002)
    cpu.step()
    assert cpu.reg("ax") & 0xFF == 0x50 and cpu.reg("flags") & 1 == 0


def test_idiv_as_the_8086_does_it():
    cpu, mem = bare_cpu()
    mem[0:4] = bytes([0x00, 0x20, 0x00, 0x00])          # divide error -> 0000:2000
    mem[0x1000:0x1002] = bytes([0xF6, 0xFB])            # IDIV BL
    for r, v in (("cs", 0), ("ss", 0), ("sp", 0x800), ("ip", 0x1000), ("ax", 0xFF00), ("bx", 2), ("flags", 0xF202)):
        cpu.set_reg(r, v)
    cpu.step()                                           # -256 / 2 = -128: an error on an 8086 (a 386: AL = 80h)
    assert (cpu.reg("cs"), cpu.reg("ip")) == (0, 0x2000)
    assert mem[0x7FA] | mem[0x7FB] << 8 == 0x1002        # the next instruction's address pushed
    assert cpu.reg("ax") == 0xFF00
    mem[0x1002:0x1005] = bytes([0xF3, 0xF6, 0xFB])       # REP IDIV BL: the quotient's sign turned
    for r, v in (("ip", 0x1002), ("ax", 100), ("bx", 0xFD)):
        cpu.set_reg(r, v)
    cpu.step()
    assert cpu.reg("ax") == 0x0121                       # 100 / -3: +33 (not -33), remainder 1
