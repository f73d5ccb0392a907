"""The bus interface unit on its own: the queue, the fetches and the EU's
bus cycles competing for the bus (the figures against silicon are
test_timing8086's)."""
from scara86.emulator.cpu.biu8086 import BIU, CLOCKS, FIRST, FLUSH, NEXT, QUEUE_BYTES, READ, SUSPEND


def plain(length, work):
    """A register instruction: its later bytes, then its own clocks."""
    return [(NEXT, None)] * (length - 1) + ([(CLOCKS, work)] if work else [])


def test_a_full_queue_costs_only_the_programs_clocks():
    for length in (1, 2, 3, 4):
        for work in (0, 1, 5):
            for ip_odd in (False, True):
                assert BIU.full(ip_odd).execute(plain(length, work)) == length + work


def test_the_queue_never_holds_more_than_six_bytes():
    b = BIU.full(False)
    for _ in range(20):
        b.execute(plain(1, 20))              # long instructions: the BIU fills up
        assert b.q + (2 if b.bus == "code" else 0) <= QUEUE_BYTES


def test_a_run_of_long_instructions_waits_for_the_bus():
    # Ten 4-byte instructions of 4 clocks after a jump: the bus brings two
    # bytes every four clocks, so they take about twice their own clocks.
    b = BIU.flushed()
    total = sum(b.execute(plain(4, 0)) for _ in range(10))
    assert total >= 2 * 40 - 8
    full = BIU.full(False)
    assert full.execute(plain(4, 0)) == 4      # (from a full queue: none of that)


def test_a_read_waits_for_a_fetch_on_the_bus():
    # The same read from a full queue (the BIU idle) and just as a fetch
    # started (one byte read from five: the fetch goes 2 clocks later).
    read = [(CLOCKS, 2), (READ, 1), (CLOCKS, 1)]
    idle = BIU.full(False).execute(read)
    busy = BIU.full(True).execute(read)
    assert busy > idle


def test_a_word_at_an_odd_address_is_two_bus_cycles():
    one = BIU.full(False).execute([(CLOCKS, 2), (READ, 1)])
    two = BIU.full(False).execute([(CLOCKS, 2), (READ, 2)])
    assert two - one == 4


def test_a_jump_waits_for_its_targets_first_byte():
    jump = [(NEXT, None), (SUSPEND, None), (FLUSH, False), (CLOCKS, 1)]
    clocks = BIU.full(False).execute(jump)
    # its two bytes, then the target's address cycle (3 clocks) and fetch
    # (T1..T4): its first byte is read the clock after T4
    assert clocks >= 2 + 3 + 4
    after = BIU.flushed(False)
    assert 0 < after.q <= 2


def test_an_odd_target_is_fetched_a_byte_first():
    even, odd = BIU.flushed(False), BIU.flushed(True)
    assert (even.q, odd.q) == (2, 1)


def test_the_state_carries_from_one_instruction_to_the_next():
    b = BIU.flushed()
    first = b.execute(plain(4, 0))
    second = b.execute(plain(4, 0))
    assert second > BIU.full(False).execute(plain(4, 0))   # the queue was drained by the first
    assert first >= 4


def test_the_same_program_gives_the_same_clocks():
    prog = [(CLOCKS, 1), (FIRST, None), (NEXT, None), (CLOCKS, 3), (READ, 2), (CLOCKS, 2)]
    assert len({BIU.full(True).execute(prog) for _ in range(5)}) == 1
