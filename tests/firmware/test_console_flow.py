"""The console link drops no byte: RTS/CTS flow control between the
8251A and the far end (issue 12, item 7)."""
from tests.firmware.test_language import run


def errors(m) -> int:
    return int.from_bytes(m.main.read_symbol("_con_errors", 2), "little")


def test_a_burst_with_ctrl_u_loses_nothing():
    # Each Ctrl-U echoes three characters per one erased, so the firmware
    # falls behind a burst: without flow control the ring overflowed and
    # a line's CR was lost (two lines glued).
    burst = "".join("X" * 60 + "\x15" + f"SIGNAL {k}\r" for k in range(1, 6))
    t, m = run(["EDIT A", burst + "L\rE"])
    assert "A saved: 5 lines" in t
    for k in range(1, 6):
        assert f"  {k}  SIGNAL {k}\n" in t
    assert errors(m) == 0


def test_type_ahead_during_a_run_waits_for_the_prompt():
    t, m = run(["EDIT W", "DELAY 100", "E", "RUN W\rFDIR"])
    head, tail = t.split("RUN W: done", 1)
    assert "W     1 line" in tail and errors(m) == 0
