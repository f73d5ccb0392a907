"""The dual-port RAM between the boards: every read sees the writes made
before it, by either CPU, whatever the quantum (docs/dpram.md, "Timing
between the boards") -- and the arm's physics, run when its state is
needed, steps at its own times."""
import pytest

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.cpu import fasthook
from scara86.emulator.cpu import i8085_native as N
from scara86.emulator.machine import Machine
from scara86.emulator.probe import Probe
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM, make_rom
from tests.emulator import test_probe
from scara86.tools.asm85 import assemble

SERVO_ROM = MAIN_ROM.with_name("servo.rom")
DP86 = B.region("dpram").base
DP85 = B.region("dpram", B.SERVO_MEMORY).base


class Collect(test_probe.Collect):
    needs = {"dpram86", "dpram85"}


def demo_machine(reference=False):
    from scara86.sim.arm import POWER_ON_POSE, Arm
    with fasthook.path(reference):
        return Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                       servo_rom=load_servo(str(SERVO_ROM)), arm=Arm(initial=POWER_ON_POSE))


def byte_accesses(records):
    """(tick, which first at a tie, cpu, direction, offset, byte) of every
    dual-port RAM byte either CPU moved: the 8086 goes first at a tie (it
    runs first in a quantum: its write at tick t is there for an 8085
    instruction starting at t, an 8085 write at t is not yet there for it)."""
    out = []
    for r in records:
        if r["kind"] != "mem" or r["dev"] != "dual-port RAM":
            continue
        base, first = (DP86, 0) if r["cpu"] == "i8086" else (DP85, 1)
        for k in range(r["width"]):
            out.append((r["tick"], first, r["cpu"], r["dir"], r["addr"] - base + k, (r["value"] >> (8 * k)) & 0xFF))
    return sorted(out, key=lambda a: (a[0], a[1]))


@pytest.mark.parametrize("reference", (False, True), ids=("native", "reference"))
def test_every_read_sees_the_last_write_before_it_by_either_cpu(reference):
    """Boot, the PING, ZERO-RETURN streaming the setpoint ring: both CPUs'
    accesses in time order, replayed -- each read returns what the memory
    held then.  The 8086's held-behind-the-clock case (a block short of
    the quantum's end: the 8085's accesses in that gap come first) is the
    one the rule does not cover; the run is checked where it does."""
    m = demo_machine(reference)
    sink = Collect()
    probe = Probe(m, [sink])
    ConsoleSession(m).run_script(["ZERO-RETURN"], int(1.5 * MASTER_HZ))
    probe.close()
    acc = byte_accesses(sink.records)
    assert {a[2] for a in acc} == {"i8086", "i8085"}
    assert sum(1 for a in acc if a[2] == "i8086" and a[3] == "w") > 100      # the ring, the commands
    assert sum(1 for a in acc if a[2] == "i8085" and a[3] == "r") > 1000
    memory = {}
    wrong = []
    for tick, _, cpu, direction, off, byte in acc:
        if direction == "w":
            memory[off] = byte
        elif off in memory and memory[off] != byte:
            wrong.append((tick, cpu, hex(off), memory[off], byte))
    assert wrong == []


SERVO_POLL = """
        ORG 0
        LXI H,8000H      ; the dual-port RAM's first byte
        LXI D,0
POLL:   INX D            ; polls counted
        MOV A,M
        CPI 55H
        JNZ POLL
        XCHG
        SHLD 2800H       ; how many polls it took
        MVI A,0AAH
        STA 8001H        ; the answer
        HLT
"""


def poll_machine(wait_loops):
    """The 8086 counts CX down `wait_loops` times, writes 55h into the
    dual-port RAM, then polls for the 8085's answer (AAh) and halts."""
    code = bytes([0xB8, 0x00, 0xE0,              # MOV AX,E000h
                  0x8E, 0xD8,                    # MOV DS,AX
                  0xB9, wait_loops & 0xFF, wait_loops >> 8,   # MOV CX,n
                  0xE2, 0xFE,                    # LOOP $
                  0xC6, 0x06, 0x00, 0x00, 0x55,  # MOV BYTE [0000],55h
                  0x80, 0x3E, 0x01, 0x00, 0xAA,  # CMP BYTE [0001],AAh
                  0x75, 0xF9,                    # JNZ (the CMP)
                  0xF4])                         # HLT
    servo = assemble(SERVO_POLL).image(size=0x2000, base=0)
    return Machine(make_rom(code), servo_rom=servo)


