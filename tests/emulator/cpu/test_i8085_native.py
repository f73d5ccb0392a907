"""The 8085's native loop (emulator/cpu/i8085_native.py) against the Python
core, the reference: the same programs, inputs and time limits give the
same registers, memory, T-states, device accesses (with their T-states)
and interrupts taken."""
import random

import pytest

from scara86.emulator.chips.servo_io import ServoIO
from scara86.emulator.cpu import i8085_native as N
from scara86.emulator.cpu.i8085 import I8085
from scara86.emulator.cpu.i8085_ops import OPS

MMIO = 0xC0            # the servo I/O block's page, as on the board
DEVICE = 0xD0          # a page of some other device: every access goes to Python
ROM = 0xE0             # written only through the slow path (the board's EPROM)


def board_core(native: bool, mem: bytes):
    """A core wired as the servo board wires its own, with a log of every
    access that reaches Python (what, where, value, T-state)."""
    log = []
    io = ServoIO()
    io.on_fault = lambda off, detail: log.append(("fault", off, detail))
    io.on_doorbell = lambda level: log.append(("doorbell", level))

    def read(addr, t):
        if addr >> 8 == MMIO:
            return io.read(addr & 0xFF)
        v = (addr * 7 + t) & 0xFF
        log.append(("r", addr, v, t))
        return v

    def write(addr, value, t):
        if addr >> 8 == MMIO:
            io.write(addr & 0xFF, value)          # (seen in io.regs: the native loop does these itself)
            return
        log.append(("w", addr, value, t))
        if addr >> 8 == DEVICE:
            # A device whose register drives the RST 5.5 / 6.5 inputs: raised in
            # the middle of a block, an interrupt waits for the block's end.
            core.set_pin("rst55", bool(value & 1))
            core.set_pin("rst65", bool(value & 2))

    core = I8085(bytearray(mem), on_read=read, on_write=write,
                 on_in=lambda port, t: (log.append(("in", port, t)), (port * 3 + t) & 0xFF)[1],
                 on_out=lambda port, value, t: log.append(("out", port, value, t)), native=native)
    assert core.native == native
    for page in (MMIO, DEVICE):
        core.rk[page] = core.wk[page] = 1
    core.wk[ROM] = 1
    core.native_mmio = (MMIO, io)
    return core, io, log


STATE = ("a", "f", "b", "c", "d", "e", "h", "l", "sp", "pc", "t", "icount", "ie", "halted", "ei_pending",
         "masks", "r75", "halted_t")


def state(core, io, log):
    return ({k: getattr(core, k) for k in STATE}, bytes(core.mem), io.regs.tolist(), list(log))


def random_image(rng, code_bias):
    """64 KB: random bytes, with the instructions that touch memory pointed
    (often) at the slow pages, the I/O block's registers among them."""
    mem = bytearray(rng.randbytes(0x10000))
    for page in (MMIO, DEVICE, ROM):
        for k in range(0, 256, 16):                   # pointers into the slow pages, for LHLD and friends
            mem[page << 8 | k] = rng.choice((0x00, 0x01, 0x02, 0x04, 0x05, 0x10, 0x13, 0xF0))
            mem[(page << 8 | k) + 1] = rng.choice((MMIO, DEVICE, ROM, 0x20))
    for _ in range(code_bias):                        # LXI H / LXI D / LXI SP / LDA / STA into the slow pages
        at = rng.randrange(0x10000 - 3)
        mem[at] = rng.choice((0x21, 0x11, 0x31, 0x3A, 0x32, 0x2A, 0x22, 0x01))
        mem[at + 1] = rng.choice((0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x12, 0x13, 0x35, 0xF0, 0xF1, 0x99))
        mem[at + 2] = rng.choice((MMIO, DEVICE, ROM))
    return bytes(mem)


