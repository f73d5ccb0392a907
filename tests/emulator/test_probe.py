"""The probe: every I/O access and interrupt event of both CPUs, named, in
emulated time order, without changing the run it watches."""
import collections

import pytest

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.probe import SOURCES, Probe, port_label
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM

SERVO_ROM = MAIN_ROM.with_name("servo.rom")


class Collect:
    needs = set(SOURCES) - {"doorbell"}

    def __init__(self):
        self.records = []

    def record(self, rec):
        self.records.append(dict(rec))

    def close(self):
        pass


def machine():
    from scara86.sim.arm import POWER_ON_POSE, Arm
    return Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                   servo_rom=load_servo(str(SERVO_ROM)), arm=Arm(initial=POWER_ON_POSE))


def signature(m):
    return m.cycles(), m.main.cpu.instructions, m.servo.cpu.instructions, m.clock.now, m.main.cpu.busy_cycles


SECONDS = 1.5          # boot, the PING, then ZERO-RETURN under way (the ring streaming)


@pytest.fixture(scope="module")
def run():
    m = machine()
    sink = Collect()
    probe = Probe(m, [sink])
    ConsoleSession(m).run_script(["ZERO-RETURN"], int(SECONDS * MASTER_HZ))
    probe.close()
    return m, sink.records


def test_records_come_in_emulated_time_order_from_both_cpus(run):
    _, recs = run
    ticks = [r["tick"] for r in recs]
    assert ticks == sorted(ticks)
    assert {r["cpu"] for r in recs} == {"i8086", "i8085"}
    assert {r["kind"] for r in recs} == {"io", "mem", "irq", "ack", "eoi", "ret"}
    for r in recs:
        assert r["t_ns"] == r["tick"] * 10**9 // MASTER_HZ
        tpc = B.CPU8086.ticks if r["cpu"] == "i8086" else B.CPU8085.ticks
        if r["kind"] in ("io", "mem"):
            assert r["cycle"] == r["tick"] // tpc, r       # stamped at its instruction's clock


def test_a_reader_finds_each_thing_by_name(run):
    m, recs = run
    names = collections.Counter((r["cpu"], r["kind"], r.get("dev"), r.get("reg") or r.get("line"), r.get("dir"))
                                for r in recs)

    def seen(*key):
        return names[key]
    # console bytes out (the banner) and in (ZERO-RETURN typed)
    assert seen("i8086", "io", "8251A console", "transmit data", "w") > 50
    assert seen("i8086", "io", "8251A console", "receive data", "r") == len("ZERO-RETURN\r")
    # the 8259A: initialised, acknowledges and EOIs of the tick and the console
    assert seen("i8086", "io", "8259A pic", "ICW1", "w") == 1
    ticks = seen("i8086", "ack", None, "IRQ0", None)
    assert ticks >= 140 and ticks - 1 <= seen("i8086", "eoi", None, "IRQ0", None) <= ticks   # the end may cut one
    assert seen("i8086", "ack", None, "IRQ1", None) == len("ZERO-RETURN\r")
    # the doorbell (the boot's PING) and its IRQ3 answer
    assert seen("i8086", "io", "doorbell", "ring", "w") >= 1
    assert seen("i8086", "irq", None, "IRQ3", None) >= 2 and seen("i8086", "ack", None, "IRQ3", None) >= 1
    assert seen("i8085", "irq", None, "RST6.5", None) >= 2             # raised, then dropped by the 8085
    # every servo tick's RST 7.5: raised, acknowledged, returned
    rises = [r for r in recs if r["kind"] == "irq" and r["line"] == "RST7.5" and r["level"]]
    acks = [r for r in recs if r["kind"] == "ack" and r["line"] == "RST7.5"]
    rets = [r for r in recs if r["kind"] == "ret" and r["line"] == "RST7.5"]
    assert len(rises) >= (SECONDS - 0.05) * 500 and abs(len(acks) - len(rises)) <= 1 and abs(len(rets) - len(acks)) <= 1
    assert all(a["vector"] == 0x3C for a in acks)
    # DAC writes, and the setpoint ring's head moved by the 8086
    assert seen("i8085", "mem", "servo I/O J1", "DAC high", "w") >= len(rets) - 1
    heads = [r["value"] for r in recs if r["cpu"] == "i8086" and r.get("reg") == "DP_RHEAD" and r["dir"] == "w"]
    assert len(set(heads)) == B.RING_N
    # the ring entries the head points past were written first, field by field
    assert seen("i8086", "mem", "dual-port RAM", "ring[0] RE_TICKS", "w") >= 1


