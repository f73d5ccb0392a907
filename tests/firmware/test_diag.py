"""DIAG (firmware/main/diag.c, diag_test.c; the servo ROM's monitors): the
controller finds a part broken on purpose, stops the arm, says which part,
logs it in the CMOS store -- and says nothing when nothing is broken."""
import pytest

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from scara86.sim.arm import POWER_ON_POSE, Arm
from scara86.tools.elog import entries
from scara86.tools.icode import store_layout
from tests.conftest import MAIN_ROM

SERVO_ROM = MAIN_ROM.with_name("servo.rom")
LAY = store_layout()


def machine(nvram=None, arm=True):
    return Machine(load(str(MAIN_ROM)), nvram_path=nvram, symbols=SymbolMap.beside(str(MAIN_ROM)),
                   servo_rom=load_servo(str(SERVO_ROM)), arm=Arm(initial=POWER_ON_POSE) if arm else None)


def run(m, lines, seconds, faults=()):
    s = ConsoleSession(m)
    for f in faults:
        m.inputs.fault(f)
    s.run_script(lines, int(seconds * MASTER_HZ))
    m.run(int(seconds * MASTER_HZ))                  # (on to the end, the script done)
    return s.transcript


def test_the_self_test_passes_at_power_on_in_well_under_a_second():
    m = machine(arm=False)
    text = run(m, [], 2.0)
    line = next(ln for ln in text.split("\n") if ln.startswith("Self-test:"))
    assert line.startswith("Self-test: passed (EPROMs, RAM, CMOS store and battery, chips, servo board, amplifiers), ")
    ms = int(line.rsplit(", ", 1)[1].split()[0])
    assert 300 <= ms <= 1000
    assert m.pendant.rows == ["SELF-TEST PASSED", f"{ms} ms".ljust(16)]     # (and on the pendant)


def test_an_eprom_bit_flipped_is_found_at_power_on_and_keeps_the_arm_stopped():
    m = machine()
    text = run(m, ["ZERO-RETURN"], 3.0, faults=["bitflip DF000 5"])      # (bank 2's erased end: no code)
    assert "EPROM bank 2 (D0000h): checksum E0h, not 00h: FAILED (the arm stays stopped)" in text
    assert "Self-test: 1 finding" in text and m.pendant.rows == ["SELF-TEST FAILED", "EPROM bank 2    "]
    assert "? the EPROM failed its checksum: the arm stays stopped until power-off" in text
    assert m.main.estop.tripped and not m.servo.io.powered        # the trip relay, the amplifiers' supply
    log = entries(bytes(m.main.nvram.data))["entries"]
    assert [(e["part"], e["fault"]) for e in log] == [("EPROM bank 2", "EPROM checksum error")]


def test_a_low_battery_is_said_once_and_logged():
    m = machine(arm=False)
    text = run(m, ["ELOG"], 3.0, faults=["battery-low CMOS"])
    assert "  CMOS battery: LOW: replace it before the store is lost" in text
    assert text.count("battery") == 2                            # (the self-test's line and the log's)
    assert "J" not in text.split("Fault log:")[1].split("\n", 3)[2] and "CMOS battery low" in text


@pytest.fixture(scope="module")
def homed():
    """A machine homed (ZERO-RETURN), standing under control."""
    m = machine()
    s = ConsoleSession(m)
    s.run_script(["ZERO-RETURN"], 20 * MASTER_HZ)
    assert "ZERO-RETURN: all axes homed" in s.transcript
    from scara86.emulator import snapshot
    import tempfile
    import os
    fd, path = tempfile.mkstemp(suffix=".state")
    os.close(fd)
    snapshot.save(path, m, {"session": s})
    yield path
    os.remove(path)


def resumed(path):
    from scara86.emulator import snapshot
    m = machine()
    s = ConsoleSession(m)
    snapshot.load(path, m, {"session": s})
    return m, s