def paired(seed, slices=40):
    rng = random.Random(seed)
    mem = random_image(rng, 3000)
    cores = [board_core(True, mem), board_core(False, mem)]
    regs = {r: rng.randrange(256) for r in "abcdefhl"}
    regs.update(sp=rng.randrange(0x10000), pc=rng.randrange(0x10000), ie=rng.random() < 0.5,
                masks=rng.randrange(8))
    for core, _, _ in cores:
        for k, v in regs.items():
            setattr(core, k, v)
    limit = 0
    for k in range(slices):
        limit += rng.choice((1, 2, 5, 17, 40, 200, 900))
        pins = {pin: rng.random() < 0.15 for pin in ("trap", "rst75", "rst65", "rst55")}
        for core, _, _ in cores:
            for pin, level in pins.items():
                core.set_pin(pin, level)
            core.run(limit)
        a, b = (state(*c) for c in cores)
        assert a == b, f"seed {seed}, slice {k}: " + first_difference(a, b)
    return cores


def first_difference(a, b) -> str:
    if a[0] != b[0]:
        return f"state native {a[0]} reference {b[0]}"
    if a[1] != b[1]:
        at = next(i for i in range(len(a[1])) if a[1][i] != b[1][i])
        return f"memory at {at:04X}: native {a[1][at]:02X} reference {b[1][at]:02X}"
    if a[2] != b[2]:
        return f"I/O block native {a[2]} reference {b[2]}"
    k = next((i for i, (x, y) in enumerate(zip(a[3], b[3])) if x != y), min(len(a[3]), len(b[3])))
    return f"access {k}: native {a[3][k:k + 3]} reference {b[3][k:k + 3]}"


@pytest.mark.parametrize("seed", range(60))
def test_random_programs_run_the_same_on_both(seed):
    (native, io, log), _ = paired(seed)
    assert native.icount > 20


def test_the_random_programs_reach_what_the_native_loop_must_leave_to_python():
    # (so that the comparisons above are about something)
    kinds = set()
    fast_io = 0
    for seed in range(20):
        (core, io, log), _ = paired(seed)
        kinds |= {entry[0] for entry in log}
        fast_io += int(io.regs.sum() != 0)
    assert {"r", "w", "in", "out"} <= kinds
    assert fast_io > 5


def single(op, seed, native):
    """One instruction, opcode `op`, from a random state: run() with a limit
    one T-state ahead."""
    rng = random.Random(seed * 256 + op)
    mem = bytearray(random_image(rng, 0))
    pc = rng.randrange(0x10000)
    mem[pc] = op
    core, io, log = board_core(native, bytes(mem))
    for r in "abcdefhl":
        setattr(core, r, rng.randrange(256))
    core.sp, core.pc = rng.randrange(0x10000), pc
    if rng.random() < 0.5:                             # memory operands in the slow pages
        core.h, core.d, core.b = (rng.choice((MMIO, DEVICE, ROM)) for _ in range(3))
    core.run(1)
    return state(core, io, log)


@pytest.mark.parametrize("op", range(256), ids=lambda op: f"{OPS[op].mnemonic.split()[0]}_{op:02X}")
def test_every_opcode_alone_as_the_reference_does_it(op):
    for seed in range(12):
        a, b = single(op, seed, True), single(op, seed, False)
        assert a == b, f"{OPS[op].mnemonic} seed {seed}: " + first_difference(a, b)


def test_the_native_loop_finds_the_references_blocks():
    # The block rule decides where interrupts are looked at: the loop's
    # extent is the reference's compiled block, instruction for instruction.
    rng = random.Random(5)
    mem = bytearray(random_image(rng, 0))
    ref = I8085(mem, native=False)
    import numpy as np
    view = np.frombuffer(mem, np.uint8)
    for _ in range(3000):
        pc = rng.randrange(0x10000)
        blk = ref._compile(pc, N.MAX_BLOCK)
        n, length = N.extent(view, pc, 1 << 40)
        assert (n, length) == (blk.count, blk.length), f"{pc:04X}"
        n1, length1 = N.extent(view, pc, blk.tmax - 1)      # could end past the limit: one instruction
        assert (n1, length1) == (1, OPS[mem[pc]].size)
        assert N.extent(view, pc, blk.tmax) == (n, length)  # ends at the limit at the latest: the block