def test_the_pc_of_an_access_is_its_instruction(run):
    """The 8085's from its block's T-state offsets, the 8086's from Unicorn
    (a memory hook over the dual-port RAM makes IP exact there)."""
    import capstone
    m, recs = run
    rom85 = SERVO_ROM.read_bytes()
    stores = {0x32, 0x22} | set(range(0x70, 0x78)) - {0x76}           # STA, SHLD, MOV M,r
    loads = {0x3A, 0x2A} | {0x46 + 8 * k for k in range(8)} - {0x76}  # LDA, LHLD, MOV r,M
    md = capstone.Cs(capstone.CS_ARCH_X86, capstone.CS_MODE_16)
    rom86 = MAIN_ROM.read_bytes()
    checked = collections.Counter()
    for r in recs:
        if r["kind"] != "mem":
            continue
        if r["cpu"] == "i8085":
            op = rom85[int(r["pc"], 16)]
            assert op in (stores if r["dir"] == "w" else loads | {0x86, 0x96, 0xA6, 0xB6, 0xBE, 0xAE, 0x8E, 0x9E,
                                                                  0x34, 0x35}), (r, hex(op))
        else:
            cs, ip = (int(x, 16) for x in r["pc"].split(":"))
            lin = (cs << 4) + ip                                      # (the image: bank 2 at D0000h, then bank 1)
            off = lin - 0xD0000 if lin < 0xE0000 else 0x10000 + lin - 0xF0000
            ins = next(md.disasm(rom86[off:off + 8], ip))
            assert "ptr" in ins.op_str or ins.mnemonic.startswith(("movs", "stos", "lods")), (r, ins.mnemonic,
                                                                                              ins.op_str)
        checked[r["cpu"]] += 1
    assert checked["i8085"] > 1000 and checked["i8086"] > 100


def test_observing_does_not_change_the_run(run):
    m, _ = run
    bare = machine()
    ConsoleSession(bare).run_script(["ZERO-RETURN"], int(SECONDS * MASTER_HZ))
    assert signature(bare) == signature(m)


def test_the_doorbell_reaches_the_8085_within_one_instruction(run):
    """RST 6.5 rises at the OUT's time -- or, when the OUT ran in a block the
    8086 had held behind the clock (it stops before a block that would run
    past the horizon, and the servo board has run on to there), as the next
    quantum starts: late by less than that block -- and the 8085 has not
    run past the rise by more than the instruction it is in (18 T-states
    at most, a CALL)."""
    m, recs = run
    outs = [r for r in recs if r["kind"] == "io" and r["dev"] == "doorbell"]
    pins = [r for r in recs if r["kind"] == "irq" and r["line"] == "RST6.5" and r["level"]]
    assert outs and len(pins) == len(outs)
    longest = max(blk.static for blk in m.main.cpu._blocks.values()) * B.CPU8086.ticks
    for out, pin in zip(outs, pins):
        assert 0 <= pin["tick"] - out["tick"] < longest
        assert 0 <= pin["cycle"] * B.CPU8085.ticks - pin["tick"] < 18 * B.CPU8085.ticks


