"""emulator/inject.py: faults named, scheduled in emulated time, carried out
where their parts are, kept by recordings and snapshots."""
import pytest

from scara86.emulator import board as B
from scara86.emulator import snapshot
from scara86.emulator.chips import i8251
from scara86.emulator.chips.nvram import lost_contents
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.inject import KINDS, FaultError, parse
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.script import ScriptError, parse as parse_script
from scara86.sim import stepper as S
from scara86.sim.arm import Arm
from tests.conftest import MAIN_ROM


def machine(arm=True, nvram=None):
    return Machine(load(str(MAIN_ROM)), nvram_path=nvram, servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))),
                   arm=Arm() if arm else None)


@pytest.mark.parametrize("text, says", [
    ("", "which fault"),
    ("encoder-melt J1", "unknown fault 'encoder-melt'"),
    ("encoder-dead", "which part"),
    ("encoder-dead J7", "'J7' is not an axis"),
    ("brake-stuck J1", "only Z has a brake"),
    ("switch-stuck J1 home", "STATE is missing"),
    ("switch-stuck J1 side on", "SWITCH is one of home, lower, upper"),
    ("dac-stuck J1 11", "VOLTS 11 is out of range"),
    ("encoder-noise J1 many", "N 'many' is not a whole number"),
    ("encoder-jump J1 10 for 2", "happens once"),
    ("bitflip 30000", "30000h is no memory"),
    ("bitflip F0000 9", "BIT 9 is out of range"),
    ("amp-fault J1 at", "wants a number of seconds"),
    ("amp-fault J1 at -1", "finite number of seconds"),
    ("amp-fault J1 at 1 2", "the values come before"),
    ("amp-fault J1 at 1 for 0", "lasts no time"),
    ("amp-fault J1 2", "takes no value"),
    ("servo-hung 8086", "the target is 8085"),
    ("console-noise modem", "not a serial line"),
])
def test_a_malformed_fault_says_what_and_where(text, says):
    with pytest.raises(FaultError) as e:
        parse(text, "here:3")
    assert str(e.value).startswith("here:3") and says in str(e.value)


def test_every_kind_reads_back_as_it_was_written():
    for kind in KINDS.values():
        target = {"axis": "J2", "brake": "Z", "address": "01234", "8085": "8085", "cmos": "CMOS",
                  "line": "console"}[kind.target]
        values = " ".join(str(p.choices[0] if p.choices else p.default) for p in kind.params)
        text = f"{kind.name} {target} {values}".strip() + " at 1.5" + ("" if kind.once else " for 2")
        assert parse(text).text == text


def test_a_scripts_fault_line_is_checked_before_the_run():
    with pytest.raises(ScriptError, match=r"s:2: @fault: unknown fault 'nothing'"):
        parse_script(["FDIR", "@fault nothing J1"], "s")
    assert parse_script(["@fault amp-fault J1 at 3"], "s")[0].kind == "fault"


