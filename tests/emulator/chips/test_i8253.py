"""8253: modes 0-5, read/write order, latch, on the board's 1.25 MHz clock."""
from scara86.emulator.board import PIT_CLK
from scara86.emulator.chips.i8253 import I8253
from scara86.emulator.clock import Clock

TPC = PIT_CLK.ticks          # master ticks per 8253 clock


def setup():
    clock = Clock()
    return clock, I8253(clock, TPC)


def at(clock, clk):
    clock.fire_due(clk * TPC)
    clock.now = clk * TPC


def test_clock_is_1_25_mhz():
    assert PIT_CLK.hz == 1_250_000


def test_mode0_out_rises_n_plus_one_clocks_after_write():
    clock, pit = setup()
    edges = []
    c = pit.counters[0]
    c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
    pit.write(3, 0x30)               # ch0, LSB+MSB, mode 0
    assert c.out is False
    pit.write(0, 10)
    pit.write(0, 0)
    at(clock, 10)
    assert not c.out_level()
    at(clock, 11)
    assert c.out_level()
    assert edges == [(0, False), (11, True)]     # low at the mode write, high at terminal count
    at(clock, 50)
    assert edges == [(0, False), (11, True)]     # mode 0 does not repeat


def test_mode2_rate_generator_period_and_pulse():
    clock, pit = setup()
    edges = []
    c = pit.counters[0]
    c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
    pit.write(3, 0x34)               # mode 2
    pit.write(0, 100)
    pit.write(0, 0)
    at(clock, 1000)
    lows = [t for t, lv in edges if not lv]
    highs = [t for t, lv in edges if lv]
    assert lows[:3] == [100, 200, 300]          # low for one clock at count 1 ...
    assert highs[:3] == [101, 201, 301]         # ... high again at the reload
    assert len(lows) == 10


def test_mode2_tick_of_the_board_is_10ms():
    clock, pit = setup()
    rises = []
    c = pit.counters[0]
    c.on_out = lambda lv: lv and rises.append(clock.now)
    pit.write(3, 0x34)
    pit.write(0, 12500 & 0xFF)
    pit.write(0, 12500 >> 8)
    at(clock, 12500 * 5 + 10)
    periods = {b - a for a, b in zip(rises, rises[1:])}
    assert periods == {12500 * TPC}
    assert clock.seconds(12500 * TPC) == 0.01


def test_mode3_square_wave_duty():
    clock, pit = setup()
    edges = []
    c = pit.counters[1]
    c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
    pit.write(3, 0x76)               # ch1, mode 3
    pit.write(1, 10)
    pit.write(1, 0)
    at(clock, 61)
    assert edges[:4] == [(6, False), (11, True), (16, False), (21, True)]
    assert c.period_ticks() == 10 * TPC


def test_mode3_odd_count_high_longer():
    clock, pit = setup()
    edges = []
    c = pit.counters[2]
    c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
    pit.write(3, 0xB6)
    pit.write(2, 7)
    pit.write(2, 0)
    at(clock, 30)
    assert edges[:2] == [(5, False), (8, True)]   # high 4, low 3


def test_mode4_software_strobe():
    clock, pit = setup()
    edges = []
    c = pit.counters[0]
    c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
    pit.write(3, 0x38)               # mode 4
    pit.write(0, 5)
    pit.write(0, 0)
    at(clock, 20)
    assert edges == [(6, False), (7, True)]


def test_mode1_and_mode5_wait_for_gate():
    clock, pit = setup()
    c = pit.counters[0]
    edges = []
    c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
    pit.write(3, 0x32)               # mode 1
    pit.write(0, 4)
    pit.write(0, 0)
    at(clock, 10)
    assert edges == []
    c.trigger_gate()
    at(clock, 30)
    assert edges == [(10, False), (15, True)]
    pit.write(3, 0x3A)               # mode 5
    pit.write(0, 3)
    pit.write(0, 0)
    edges.clear()
    c.trigger_gate()
    at(clock, 50)
    assert edges == [(34, False), (35, True)]


