"""The console fuzzed (tests/firmware/fuzz.py): a fixed-seed sample here;
`make fuzz` runs 10,000 lines (SCARA86_FUZZ_LINES)."""
import os
import random

from tests.firmware import fuzz

LINES = int(os.environ.get("SCARA86_FUZZ_LINES", "600"))


def test_fuzzed_program_lines_are_stored_exactly_when_taken_and_always_answered():
    counts = fuzz.fuzz_editor(random.Random(86), LINES)
    print(f"\neditor fuzz: {counts}")
    assert counts["typed"] == LINES and counts["taken"] > LINES // 10 and counts["refused"] > LINES // 10


def test_fuzzed_monitor_lines_leave_the_store_as_a_replay_of_those_taken():
    counts = fuzz.fuzz_monitor(random.Random(1986), LINES // 2)
    print(f"\nmonitor fuzz: {counts}")
    assert counts["taken"] > 10 and counts["refused"] > 10


def test_the_line_discipline_model():
    assert fuzz.effective(b"AB\x08C\x15XY\x07Z") == "XYZ"
    assert fuzz.effective(b"A" * 73) is None and fuzz.effective(b"A" * 73 + b"\x15OK") == "OK"
    assert fuzz.is_editor_command("e") and fuzz.is_editor_command("TS P") and not fuzz.is_editor_command("TEST")