def test_a_fault_begins_and_ends_at_its_times():
    m = machine()
    m.inputs.fault("amp-fault J2 at 0.2 for 0.1")
    m.run(MASTER_HZ // 10)
    assert m.bridge.broken[1, S.F_AMP] == 0
    m.run(MASTER_HZ * 25 // 100)
    assert m.bridge.broken[1, S.F_AMP] == 1 and [f.kind for f in m.inject.standing] == ["amp-fault"]
    m.run(MASTER_HZ * 4 // 10)
    assert m.bridge.broken[1, S.F_AMP] == 0 and not m.inject.standing
    assert [(h["t"], h["event"]) for h in m.inject.history] == [(MASTER_HZ // 5, "begin"),
                                                                 (MASTER_HZ * 3 // 10, "end")]


def test_the_arms_faults_need_the_arm():
    m = machine(arm=False)
    with pytest.raises(FaultError, match="the arm is not simulated"):
        m.inputs.fault("encoder-dead J1")


def test_a_held_servo_cpu_executes_nothing_while_its_time_goes_on():
    m = machine(arm=False)
    m.run(MASTER_HZ // 10)
    n, t = m.servo.core.icount, m.servo.core.t
    m.inputs.fault("servo-hung 8085 for 0.1")
    m.run(m.clock.now + MASTER_HZ // 20)
    assert m.servo.core.icount == n and m.servo.core.t > t
    ticks = bytes(m.servo.read_dpram(B.DPRAM_LAYOUT["DP_TICKS"], 2))
    m.run(m.clock.now + MASTER_HZ // 10)
    assert m.servo.core.icount > n and bytes(m.servo.read_dpram(B.DPRAM_LAYOUT["DP_TICKS"], 2)) != ticks


def test_a_bit_flip_in_ram_and_in_the_eprom_and_the_eprom_flip_kept_by_a_snapshot(tmp_path):
    m = machine(arm=False)
    m.run(MASTER_HZ // 10)
    ram = m.main.read_linear(0x9000, 1)[0]
    rom = m.main.read_linear(0xF0010, 1)[0]
    m.inputs.fault("bitflip 09000 3")
    m.inputs.fault("bitflip F0010 7")
    assert m.main.read_linear(0x9000, 1)[0] == ram ^ 8 and m.main.read_linear(0xF0010, 1)[0] == rom ^ 0x80
    assert m.main.cpu.uc.mem_read(0xF0010, 1)[0] == rom ^ 0x80       # (what the CPU fetches, too)
    path = tmp_path / "m.state"
    snapshot.save(str(path), m)
    m2 = machine(arm=False)
    snapshot.load(str(path), m2)
    assert m2.main.read_linear(0xF0010, 1)[0] == rom ^ 0x80 and m2.main.cpu.uc.mem_read(0xF0010, 1)[0] == rom ^ 0x80


def test_the_battery_line_and_a_dead_battery_loses_the_store(tmp_path):
    path = tmp_path / "cmos.bin"
    m = machine(arm=False, nvram=str(path))
    ppi = m.main.ppi
    assert ppi.pins["C"] & B.PPI_C_BATTERY
    m.inputs.fault("battery-low CMOS for 0.01")
    assert not ppi.pins["C"] & B.PPI_C_BATTERY
    m.run(MASTER_HZ // 50)
    assert ppi.pins["C"] & B.PPI_C_BATTERY
    m.main.nvram.data[:4] = b"KEEP"
    m.inputs.fault("battery-dead CMOS")
    m.power_off()
    assert path.read_bytes() == lost_contents(len(m.main.nvram.data))


def test_noise_on_the_console_line_gives_framing_errors():
    m = machine(arm=False)
    m.run(MASTER_HZ // 2)                                    # (the firmware has set the 8251A up)
    usart = m.main.console
    seen = []
    real = usart._rx_done

    def watch(byte):
        real(byte)
        seen.append(bool(usart.status & i8251.FE))
    usart._rx_done = watch
    m.inputs.fault("console-noise console 100 for 0.1")
    m.run(m.clock.now + MASTER_HZ // 5)
    assert 8 <= len(seen) <= 11 and all(seen)


def test_the_trip_relay_opens_the_chain_and_cuts_the_amplifiers_supply():
    m = machine()
    m.run(MASTER_HZ // 10)
    assert m.main.estop.closed and m.servo.io.powered
    m.main.ppi.write(3, B.PPI_BSR_TRIP)                     # PC0 = 1
    assert not m.main.estop.closed and not m.servo.io.powered and m.main.ppi.read(2) & B.PPI_C_ESTOP == 0
    m.main.ppi.write(3, B.PPI_BSR_TRIP & ~1)
    assert m.main.estop.closed and m.servo.io.powered


def test_a_recording_keeps_the_faults_and_its_replay_is_the_same_run(tmp_path):
    from scara86.emulator.inputs import Replay
    rec = tmp_path / "r.jsonl"
    m = machine()
    m.inputs.fault("encoder-noise J1 20 at 0.1 for 0.2")     # given at power-on, before the recording
    m.inputs.record(str(rec))
    m.run(MASTER_HZ // 20)
    m.inputs.fault("amp-fault J2 for 0.1")
    m.run(MASTER_HZ // 2)
    m.inputs.end()
    r = Replay(str(rec))
    assert [e["spec"] for e in r.events if e["kind"] == "fault"] == ["encoder-noise J1 20 at 0.1 for 0.2",
                                                                     "amp-fault J2 for 0.1"]
    m2 = machine()
    r.run(m2)
    assert m2.cycles() == m.cycles() and m2.inject.history == m.inject.history
    assert m2.servo.io.regs.tolist() == m.servo.io.regs.tolist()
