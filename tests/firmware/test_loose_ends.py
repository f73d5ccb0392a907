"""Small lies and limits found by trying every command (issue 12, items
6, 8 and 9): each fails on the firmware before its fix."""
import pytest

from tests.firmware.test_language import run


def test_run_counts_past_an_ints_range():
    t, _ = run(["EDIT A", "SETI K = 1", "E", "RUN A, 32770"])
    assert "RUN A: done, 32770 times" in t                  # (an int counter never got there)


@pytest.mark.parametrize("where", ["monitor", "editor"])
def test_a_line_over_72_characters_is_refused_and_nothing_of_it_stored(where):
    long_line = "DELAY 1" + " " * 70 + "00"
    lines = ["EDIT A", long_line, "L", "E"] if where == "editor" else ["LSET" + " " * 70 + "P = 1, 2, 3, 4", "LDIR"]
    t, _ = run(lines)
    assert "? the line is longer than 72 characters: not taken (nothing of it is stored)" in t
    if where == "editor":
        assert "A saved: 0 lines" in t and "DELAY" not in t.split("  1* L")[1]
    else:
        assert "no locations" in t


def test_help_and_question_mark_list_every_monitor_command():
    t, _ = run(["HELP", "?"])
    for name in ("EDIT", "INITIAL", "SPEED", "RUN", "HERE", "TEACH", "LDIR", "LSET", "LLIMIT", "ULIMIT",
                 "LDELETE", "ZERO-RETURN", "FDIR", "FDEL"):
        assert t.count(f"\n  {name} ") == 2, name
    assert "unknown command" not in t


def test_a_limit_value_too_big_is_called_that_not_a_missing_comma():
    t, _ = run(["LLIMIT 1, 999999999", "LLIMIT 1 999"])
    assert "? LLIMIT axis, value: the value is not a number the axis can take" in t
    assert "? LLIMIT axis, value: expected ', value'" in t


def test_one_is_singular():
    t, _ = run(["EDIT A", "SIGNAL 1", "E", "EDIT A", "Q", "FDIR", "RUN A"])
    assert "A saved: 1 line, " in t and "EDIT A: 1 line\n" in t and "A     1 line   " in t
    assert "RUN A: done, 1 time\n" in t and "1 lines" not in t


def test_keywords_are_not_location_names():
    t, _ = run(["LSET TO = 500, 300, 50, 0", "LSET BY = 500, 300, 50, 0", "LDELETE STEP", "LDIR"])
    assert t.count("expected a name, not the keyword") == 3 and "no locations" in t


def test_listing_a_new_program_shows_nothing_old():
    t, _ = run(["EDIT A", "SIGNAL 1", "SIGNAL 2", "Q", "EDIT B", "L 0", "L 1", "L", "Q"])
    after = t.split("EDIT B: new program")[1]
    assert "SIGNAL" not in after and after.count("the program has no lines yet") == 2


def test_gain_numbers_are_checked_when_the_line_is_typed():
    t, _ = run(["EDIT G", "GAIN 1, 200, 5, 50", "GAIN 1, 100, 9, 50", "GAIN 1, 100, 5, 128", "GAIN 1, 100, 5, 50",
                "SETI K = 3", "GAIN 2, K, K, K", "E"])
    assert "kp is 0..127" in t and "ki is 0..8" in t and "kd is 0..127" in t
    assert "G saved: 3 lines" in t


def test_lset_takes_only_what_move_can_reach():
    t, _ = run(["LSET P = 850.99, 0, 50, 0", "LSET Q = 849.99, 0, 50, 0", "LSET R = 601.05, 601.05, 0, 0", "LDIR"])
    assert t.count("? LSET: x, y out of reach") == 2 and "Q     X  849.99" in t and "P " not in t.split("> LDIR")[1]


def test_an_unknown_command_is_named_whole():
    t, _ = run(["EDIT A", "STOP10", "GOTO10", "Q"])
    assert "unknown command STOP10" in t and "unknown command GOTO10" in t
    assert "unknown command STOP\n" not in t