@pytest.mark.parametrize("fault, told", [
    ("amp-fault J2", "servo fault on J2: amplifier fault; amplifiers off"),
    ("encoder-jump J1 3000", "servo fault on J1: encoder counts implausible; amplifiers off"),
    ("brake-stuck Z", "servo fault on Z:"),
    ("servo-hung 8085", "servo board not answering (its heartbeat stopped); amplifiers off"),
    ("switch-stuck J2 upper on", "servo fault on J2: limit switch; amplifiers off"),
])
def test_a_fault_in_a_move_stops_it_and_names_the_part(homed, fault, told):
    m, s = resumed(homed)
    at = m.clock.now / MASTER_HZ + 0.3
    m.inputs.fault(f"{fault} at {at:.3f}")
    s.run_script(["LSET A = 500, 100, 150, 30", "EDIT M", "MOVE A", "E", "RUN M", "ELOG"],
                 m.clock.now + 8 * MASTER_HZ)
    text = s.transcript
    assert f"? line 1: {told}" in text, text[-600:]
    after = text.split("Fault log:")[1]
    assert "M      1" in after                                   # the program and its line
    regs = m.servo.io.regs
    from scara86.emulator.native import ROW_AMP
    assert not m.servo.io.powered or all(not regs[ROW_AMP, i] & B.AMP_ON for i in range(B.NAXES))


def test_the_fault_log_is_kept_across_power_off(tmp_path):
    store = tmp_path / "cmos.bin"
    m = machine(nvram=str(store), arm=False)
    run(m, [], 3.0, faults=["servo-hung 8085 at 2.0"])
    m.power_off()
    m2 = machine(nvram=str(store), arm=False)
    text = run(m2, ["ELOG"], 3.0)
    assert "Fault log: 1 fault (this is power-on 2)" in text
    assert "  1  01 " in text and "servo board not answering" in text
    m2.power_off()


def test_a_damaged_log_header_is_read_as_the_firmware_makes_it_again(tmp_path):
    """The host's reader (scara86 elog) and the firmware's next power-on
    agree on a log whose header no longer adds up: the whole entries."""
    store = tmp_path / "cmos.bin"
    m = machine(nvram=str(store), arm=False)
    run(m, [], 3.0, faults=["servo-hung 8085 at 2.0"])
    m.power_off()
    data = bytearray(store.read_bytes())
    head = LAY["ST_LOG"]
    data[head:head + LAY["ELOG_HEAD"]] = bytes([0xFF]) * LAY["ELOG_HEAD"]     # count 255, next 255, no check
    store.write_bytes(bytes(data))
    log = entries(bytes(data))
    assert log["header_damaged"] and log["boots"] is None
    assert [e["fault"] for e in log["entries"]] == ["servo board not answering (its heartbeat stopped)"]
    m2 = machine(nvram=str(store), arm=False)
    text = run(m2, ["ELOG"], 3.0)
    assert "Fault log: its header was damaged; made again from the entries" in text
    assert "Fault log: 1 fault" in text and "servo board not answering" in text
    m2.power_off()


def test_a_dead_battery_loses_the_store_at_power_off_and_the_next_power_on_says_so(tmp_path):
    store = tmp_path / "cmos.bin"
    m = machine(nvram=str(store), arm=False)
    run(m, ["LSET A = 400, 100, 50, 0"], 3.0, faults=["battery-dead CMOS"])
    m.power_off()
    m2 = machine(nvram=str(store), arm=False)
    m2.main.nvram.set_battery("low")                              # (the same battery, still dead)
    text = run(m2, ["Y", "ELOG", "LDIR"], 4.0)
    assert "CMOS store: lost (the battery is low); format it, erasing everything? (Y/N)" in text
    assert "  CMOS store: LOST at power-off: what it held is gone" in text          # (the self-test's item)
    assert m2.pendant.rows[0] == "SELF-TEST FAILED" and m2.pendant.rows[1].startswith("CMOS store")
    assert "CMOS store lost (battery)" in text.split("Fault log:")[1]
    m2.power_off()


def test_noise_on_the_console_line_is_said_and_its_characters_dropped():
    m = machine(arm=False)
    text = run(m, ["@wait 1.5", "@fault console-noise console 40 for 0.5", "@wait 1", "ELOG"], 5.0)
    assert "! console line noise (framing errors)" in text
    assert int.from_bytes(m.main.read_symbol("_con_errors", 2), "little") >= 10
