"""The debugger: stop at a C function by name, read its arguments, step
out, watch a store write, go on -- and the run is the run that never
stopped."""
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.debugger import Debugger
from tests.emulator.test_probe import machine
from scara86.tools import icode

SCRIPT = ["LSET A = 400, 100, 50, 0", "LSET B = 450, -120, 60, 15"]
UNTIL = 12 * MASTER_HZ


def signature(m):
    return (m.cycles(), m.main.cpu.busy_cycles, m.main.cpu.instructions, m.servo.cpu.instructions,
            bytes(m.main.ram), bytes(m.main.nvram.data))


def test_break_at_mlib_ik_read_it_step_out_watch_a_location_and_go_on():
    # The same inputs both ways: a script typed at the prompts, polled
    # between quanta.
    plain = machine()
    runner = ConsoleSession(plain).script(SCRIPT)
    plain.run(UNTIL, stop=lambda: runner.poll() and False)

    m = machine()
    s = ConsoleSession(m)
    dbg = Debugger(m, history=64)
    entry = dbg.break_at("mlib_ik")
    stop = dbg.cont(until_s=UNTIL / MASTER_HZ, poll=s.script(SCRIPT).poll)
    assert stop.kind == "breakpoint" and stop.where == entry and stop.detail == "_mlib_ik"
    assert dbg.linear_ip() == entry
    # Its argument (righty) and the pose it works on, in 0.01 mm.
    assert dbg.arg(0) in (0, 1)
    kin_pose = dbg.address("_kin_pose")
    assert [dbg.long(kin_pose + 4 * k) for k in range(3)] == [40000, 10000, 5000]
    names = [name for _, name in dbg.backtrace()]
    assert names[0] == "_mlib_ik" and len(names) >= 3          # called from the LSET command's code
    assert dbg.disassemble(count=3)[0][1].startswith("_mlib_ik: push")
    assert dbg.history() and dbg.history()[-1] != entry        # the instructions that led here
    # Step out: it returns 0 (in reach), kin_joint filled in.
    stop = dbg.finish()
    assert stop.kind == "finish" and dbg.regs()["ax"] == 0
    # Watch the store's location table until LSET writes A's X.
    lay = icode.store_layout()
    store = dbg.word(dbg.address("_store"))
    x_of_a = (dbg.regs()["ds"] << 4) + store + lay["ST_LOCS"] + lay["LOC_POSE"]   # A: the first location
    dbg.delete("mlib_ik")
    dbg.watch(x_of_a, 4)
    stop = dbg.cont(until_s=UNTIL / MASTER_HZ)
    assert stop.kind == "watch", stop
    hit = dbg.watch_hits[0]
    assert hit["write"] and x_of_a <= hit["address"] < x_of_a + 4
    assert dbg.symbols.name_at(hit["by"])                      # the C code that stored it, by name
    assert m.main.cpu.cycles - hit["cycles"] < 300              # stopped at the next block start, not later
    # Go on to the same time: the run that never stopped.
    while dbg.cont(until_s=UNTIL / MASTER_HZ) is not None:
        pass
    assert dbg.long(x_of_a) == 40000
    assert signature(m) == signature(plain)


def test_break_on_an_interrupt_line_by_name_stops_at_its_handler():
    m = machine()
    dbg = Debugger(m)
    vector = dbg.break_on_interrupt("TICK")                  # IRQ0: the 10 ms system tick
    stop = dbg.cont(until_s=2)
    assert vector == 0x20 and stop.kind == "interrupt"
    ivt = dbg.word(4 * vector), dbg.word(4 * vector + 2)
    assert dbg.linear_ip() == (ivt[1] << 4) + ivt[0]           # at the handler's first instruction
    import pytest
    with pytest.raises(KeyError, match="no such interrupt line"):
        dbg.break_on_interrupt("IRQ9")


def test_an_8085_breakpoint_stops_the_servo_board_and_the_run_goes_on_alike():
    from tests.conftest import MAIN_ROM
    plain = machine()
    plain.run(2 * MASTER_HZ)
    m = machine()
    dbg = Debugger(m, servo_map=str(MAIN_ROM.with_name("servo.map.json")))
    tick = dbg.break85("TICK")
    seen = []
    while True:
        stop = dbg.cont(until_s=2)
        if stop is None:
            break
        assert stop.kind == "breakpoint85" and stop.where == tick == m.servo.core.pc
        seen.append(m.servo.core.t)
        if len(seen) == 3:
            text = dbg.disassemble85(count=2)
            assert text[0][1].startswith("TICK: ")
            dbg.step85()                               # one instruction on: the 8086 stays
            assert m.servo.core.pc != tick
    assert len(seen) >= 900                               # every servo tick (2 ms) from the first, near 20 ms
    assert [b - a for a, b in zip(seen, seen[1:])][:2] == [6144, 6144]   # one tick period apart (T-states)
    assert signature(m) == signature(plain)


