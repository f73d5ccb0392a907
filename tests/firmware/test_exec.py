"""Execution mode (EXEC and RUN-COM) on the real firmware: loops, calls,
jumps, integers, external I/O, locations, step mode, aborts and errors."""

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM
from scara86.tools import icode


class Session:
    def __init__(self, servo=False):
        self.m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                         servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))) if servo else None)
        self.s = ConsoleSession(self.m)
        self.pulses = {}                    # output bit -> rising edges
        self._last = 0
        self.m.main.ppi.on_output = self._out

    def _out(self, port, value):
        if port == "B":
            for bit in range(8):
                if value & (1 << bit) and not self._last & (1 << bit):
                    self.pulses[bit + 1] = self.pulses.get(bit + 1, 0) + 1
            self._last = value

    def script(self, lines, seconds=60):
        assert self.s.run_script(lines, self.m.clock.now + int(seconds * MASTER_HZ)), self.s.transcript[-300:]
        return self.s.transcript

    def program(self, name, lines):
        return self.script([f"EDIT {name}"] + lines + ["E"])

    def var(self, name):
        store = icode.store_bytes(self.m.main)
        lay = icode.store_layout()
        i = icode.names(store, "vars").index(name)
        e = store[lay["ST_VARS"] + i * lay["VAR_SIZE"]:][:lay["VAR_SIZE"]]
        return int.from_bytes(e[lay["VAR_VALUE"]:lay["VAR_VALUE"] + 2], "little") if e[lay["VAR_SET"]] else None


def test_for_with_step_runs_the_right_number_of_times():
    s = Session()
    s.program("LOOP", ["FOR I = 1 TO 10 STEP 3", "SIGNAL 1", "SIGNAL -1", "NEXT I"])
    t = s.script(["RUN LOOP"])
    assert s.pulses == {1: 4}                 # I = 1, 4, 7, 10
    assert s.var("I") == 10 and "RUN LOOP: done, 1 time" in t


def test_nested_for_loops():
    s = Session()
    s.program("NEST", ["FOR I = 1 TO 3", "FOR J = 2 TO 5", "SIGNAL 2", "SIGNAL -2", "NEXT J", "NEXT I"])
    s.script(["RUN NEST"])
    assert s.pulses == {2: 12}


def test_run_n_times():
    s = Session()
    s.program("ONE", ["SIGNAL 3", "DELAY 2", "SIGNAL -3"])
    t = s.script(["RUN ONE, 3"])
    assert s.pulses == {3: 3} and "RUN ONE: done, 3 times" in t


def test_gosub_nests_and_returns():
    s = Session()
    s.program("SUBS", ["GOSUB 10", "SIGNAL 1", "SIGNAL -1", "STOP",
                       "10 GOSUB 20", "SIGNAL 2", "SIGNAL -2", "RETURN",
                       "20 SIGNAL 3", "SIGNAL -3", "RETURN"])
    seen = []
    s.m.main.ppi.on_output = lambda port, v: port == "B" and v and seen.append(v)
    s.script(["RUN SUBS"])
    assert seen == [0x04, 0x02, 0x01]         # deepest first, then back out


def test_gosub_depth_is_checked_and_errors_name_the_line():
    s = Session()
    s.program("DEEP", ["10 GOSUB 10"])
    t = s.script(["RUN DEEP"])
    assert "? line 1: GOSUB nested deeper than 8" in t and "  1  10 GOSUB 10" in t


def test_jumps_conditions_and_integers():
    s = Session()
    s.program("CALC", ["SETI N = 7", "SETI N = N * 6", "SETI M = N / 5", "SETI K = N - M",
                       "IF K >= 34 THEN 10", "SIGNAL 8", "10 SETI L = 30",
                       "GOTO(I) L", "SIGNAL 7", "30 GOTO(A) 11", "SIGNAL 6", "STOP"])
    s.script(["RUN CALC"])
    assert (s.var("N"), s.var("M"), s.var("K")) == (42, 8, 34)
    assert s.pulses == {6: 1}                 # 8 and 7 were jumped over


