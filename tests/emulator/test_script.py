"""Script directives: parsed with errors that name the line."""
import pytest

from scara86.emulator.script import ScriptError, parse


def test_lines_and_directives():
    steps = parse(["ZERO-RETURN", "@input 3 on at 2.5", "@estop off", "@wait 0.5", "@expect RUN X: done",
                   "@# a comment", "", "RUN X"])
    kinds = [(s.kind, s.line) for s in steps]
    assert kinds == [("type", 1), ("input", 2), ("estop", 3), ("wait", 4), ("expect", 5), ("type", 7), ("type", 8)]
    assert (steps[1].number, steps[1].on, steps[1].at) == (3, True, 2.5)
    assert (steps[2].on, steps[2].at) == (False, None)
    assert steps[3].seconds == 0.5 and steps[4].text == "RUN X: done"


@pytest.mark.parametrize("line, says", [
    ("@input 9 on", "N is an external input, 1..8"),
    ("@input 2 maybe", "expected on or off"),
    ("@input 2 on at", "only 'at T'"),
    ("@estop on at -1", "0 or more"),
    ("@estop on at soon", "'soon' is not a number"),
    ("@wait", "one number"),
    ("@wait inf", "finite"),
    ("@expect", "the text the console must show"),
    ("@teleport 3", "unknown directive @teleport"),
    ("@pendant", "which key"),
    ("@pendant JUMP", "the pendant has no key 'JUMP'"),
    ("@pendant RECORD hold 2", "only the jog keys"),
    ("@pendant + hold", "only 'hold S'"),
    ("@pendant + hold -1", "0 or more"),
    ("@part soon", "only 'at T'"),
])
def test_a_malformed_directive_names_its_line(line, says):
    with pytest.raises(ScriptError, match=f"s.txt:2: .*{says}".replace("(", r"\(").replace(")", r"\)")):
        parse(["ZERO-RETURN", line], "s.txt")


def test_pendant_and_part_directives():
    steps = parse(["@pendant + hold 1.5", "@pendant record", "@pendant 3", "@part", "@part at 4"])
    assert [(st.kind, st.key, st.seconds) for st in steps[:3]] == [
        ("pendant", "+", 1.5), ("pendant", "RECORD", 0.0), ("pendant", "3", 0.0)]
    assert [(st.kind, st.at) for st in steps[3:]] == [("part", None), ("part", 4.0)]


def test_script_files_split_only_at_line_feeds():
    from scara86.emulator.script import script_lines
    assert script_lines("A\x0bB\x0cC\r\nD\x1c\x85E\n") == ["A\x0bB\x0cC", "D\x1c\x85E"]
    assert script_lines("X\n\nY") == ["X", "", "Y"]