def test_a_port_watchpoint_stops_after_the_eoi_write():
    from scara86.emulator import board as B
    plain = machine()
    plain.run(MASTER_HZ // 2)
    m = machine()
    dbg = Debugger(m)
    pic = next(r.base for r in B.MAIN_PORTS if r.device == "pic")      # OCW2 goes to its first port
    dbg.watch_port(pic, "w", B.PIC_EOI)
    stop = dbg.cont(until_s=0.5)
    assert stop.kind == "watch" and "write of 20h at port 20h" in stop.detail
    hit = dbg.watch_hits[-1]
    assert hit["port"] and hit["write"] and hit["value"] == B.PIC_EOI
    while dbg.cont(until_s=0.5) is not None:
        pass
    assert len(dbg.watch_hits) > 10                 # an EOI per interrupt handled
    assert signature(m) == signature(plain)


def _landing(ins, dbg):
    """Where an instruction (disassembled at its offset in CS) may go next:
    the next one, or its target (a direct call or jump's operand, a RET's
    word at SS:SP)."""
    base = dbg.regs()["cs"] << 4
    out = {base + ins.address + ins.size}
    if ins.mnemonic.startswith(("call", "j", "loop")) and ins.op_str.startswith("0x"):
        out.add(base + int(ins.op_str, 16))
    elif ins.mnemonic.startswith("ret"):
        out.add(base + dbg.word("ss:sp"))
    return out


def test_twenty_steps_from_mlib_ik_each_run_one_instruction():
    """A step is one instruction: IP by its length (or to a call's, a jump's
    or a return's target), the clock by that instruction's clocks, the
    instruction count by one."""
    import capstone
    cs = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_16)
    m = machine()
    dbg = Debugger(m)
    entry = dbg.break_at("mlib_ik")
    assert dbg.cont(until_s=UNTIL / MASTER_HZ, poll=ConsoleSession(m).script(SCRIPT).poll).where == entry
    dbg.delete("mlib_ik")
    cpu, went = m.main.cpu, []
    for _ in range(20):
        here = dbg.linear_ip()
        ins = next(cs.disasm(dbg.read(here, 8), here & 0xFFFF))
        may, c0, n0 = _landing(ins, dbg), cpu.cycles, cpu.instructions
        stop = dbg.step()
        assert stop.kind == "step" and stop.where == dbg.linear_ip()
        assert dbg.linear_ip() in may, f"{here:05X} {ins.mnemonic} {ins.op_str} -> {dbg.linear_ip():05X}"
        assert cpu.instructions - n0 == 1, f"{here:05X} {ins.mnemonic}: {cpu.instructions - n0} instructions"
        clocks = cpu.cycles - c0
        assert 2 <= clocks <= 200, f"{here:05X} {ins.mnemonic} {ins.op_str}: {clocks} clocks"
        went.append((ins.mnemonic, dbg.linear_ip() != here + ins.size, clocks))
    assert went[0][:2] == ("push", False)                          # push bp: one byte on, not the block's end
    jcc = [(taken, c) for mn, taken, c in went if mn.startswith("j") and mn != "jmp"]
    assert any(mn == "call" for mn, _, _ in went) and jcc
    # A conditional jump's own clocks, settled in its step (8086: 16 taken,
    # 4 not, and the prefetch queue's share), not left to the next one.
    for taken, c in jcc:
        assert (c >= 16) if taken else (c <= 6), jcc


def test_a_step_charges_what_the_run_charges():
    """Twenty steps, then on to a later stop: the same clocks as a run that
    never stepped to that stop (a stepped block is split where the steps
    ended: the only difference is the rest of that block's queue)."""
    runs = []
    for stepping in (False, True):
        m = machine()
        dbg = Debugger(m)
        dbg.break_at("mlib_ik")
        dbg.cont(until_s=UNTIL / MASTER_HZ, poll=ConsoleSession(m).script(SCRIPT).poll)
        dbg.delete("mlib_ik")
        if stepping:
            for _ in range(20):
                dbg.step()
        dbg.break_at("mcom_lset+12Bh")                             # (mlib_ik returned)
        assert dbg.cont(until_s=UNTIL / MASTER_HZ).kind == "breakpoint"
        runs.append((m.main.cpu.cycles, m.main.cpu.instructions))
    assert runs[0][1] == runs[1][1]
    assert abs(runs[0][0] - runs[1][0]) <= 40, runs


def test_a_breakpoint_inside_a_block_stops_there_and_the_run_is_the_same():
    """gdb's `break mlib_ik` lands past the prologue, inside the block
    that starts at the entry: the block is cut there, and the rest charged
    what it costs in the whole block -- the same clocks as never stopping."""
    plain = machine()
    runner = ConsoleSession(plain).script(SCRIPT)
    plain.run(UNTIL, stop=lambda: runner.poll() and False)
    m = machine()
    dbg = Debugger(m)
    entry = dbg.address("mlib_ik")
    inside = [a for a, _ in dbg.disassemble(entry, 6)][4]          # push bp; mov bp, sp; push di; push si; here
    assert dbg.break_at(f"{inside:05X}h") == inside
    hits = 0
    stop = dbg.cont(until_s=UNTIL / MASTER_HZ, poll=ConsoleSession(m).script(SCRIPT).poll)
    while stop is not None:
        assert stop.kind == "breakpoint" and dbg.linear_ip() == inside, stop
        hits += 1
        stop = dbg.cont(until_s=UNTIL / MASTER_HZ)
    assert hits >= 2                                            # (LSET A and B)
    assert signature(m) == signature(plain)