def test_ifsig_reads_the_external_inputs():
    s = Session()
    s.program("SENSE", ["10 IFSIG 4 THEN 20", "GOTO 10", "20 SIGNAL 5", "IFSIG -4 THEN 30", "GOTO 20",
                        "30 SIGNAL -5"])
    s.script([])
    s.m.main.ppi.set_input("A", 0x08)         # input 4 on
    s.s.type(b"RUN SENSE\r")
    s.m.run(s.m.clock.now + MASTER_HZ // 10)
    assert s.pulses == {5: 1}
    s.m.main.ppi.set_input("A", 0x00)         # off again: the program ends
    t = s.script([])
    assert "RUN SENSE: done" in t


def test_runtime_errors():
    s = Session()
    s.program("BAD", ["SETI A = B + 1"])
    assert "? line 1: no value yet in variable B" in s.script(["RUN BAD"])
    s.program("BADN", ["NEXT I"])
    assert "? line 1: NEXT without FOR I" in s.script(["RUN BADN"])
    s.program("BADR", ["RETURN"])
    assert "? line 1: RETURN without GOSUB" in s.script(["RUN BADR"])
    s.program("BADD", ["SETI A = 1", "SETI B = A / 0"])
    assert "? line 2: SETI: division by zero" in s.script(["RUN BADD"])
    saved = s.program("BADG", ["GOTO 99"])
    assert "BADG saved: 1 line" in saved and "(no line has label 99: RUN stops at a jump to it)" in saved
    assert "? line 1: that label is on no line of the program" in s.script(["RUN BADG"])
    assert "no line has label" not in s.program("GOODG", ["99 SIGNAL 1", "GOTO 99"]).split("GOODG saved")[1]
    assert "? RUN: no program NOPE" in s.script(["RUN NOPE"])


def test_motion_without_the_servo_board_is_refused():
    s = Session()
    s.program("MV", ["SIGNAL 1", "MOVE PICK"])
    t = s.script(["LSET PICK = 400, 0, 0, 0", "RUN MV"])
    assert "? line 2: MOVE: the arm is not homed (ZERO-RETURN first)" in t
    assert "ZERO-RETURN: no servo board" in s.script(["ZERO-RETURN"])


def test_step_mode_waits_for_return_and_esc_stops():
    s = Session()
    s.program("STEP", ["SIGNAL 1", "SIGNAL 2", "SIGNAL 3"])
    t = s.script(["RUN STEP, S"])
    assert t.endswith("RUN STEP: one line a RETURN, ESC stops\n  1  SIGNAL 1\n") and s.pulses == {}   # shown, waiting
    t = s.script([""])
    assert s.pulses == {1: 1} and t.endswith("  2  SIGNAL 2\n")
    s.s.type(b"\x1b")
    t = s.script([])
    assert "RUN STEP aborted at line 2" in t and s.pulses == {1: 1}


def test_ctrl_c_aborts_a_delay():
    s = Session()
    s.program("WAIT", ["SIGNAL 1", "DELAY 30000", "SIGNAL 2"])
    s.script([])
    s.s.type(b"RUN WAIT\r")
    s.m.run(s.m.clock.now + MASTER_HZ // 5)
    s.s.type(b"\x03")
    t = s.script([], seconds=5)
    assert "RUN WAIT: running, ESC stops\n" in t                  # (said before the long work)
    assert "RUN WAIT aborted at line 2" in t and s.pulses == {1: 1}
    assert s.m.clock.now < 30 * MASTER_HZ        # did not sit out the 300 s


def test_pause_waits_for_return():
    s = Session()
    s.program("PAU", ["PAUSE", "SIGNAL 1"])
    t = s.script(["RUN PAU"])
    assert "PAUSE at line 1: RETURN goes on" in t and s.pulses == {}
    s.script([""])
    assert s.pulses == {1: 1}


def test_locations_set_and_shift():
    s = Session()
    s.program("LOC", ["SET PLACE = PICK", "SHIFT PLACE BY 500, -250, 100"])
    t = s.script(["LSET PICK = 400, 100, 20, 0", "RUN LOC", "LDIR"])
    assert "PLACE X  450.00 mm  Y   75.00 mm  Z   30.00 mm  R    0.00 deg" in t
    s.program("FAR", ["SHIFT PICK BY 5000, 0, 0"])
    assert "? line 1: SHIFT would take it out of the workspace: PICK" in s.script(["RUN FAR"])


def test_gain_goes_to_the_servo_board_and_the_gripper_valve_follows():
    s = Session(servo=True)
    s.program("GRIP", ["GAIN 2, 40, 6, 90", "CLOSEI", "DELAY 2"])
    s.program("LET", ["OPENI", "DELAY 2"])
    valve = s.m.servo.io.amp                  # the servo I/O block: slot 4 is the gripper's valve
    assert valve[4] & 1 == 0
    s.script(["RUN GRIP"])
    block = B.DPRAM_LAYOUT["DP_AXIS"] + B.DPRAM_AXIS["AX_SIZE"] * 1
    dp = s.m.servo.dpram
    assert (dp[block + B.DPRAM_AXIS["AX_KP"]], dp[block + B.DPRAM_AXIS["AX_KI"]],
            dp[block + B.DPRAM_AXIS["AX_KD"]]) == (40, 6, 90)
    assert valve[4] & 1 == 1                   # closed, by the 8085 ...
    s.script(["RUN LET"])
    assert valve[4] & 1 == 0                   # ... and open again


def test_run_refuses_a_for_whose_operands_have_no_value_before_the_first_line():
    """The paper: FOR's operands must have a value before the program runs.
    RUN checks every FOR first: nothing runs (SIGNAL 1 stays off), and the
    refusal names the line and the variable; a value from the monitor's
    store or from an earlier SETI (or FOR) is enough."""
    s = Session()
    s.program("F", ["SIGNAL 1", "FOR I = 1 TO K", "NEXT I"])
    t = s.script(["RUN F"])
    assert "? line 2: FOR: no value before the program runs: K" in t
    assert s.pulses == {}
    s.program("G", ["SETI N = 2", "FOR I = 1 TO N STEP N", "SIGNAL 2", "SIGNAL -2", "NEXT I"])
    t = s.script(["RUN G"])
    assert "RUN G: done" in t and s.pulses == {2: 1}
    s.program("H", ["FOR J = 1 TO 3", "FOR I = 1 TO J", "NEXT I", "NEXT J", "SIGNAL 3"])
    assert "RUN H: done" in s.script(["RUN H"]) and s.pulses[3] == 1      # a FOR's own variable counts
