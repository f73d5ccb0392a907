"""emulator/snapshot.py: what a snapshot finds, keeps and refuses.  (The
whole-run equality, with the arm and a script, is tests/tools/test_snapshot.py.)"""


from scara86.emulator import snapshot
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load, load_servo
from scara86.emulator.symbols import SymbolMap
from scara86.sim.arm import Arm
from tests.conftest import MAIN_ROM


def machine(arm=False):
    return Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)),
                   servo_rom=load_servo(str(MAIN_ROM.with_name("servo.rom"))), arm=Arm() if arm else None)


def test_the_walk_finds_every_device_of_both_boards_and_the_world():
    m = machine(arm=True)
    found = {id(o) for o in snapshot.walk({"machine": m}).values()}
    devices = {**m.main.devices, **m.servo.devices, "bridge": m.bridge, "arm": m.bridge.arm, "cell": m.cell,
               "clock": m.clock, "pendant model": m.pendant, "8253 counter 0": m.main.pit.counters[0]}
    missing = [name for name, dev in devices.items() if id(dev) not in found]
    assert not missing
    state = snapshot._state(m.main.cpu)
    assert "cycles" in state and "_blocks" not in state and not any(callable(v) for v in state.values())


def booted():
    m = machine()
    s = ConsoleSession(m)
    m.run(MASTER_HZ)                                 # (to the prompt: the self-test takes 0.6 s)
    s.type(b"LSET A = 400, 100, 50, 0\r")
    m.run(m.clock.now + MASTER_HZ // 5)
    return m, s


def test_loading_puts_everything_back_in_place_and_the_runs_go_on_alike(tmp_path):
    m, s = booted()
    path = tmp_path / "m.state"
    info = snapshot.save(str(path), m, {"session": s})
    assert info["bytes"] == path.stat().st_size
    m2 = machine()
    s2 = ConsoleSession(m2)
    snapshot.load(str(path), m2, {"session": s2})
    # The buffers Unicorn maps are the same objects, with the saved bytes in them.
    assert m2.main.cpu.buffers["ram"] is m2.main.ram and m2.main.ram == m.main.ram
    assert m2.servo.mem == m.servo.mem and m2.main.nvram.data == m.main.nvram.data
    # A device's pending event is the one in the clock's queue.
    ev = m2.main.pit.counters[0]._event
    assert ev is not None and any(e is ev for e in m2.clock._queue) and ev.fn == m2.main.pit.counters[0]._edge
    for r in ("ax", "bx", "cx", "dx", "sp", "bp", "si", "di", "cs", "ds", "ss", "ip", "flags"):
        assert m2.main.cpu.reg(r) == m.main.cpu.reg(r), r
    for mm, ss in ((m, s), (m2, s2)):
        ss.type(b"FDIR\r")
        mm.run(mm.clock.now + MASTER_HZ // 2)
    assert m2.cycles() == m.cycles() and bytes(s2.out) == bytes(s.out) and m2.main.ram == m.main.ram
    from scara86.tools import icode
    assert [loc["name"] for loc in icode.locations(icode.store_bytes(m2.main))] == ["A"]   # (the LSET before)


def test_a_signal_between_the_boards_pending_in_the_queue_is_delivered_after_loading(tmp_path):
    m, s = booted()
    crossing = next(c for c in m.crossings)
    crossing(True)                                   # scheduled at the sender's time, not yet delivered
    path = tmp_path / "c.state"
    snapshot.save(str(path), m, {"session": s})
    m2 = machine()
    snapshot.load(str(path), m2, {"session": ConsoleSession(m2)})
    k = m.crossings.index(crossing)
    pending = [e for e in m2.clock._queue if not e.cancelled and e.fn == m2.crossings[k].deliver]
    assert len(pending) == 1 and pending[0].args == (True,)


def test_the_header_says_where_and_what(tmp_path):
    m, s = booted()
    path = tmp_path / "h.state"
    snapshot.save(str(path), m, {"session": s})
    head, blob = snapshot.read_header(str(path))
    assert head["tick"] == m.clock.now and head["cycles"] == m.cycles() and head["arm"] is False
    assert head["roots"] == ["machine", "session"] and len(blob) == head["payload_bytes"]