@pytest.mark.parametrize("reference", (False, True), ids=("native", "reference"))
def test_a_write_lands_when_the_8085_reaches_its_time_and_a_read_waits_for_the_8085(reference):
    with fasthook.path(reference):
        m = poll_machine(1850)                   # ~17 clocks a LOOP: the write ~7.5 ms in, mid-quantum
    writes = []
    real = m.servo.main_write
    m.servo.main_write = lambda tick, off, data: (writes.append((tick, m.servo.cpu.time)), real(tick, off, data))[1]
    m.run(MASTER_HZ // 50)                       # 20 ms: far more than both need
    core = m.servo.core
    assert m.main.cpu.halted and core.halted
    ((tick, behind),) = writes
    assert tick - behind > 10 * 30 * m.servo.cpu.tpc        # (the 8085 ten polls and more behind the write then)
    polls = int.from_bytes(m.servo.mem[0x2800:0x2802], "little")
    # The poll loop is 4 instructions (INX 6, MOV 7, CPI 7, JNZ 10 T-states):
    # the 8085 saw 55h at the first MOV A,M starting at or after the write,
    # not one poll sooner or later.
    loop = 6 + 7 + 7 + 10
    first_mov = 10 + 10 + 6                      # (two LXI, the INX before the first MOV)
    want = next(k for k in range(1, 10_000) if (first_mov + (k - 1) * loop) * m.servo.cpu.tpc >= tick)
    assert polls == want
    # ...and the 8086, polling for the answer (its reads run the 8085 up to
    # them), saw it within a poll or two of the 8085's STA, not at the
    # quantum's end: both halted right after (neither had halted before).
    assert m.servo.read_dpram(1, 1) == b"\xaa"
    answered = m.servo.cpu.busy_cycles * m.servo.cpu.tpc
    seen = m.main.cpu.busy_cycles * m.main.cpu.tpc
    assert 0 < seen - answered < 80 * m.main.cpu.tpc


def test_the_pending_writes_are_held_in_a_snapshot():
    from scara86.emulator import snapshot
    m = poll_machine(10)
    board = m.servo
    board.main_write(10 ** 12, 5, b"\x12\x34")   # (a write the 8085 has not reached)
    assert board.pending_writes() == [(10 ** 12, 5, 0x12), (10 ** 12, 6, 0x34)]
    assert board.core.rk[DP85 >> 8] == N.PENDING_PAGE
    assert board.main_read(0, 5, 2) == b"\x12\x34"      # the 8086 sees its own writes, the host too ...
    assert board.read_dpram(5, 2) == b"\x12\x34"
    assert bytes(board.dpram[5:7]) == b"\x00\x00"       # ... the memory the 8085 reads does not, yet
    other = poll_machine(10)
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        snapshot.save(f"{d}/s", m)
        snapshot.load(f"{d}/s", other)
    assert other.servo.pending_writes() == board.pending_writes()
    assert other.servo.core.rk[DP85 >> 8] == N.PENDING_PAGE
    other.servo.land_due(10 ** 12)
    assert other.servo.read_dpram(5, 2) == b"\x12\x34" and other.servo.pending_writes() == []
    assert other.servo.core.rk[DP85 >> 8] == 0


def test_physics_steps_at_its_own_times_when_it_is_needed():
    """The steps are not clock events: a run of 20 ms leaves no more than
    the quanta's boundaries, and each step ran with the clock at its time."""
    m = demo_machine()
    bridge = m.bridge
    times = []
    bridge.observers.append(lambda br: times.append(m.clock.now))
    start = bridge.next_step
    m.run(m.clock.now + MASTER_HZ // 50)
    assert times == [start + k * bridge.tick for k in range(len(times))]
    assert bridge.next_step > m.clock.now - bridge.tick and len(times) == 40
    assert all(ev.fn != bridge._step for ev in m.clock._queue)


def test_the_8085s_loop_runs_the_physics_steps_itself():
    # The servo loop reads the encoders every tick: the steps due then run
    # inside the native loop (sim/stepper.py through P_STEP_FN), not by a
    # return to Python -- and the run is the one Python's steps give.
    runs = []
    for native_steps in (True, False):
        m = demo_machine()
        if not native_steps:
            m.servo.pending[N.P_STEP_FN] = 0
        returns = []
        real = m.servo.core.on_physics
        m.servo.core.on_physics = lambda tick: (returns.append(tick), real(tick))[1]
        s = ConsoleSession(m)
        assert s.run_script(["ZERO-RETURN"], 20 * MASTER_HZ)
        runs.append((m.cycles(), m.main.cpu.instructions, m.servo.cpu.instructions, m.bridge.steps,
                     m.bridge.arm.data.qpos.tobytes(), len(returns)))
    (*fast, fast_returns), (*slow, slow_returns) = runs
    assert fast == slow
    assert slow_returns > 1000 and fast_returns < slow_returns / 100
