import pytest


@pytest.fixture
def data_sheet_timing(monkeypatch):
    """The 8086 without its prefetch queue: each instruction its timing
    model's clocks alone, so a test's expected sums are the data sheet's
    (the clock accounting's tests; the queue's own are test_i8086_queue)."""
    from scara86.emulator.cpu.i8086 import I8086
    monkeypatch.setattr(I8086, "prefetch_queue", False)