def test_a_store_into_its_own_block_ends_the_block_there():
    # The DEVICE write raises RST 5.5 in the middle of a block; the store
    # after it patches the NOP ahead into INR A.  The reference's block ends
    # after that store (the patched bytes are fetched again by a new block),
    # and the interrupt is taken at that boundary, before any INR B: the
    # native loop must stop there too, not run on by the old block's count.
    from scara86.tools.asm85 import assemble
    src = """
        EI
        NOP
        MVI A,1
        STA 0D000H
        MVI A,3CH
        STA PATCH
PATCH:  NOP
        INR B
        INR B
        INR B
        HLT
        ORG 2CH
        MOV C,A
        MOV D,B
        HLT
"""
    img = assemble(src).image(size=0x100, base=0)
    mem = bytearray(0x10000)
    mem[:0x100] = img
    results = []
    for native in (True, False):
        core, io, log = board_core(native, bytes(mem))
        core.masks = 0
        core.run(400)
        results.append((core.c, core.d, core.t, core.icount, core.pc, log))
    assert results[0] == results[1]
    assert results[1][:2] == (0x3C, 0)          # taken before the patched INR A or any INR B ran


def test_the_servo_io_registers_stay_in_the_native_loop():
    # LDA C000h / LDA C001h / STA C002h / STA C003h: no access reaches Python,
    # and the I/O block sees what its own read/write would have done.
    prog = bytes([0x3A, 0x00, MMIO, 0x47, 0x3A, 0x01, MMIO, 0x4F,      # LDA ENC_LO; MOV B,A; LDA ENC_HI; MOV C,A
                  0x3E, 0x34, 0x32, 0x02, MMIO, 0x3E, 0x0A, 0x32, 0x03, MMIO, 0x76])   # DAC 0A34h; HLT
    mem = bytearray(0x10000)
    mem[:len(prog)] = prog
    core, io, log = board_core(True, bytes(mem))
    io.set_encoder(0, 0xBEEF)
    calls = []
    real = N.run

    def counted(*a):
        calls.append(1)
        return real(*a)
    N.run = counted
    try:
        core.run(200)
    finally:
        N.run = real
    assert (core.b, core.c) == (0xEF, 0xBE) and io.dac[0] == 0xA34 and core.halted
    assert log == [] and len(calls) == 1
    io.on_dac = lambda axis, code: log.append(("dac", axis, code))
    core.halted, core.pc = False, 0x08                     # the DAC again, now observed: through Python
    core.run(400)
    assert log == [("dac", 0, 0xA34)]


def test_the_servo_loops_interrupts_are_taken_in_the_native_loop():
    # The servo firmware's shape: EI; HLT in a loop, the tick on RST 7.5
    # (its handler re-enables with EI; RET: the RET is EI's shielded
    # instruction), now and then RST 6.5 (the doorbell).  Each tick's latch,
    # the halts, the shields and the acknowledges must stay in the native
    # loop -- no boundary handed back to Python -- and give the reference's
    # run; with an observer on the acknowledges (the probe) they go through
    # Python, the same run again.
    from scara86.tools.asm85 import assemble
    src = """
        LXI SP,4000H
        MVI A,08H
        SIM
LOOP:   EI
        HLT
        JMP LOOP
        ORG 34H
        INR C
        EI
        RET
        ORG 3CH
        INR B
        EI
        RET
"""
    img = assemble(src).image(size=0x100, base=0)
    mem = bytearray(0x10000)
    mem[:0x100] = img

    def run(native, observe):
        core, io, log = board_core(native, bytes(mem))
        acks = []
        if observe:
            core.on_ack = acks.append
        boundaries = []
        real = core._between_blocks
        core._between_blocks = lambda: (boundaries.append(core.t), real())[1]
        limit = 0
        for k in range(300):
            limit += 97
            core.set_pin("rst75", k % 3 == 0)
            core.set_pin("rst65", k % 7 == 3)
            core.run(limit)
        return state(core, io, log), len(boundaries), acks

    (native, python_boundaries, _), (reference, _, _) = run(True, False), run(False, False)
    assert native == reference
    assert native[0]["b"] == 100 and native[0]["c"] > 20        # every tick taken, the doorbells too
    assert native[0]["halted_t"] > 0
    assert python_boundaries == 0
    (observed, python_boundaries, acks), _ = run(True, True), None
    assert observed == reference
    assert python_boundaries > 0 and acks.count("rst75") == 100