def test_every_port_and_dual_port_byte_has_a_name():
    m = machine()
    for bus, ports in ((m.main.bus, B.MAIN_PORTS), (m.servo.bus, B.SERVO_PORTS)):
        for p in ports:
            for off in range(p.count):
                for d in "rw":
                    dev, reg = port_label(bus, p.base + off, d, 0)
                    assert dev != "(nothing)" and reg
    assert port_label(m.main.bus, 0x21, "w", 0)[0] == "8259A pic"
    assert port_label(m.servo.bus, 0x24, "w", 0) == ("8155", "timer low")
    assert port_label(m.main.bus, 0x99, "r", 0) == ("(nothing)", "port 99h")
    assert B.dpram_field(B.DPRAM_LAYOUT["DP_RHEAD"]) == "DP_RHEAD"
    assert B.dpram_field(B.DPRAM_LAYOUT["DP_AXIS"] + 16 + B.DPRAM_AXIS["AX_ACTUAL"] + 1) == "J2 AX_ACTUAL+1"
    assert B.dpram_field(B.DPRAM_LAYOUT["DP_RING"] + 3 * 32 + B.RING_LAYOUT["RE_STEP"] + 4) == "ring[3] RE_STEP Z"
    assert B.dpram_field(B.DPRAM_LAYOUT["DP_TICKS"] + 2).endswith("(unused)")


def test_a_sink_asking_for_an_unknown_source_is_refused():
    class Odd(Collect):
        needs = {"io", "telepathy"}
    with pytest.raises(ValueError, match="telepathy"):
        Probe(machine(), [Odd()])


class Filtered(Collect):
    """A sink with a trace filter: it says what it may keep, as --trace does."""

    def __init__(self, expr):
        from scara86.tools.trace import TraceFilter
        super().__init__()
        self.filter = TraceFilter([expr])
        self.needs = self.filter.needs
        self.may_keep = self.filter.may_keep

    def record(self, rec):
        if self.filter(rec):
            super().record(rec)


@pytest.mark.parametrize("expr", ["cpu=8085 dev=DAC", "cpu=8086 dev=console"])
def test_a_narrow_filter_taps_only_what_it_keeps_and_keeps_the_same_records(run, expr):
    from scara86.emulator.chips import servo_io as SIO
    m = machine()
    sink = Filtered(expr)
    probe = Probe(m, [sink])
    taps = {"main bus": "read" in vars(m.main.bus), "servo bus": "read" in vars(m.servo.bus),
            "pic lines": "set_irq" in vars(m.main.pic), "8155 edges": m.servo.i8155.edges_as_events,
            "dual-port RAM (8086)": m.main.cpu.on_mmio is not None, "8085 pins": "set_pin" in vars(m.servo.core)}
    if expr.startswith("cpu=8085"):
        # the DAC registers' accesses go through the tap; the rest of the
        # I/O block stays with the native loop, and nothing else is tapped
        dac = {(a * SIO.SLOT + r, d) for a in range(len(SIO.AXES)) for r in (SIO.DAC_LO, SIO.DAC_HI) for d in "rw"}
        assert m.servo.io.observed == dac
        assert not any(taps.values()), taps
    else:
        assert taps == {"main bus": True, "servo bus": False, "pic lines": False, "8155 edges": False,
                        "dual-port RAM (8086)": False, "8085 pins": False}
        assert m.servo.io.observed == frozenset()
    ConsoleSession(m).run_script(["ZERO-RETURN"], int(SECONDS * MASTER_HZ))
    probe.close()
    ref, full = run
    assert sink.records == [r for r in full if sink.filter(r)] and sink.records
    assert signature(m) == signature(ref)              # and the run is the same run


def test_a_handlers_return_is_watched_in_the_native_loop_and_found_where_the_reference_finds_it():
    # servo-timing and the VCD need the 8085 handlers' returns: the core
    # watches for the innermost open one's return address and stack
    # itself (I8085.watch_pc), so the native loop runs on; the records are
    # the reference core's, where it looked after every block.
    got = []
    for native in (True, False):
        m = machine()
        m.servo.core.native = native
        sink = Filtered("cpu=8085 kind=ack,ret")
        probe = Probe(m, [sink])
        assert m.servo.core.on_block is None and m.servo.core.on_watch is not None
        ConsoleSession(m).run_script(["ZERO-RETURN"], int(SECONDS * MASTER_HZ))
        probe.close()
        got.append((sink.records, signature(m)))
    (fast, sig_fast), (ref, sig_ref) = got
    rets = [r for r in ref if r["kind"] == "ret"]
    assert len(rets) > 500 and {r["line"] for r in rets} >= {"RST7.5", "RST6.5"}
    assert fast == ref and sig_fast == sig_ref
