"""The master clock: exact clock domains, ordered events, the horizon."""
from scara86.emulator.board import CPU8085, CPU8086, PIT_CLK
from scara86.emulator.clock import MASTER_HZ, Clock


def test_every_board_clock_is_a_whole_number_of_ticks():
    assert (CPU8086.ticks, CPU8085.ticks, PIT_CLK.ticks) == (768, 1250, 3072)
    assert MASTER_HZ % 15_000_000 == 0 and MASTER_HZ % 6_144_000 == 0


def test_events_fire_in_time_then_schedule_order():
    c = Clock()
    seen = []
    c.schedule(30, seen.append, "c")
    c.schedule(10, seen.append, "a")
    c.schedule(10, seen.append, "b")
    ev = c.schedule(20, seen.append, "x")
    c.cancel(ev)
    c.fire_due(25)
    assert seen == ["a", "b"] and c.now == 25
    c.fire_due(100)
    assert seen == ["a", "b", "c"]


def test_an_event_sees_its_own_time():
    c = Clock()
    times = []
    c.schedule(500, lambda: times.append(c.now))
    c.fire_due(1000)
    assert times == [500]


def test_scheduling_earlier_pulls_the_horizon_in():
    c = Clock()
    c.horizon = 1000
    c.schedule(400, lambda: None)
    assert c.horizon == 400
    c.schedule(700, lambda: None)
    assert c.horizon == 400