def test_counter_reads_lsb_then_msb_and_latch_freezes():
    clock, pit = setup()
    pit.write(3, 0x30)
    pit.write(0, 0x34)
    pit.write(0, 0x12)               # 0x1234
    at(clock, 0x35)                  # 0x34 clocks of counting after the load clock
    lo, hi = pit.read(0), pit.read(0)
    assert (hi << 8 | lo) == 0x1234 - 0x34
    pit.write(3, 0x00)               # latch ch0 at clock 0x35
    at(clock, 0x135)
    lo = pit.read(0)
    at(clock, 0x235)
    hi = pit.read(0)
    assert (hi << 8 | lo) == 0x1234 - 0x34      # both bytes from the latch
    lo, hi = pit.read(0), pit.read(0)           # the latch is released: live again
    assert (hi << 8 | lo) == 0x1234 - 0x234


def test_lsb_only_and_msb_only_access():
    clock, pit = setup()
    pit.write(3, 0x10)               # LSB only, mode 0
    pit.write(0, 50)
    at(clock, 11)
    assert pit.read(0) == 40
    pit.write(3, 0x20)               # MSB only
    pit.write(0, 0x02)               # count 0x200
    at(clock, 12 + 0x100)
    assert pit.read(0) == 0x01


def test_bcd_counting():
    clock, pit = setup()
    pit.write(3, 0x31)               # mode 0, BCD
    pit.write(0, 0x00)
    pit.write(0, 0x10)               # 1000 decimal
    at(clock, 1 + 1)
    lo, hi = pit.read(0), pit.read(0)
    assert (hi << 8 | lo) == 0x0999


def test_new_count_in_mode2_waits_for_reload():
    clock, pit = setup()
    rises = []
    c = pit.counters[0]
    c.on_out = lambda lv: lv and rises.append(clock.now // TPC)
    pit.write(3, 0x34)
    pit.write(0, 100)
    pit.write(0, 0)
    at(clock, 150)
    pit.write(0, 50)
    pit.write(0, 0)
    at(clock, 400)
    assert rises[0] == 101
    assert rises[1] - 201 in (0, 50)  # the period under way was not cut short


import pytest  # noqa: E402


@pytest.mark.parametrize("seed", range(10))
def test_late_falls_give_every_edge_at_its_time_with_fewer_events(seed):
    # OUT driving only rising-edge inputs (the edge-triggered 8259A): a fall
    # is carried out just before the rise after it, or before a command,
    # with the clock at the fall's own time -- so whoever watches the pin
    # sees the same edges at the same times, from half the events.
    import random
    runs = []
    for late in (False, True):
        rng = random.Random(seed)
        clock, pit = setup()
        c = pit.counters[0]
        edges = []
        c.on_out = lambda lv: edges.append((clock.now // TPC, lv))
        c.late_falls = (lambda: True) if late else None
        fired = []
        real = c._edge
        c._edge = lambda: (fired.append(clock.now), real())[1]
        t = 0
        for _ in range(40):
            what = rng.random()
            if what < 0.25:
                pit.write(3, 0x30 | rng.choice((0, 1, 2, 3, 4, 5)) << 1)    # ch0, LSB+MSB, a mode
                n = rng.choice((3, 7, 10, 25, 60))
                pit.write(0, n)
                pit.write(0, 0)
            elif what < 0.35:
                pit.write(0, rng.choice((4, 9, 30)))                        # a new count's LSB ...
                pit.write(0, 0)                                             # ... and MSB
            elif what < 0.4:
                c.trigger_gate()
            t += rng.randrange(1, 90)
            at(clock, t)
        c.settle()                                  # (the run's end: a fall due by now, carried out)
        runs.append((edges, len(fired), c.value(), c.out_level()))
    (exact, n_exact, *rest), (late, n_late, *late_rest) = runs
    assert exact == late and len(exact) > 10
    assert n_late < n_exact
    assert rest == late_rest
