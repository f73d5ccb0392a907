"""8155: ports, the 14-bit timer in its four modes, status latch."""
import pytest

from scara86.emulator.board import CPU8085
from scara86.emulator.chips.i8155 import I8155, I8155ModeError
from scara86.emulator.clock import Clock

TPC = CPU8085.ticks


def setup(watched=True):
    """A chip whose TIMER OUT is watched edge by edge (both edges events, as
    for the probe), or not (the falls carried out late)."""
    clock = Clock()
    chip = I8155(clock, TPC)
    chip.watch_edges(watched)
    edges = []
    chip.on_timer_out = lambda lv: edges.append((clock.now // TPC, lv))
    return clock, chip, edges


def load(chip, n, mode):
    chip.write(4, n & 0xFF)
    chip.write(5, (n >> 8) | mode << 6)
    chip.write(0, 0xC0)                       # TM = 11: start


def at(clock, clk):
    clock.fire_due(clk * TPC)
    clock.now = clk * TPC


def test_continuous_pulse_every_6144_clocks_is_the_2ms_tick():
    clock, chip, edges = setup()
    load(chip, 6144, 3)
    at(clock, 6144 * 4 + 10)
    rises = [t for t, lv in edges if lv]
    assert [b - a for a, b in zip(rises, rises[1:])] == [6144] * 3
    falls = [t for t, lv in edges if not lv]
    assert all(r - f == 1 for f, r in zip(falls, rises))     # low for one clock at TC
    assert clock.seconds(6144 * TPC) == pytest.approx(0.002)


def test_continuous_square_wave_halves():
    clock, chip, edges = setup()
    load(chip, 9, 1)
    at(clock, 40)
    assert edges[:4] == [(6, False), (10, True), (15, False), (19, True)]   # high 5, low 4


def test_single_modes_stop_after_terminal_count():
    clock, chip, edges = setup()
    load(chip, 10, 2)                          # single pulse
    at(clock, 100)
    assert edges == [(10, False), (11, True)]
    clock2, chip2, edges2 = setup()
    load(chip2, 10, 0)                         # single square wave
    at(clock2, 100)
    assert edges2 == [(6, False), (11, True)]
    assert chip2.read(0) & 0x40                # TIMER status latched ...
    assert not chip2.read(0) & 0x40            # ... and cleared by the read


def test_stop_immediately_and_after_tc():
    clock, chip, edges = setup()
    load(chip, 100, 3)
    at(clock, 50)
    chip.write(0, 0x40)                        # stop now
    at(clock, 500)
    assert edges == []
    chip.write(0, 0xC0)
    at(clock, 550)
    chip.write(0, 0x80)                        # stop after TC
    at(clock, 1000)
    assert [lv for _, lv in edges] == [False, True]


def test_count_and_mode_read_back():
    clock, chip, _ = setup()
    load(chip, 0x1234, 3)
    at(clock, 0x35)
    lo, hi = chip.read(4), chip.read(5)
    assert hi >> 6 == 3
    assert ((hi & 0x3F) << 8 | lo) == 0x1234 - 0x34


def test_ports_directions_and_port_c():
    clock, chip, _ = setup()
    chip.write(0, 0x0D)                        # A out, B in, C all outputs (ALT 2)
    chip.pins["B"] = 0x5A
    chip.write(1, 0xA5)
    chip.write(3, 0xFF)
    assert chip.read(1) == 0xA5 and chip.read(2) == 0x5A and chip.read(3) == 0x3F


def test_refused_configurations():
    clock, chip, _ = setup()
    with pytest.raises(I8155ModeError, match="strobed"):
        chip.write(0, 0x04)
    chip.write(4, 1)
    chip.write(5, 0)
    with pytest.raises(I8155ModeError, match="minimum of 2"):
        chip.write(0, 0xC0)


@pytest.mark.parametrize("seed", range(8))
def test_unwatched_only_the_rises_are_events_and_every_rise_is_the_same(seed):
    # What TIMER OUT drives (RST 7.5) takes only rising edges: unwatched, a
    # fall is carried out just before its rise (or before a stop or start
    # that sets OUT high), so the rises -- and a stop's rise out of the low
    # half -- come at the watched chip's times, with half the events.
    import random
    runs = []
    for watched in (True, False):
        r = random.Random(seed)
        clock, chip, edges = setup(watched)
        fired = []
        real = chip._edge
        chip._edge = lambda level, tc: (fired.append(clock.now), real(level, tc))[1]
        t = 0
        for _ in range(30):
            what = r.random()
            if what < 0.3:
                load(chip, r.choice((2, 3, 9, 10, 17, 100)), r.randrange(4))
            elif what < 0.4:
                chip.write(0, 0x40)                  # stop now
            elif what < 0.5:
                chip.write(0, 0x80)                  # stop after TC
            elif what < 0.6:
                chip.write(0, 0xC0)                  # start again
            t += r.randrange(1, 60)
            at(clock, t)
        runs.append(([e for e in edges if e[1]], len(fired), chip.out, chip.read(0), chip.current_count()))
    (rises, n_watched, *rest), (lazy_rises, n_lazy, *lazy_rest) = runs
    assert rises == lazy_rises and len(rises) > 5
    assert n_lazy < n_watched
    assert rest[1:] == lazy_rest[1:]


def test_a_stop_in_the_low_half_rises_unwatched_too():
    clock, chip, edges = setup(False)
    load(chip, 100, 1)                         # square wave: low from count 50
    at(clock, 70)
    chip.write(0, 0x40)                        # stop now: OUT goes high
    assert edges == [(70, False), (70, True)]


# --- the rises handed to the 8085 (the board's wiring) -----------------------
HANDED_PROGRAM = """
        LXI SP,4000H
        MVI A,08H
        SIM
LOOP:   MVI C,37
WORK:   MOV A,B
        MOV D,A
        MOV E,D
        ADD E
        MOV H,A
        MOV L,E
        INX H
        DCR C
        JNZ WORK
        EI
        HLT
        JMP LOOP
        ORG 3CH
        INR B
        EI
        RET
"""


def ticking(handed: bool, native: bool, watched: bool = False, mode: int = 3, n: int = 1500):
    """An 8085 running a servo-like loop on the chip's RST 7.5: the chip's
    OUT wired to the core's pin, its rises handed to the core or events."""
    from scara86.emulator.cpu.i8085 import I8085
    from scara86.tools.asm85 import assemble
    clock = Clock()
    chip = I8155(clock, TPC)
    mem = bytearray(0x10000)
    mem[:0x100] = assemble(HANDED_PROGRAM).image(size=0x100, base=0)
    core = I8085(mem, native=native)
    edges = []

    def out(level):
        edges.append((clock.now // TPC, level))
        core.set_pin("rst75", level)
    chip.on_timer_out = out
    if handed:
        chip.announce_rises_to(core)
    chip.watch_edges(watched)
    acks = []
    core.on_ack = lambda which: acks.append((which, core.t))
    load(chip, n, mode)
    fired = []
    real = chip._edge
    chip._edge = lambda level, tc: (fired.append(clock.now), real(level, tc))[1]
    end = 0
    for k in range(60):
        end += 977 + 113 * (k % 7)
        while core.t < end:
            nxt = clock.next_time()
            target = end if nxt is None else min(end, -(-nxt // TPC))
            core.run(target)
            clock.fire_due(max(core.t, target) * TPC)
            clock.now = core.t * TPC
        if k == 40:
            chip.write(0, 0x40)                      # stop now (OUT high: a rise out of the low half)
            chip.write(0, 0xC0)                      # and start again
    return acks, core.b, core.t, core.icount, edges, len(fired), chip.read(0) & 0x40


@pytest.mark.parametrize("mode", (1, 3))
@pytest.mark.parametrize("native", (True, False))
def test_rises_handed_to_the_core_are_taken_where_their_events_would_be(native, mode):
    handed = ticking(True, native, mode=mode)
    events = ticking(False, native, mode=mode)
    assert handed[:4] == events[:4]                  # acknowledges at the same T-states, the same run
    assert handed[1] > 20
    assert handed[5] == 0 and events[5] > 20         # (no event for the handed count)
    assert handed[6] == events[6]                    # the status latch, worked out from the time


@pytest.mark.parametrize("native", (True, False))
def test_a_watched_handed_line_shows_both_edges_at_their_times(native):
    handed = ticking(True, native, watched=True)
    events = ticking(False, native, watched=True)
    assert handed[:4] == events[:4]
    assert handed[4] == events[4] and any(not lv for _, lv in handed[4])
    assert handed[5] == 0
