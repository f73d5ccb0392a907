"""Hostile state files: every way a file could try to name code, write
where it should not, lie in its header, bomb the inflater or put values
into the machine that do not fit.  Each is refused with one line that says
what and where; the machine it was loaded into is left as it was, nothing
is run and nothing is written (issue 27)."""
import copy
import hashlib
import json
import os
import pickle
import zlib

import pytest

from scara86.emulator import script as _script  # noqa: F401  (its Step is a value class a state may hold)
from scara86.emulator import snapshot
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from tests.emulator.test_snapshot import booted, machine

MARK = "/tmp/scara86-hostile-ran"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A real snapshot of a booted machine: (header, document, binary area)."""
    m, s = booted()
    path = tmp_path_factory.mktemp("hostile") / "good.state"
    snapshot.save(str(path), m, {"session": s})
    head, blob = snapshot.read_header(str(path))
    doc, area = snapshot._inflate(str(path), head, blob)
    return head, doc, area


def write(path, head, doc=None, area=b"", payload=None, fix=True):
    """A state file from its parts; the header's sizes and checksum made to
    fit (as a hostile author would) unless `fix` is False."""
    head = dict(head)
    if payload is None:
        text = doc if isinstance(doc, bytes) else json.dumps(doc).encode()
        inflated = text + area
        payload = zlib.compress(inflated)
        if fix:
            head.update(doc_bytes=len(text), state_bytes=len(inflated))
    if fix:
        head.update(payload_bytes=len(payload), payload_sha256=hashlib.sha256(payload).hexdigest())
    line = head if isinstance(head, bytes) else json.dumps(head).encode()
    path.write_bytes(line + b"\n" + payload)
    return path


def fingerprint(m, s):
    return (bytes(m.main.ram), bytes(m.servo.mem), bytes(m.main.nvram.data), m.cycles(), m.clock.now,
            [m.main.cpu.reg(r) for r in ("ax", "sp", "ip", "cs", "flags")], m.servo.core.pc, bytes(s.out),
            len(m.clock._queue))


def refuse(path, match, nvram=None):
    """Loading `path` is refused with one line matching `match`, and
    changes nothing in the machine it was loaded into."""
    if os.path.exists(MARK):
        os.remove(MARK)
    m = machine()
    s = ConsoleSession(m)
    before = fingerprint(m, s)
    with pytest.raises(snapshot.SnapshotError, match=match) as e:
        snapshot.load(str(path), m, {"session": s})
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg, msg
    assert fingerprint(m, s) == before
    assert not os.path.exists(MARK)
    return msg


def mutate(saved, edit):
    head, doc, area = saved
    doc = copy.deepcopy(doc)
    area = edit(doc, area) or area
    return head, doc, area


def obj(doc, path):
    return doc["objects"][path]["state"]


# --- pickles and the old format's persistent-ID tricks -----------------------
class _Evil:
    def __reduce__(self):
        return (os.system, (f"touch {MARK}",))


def test_a_pickle_as_the_payload_is_not_a_document(saved, tmp_path):
    head = saved[0]
    for k, payload in enumerate((pickle.dumps(_Evil()), pickle.dumps(os.system), pickle.dumps({"objects": {}}))):
        refuse(write(tmp_path / f"p{k}.state", head, payload), "not a state document")


@pytest.mark.parametrize("pid", [("func", "emulator.snapshot", "os.system"),
                                 ("method", "machine.main.nvram", "_write"),
                                 ("obj", "machine.main.nvram")])
def test_the_old_pickle_format_and_its_persistent_ids_are_not_read(saved, tmp_path, pid):
    class P(pickle.Pickler):
        def persistent_id(self, o):
            return pid if o is _Evil else None
    import io
    buf = io.BytesIO()
    P(buf, protocol=4).dump({"objects": {"machine.main.nvram": {"path": "/tmp/x"}}, "x": _Evil})
    blob = zlib.compress(buf.getvalue())
    head = {**saved[0], "format": "scara86-state-2"}
    refuse(write(tmp_path / "old.state", head, payload=blob), "older format 'scara86-state-2'")


# --- code named in the document ---------------------------------------------
def test_an_event_calling_a_method_no_class_declares_is_refused(saved, tmp_path):
    for k, (to, call) in enumerate((("machine.main.nvram", "_write"), ("machine.main.nvram", "save"),
                                    ("machine.main.cpu", "__init__"), ("machine", "run"),
                                    ("machine.clock", "schedule"))):
        def edit(doc, area):
            doc["events"].append({"time": 1, "seq": 1, "to": to, "call": call, "args": [], "cancelled": False})
            doc["extra"]["machine.clock"] = [{"t": "event", "id": len(doc["events"]) - 1}]
        refuse(write(tmp_path / f"e{k}.state", *mutate(saved, edit)), f"calls '{call}' of {to}, which is no event")


def test_an_event_of_an_object_outside_the_machine_is_refused(saved, tmp_path):
    def edit(doc, area):
        doc["events"].append({"time": 1, "seq": 1, "to": "os", "call": "system", "args": ["touch x"],
                              "cancelled": False})
        doc["extra"]["machine.clock"] = [{"t": "event", "id": len(doc["events"]) - 1}]
    refuse(write(tmp_path / "o.state", *mutate(saved, edit)), "refers to 'os'")


def test_an_event_number_the_file_does_not_hold_is_refused(saved, tmp_path):
    def edit(doc, area):
        doc["extra"]["machine.clock"] = [{"t": "event", "id": 999}]
    refuse(write(tmp_path / "n.state", *mutate(saved, edit)), "event numbered 999")


@pytest.mark.parametrize("cls", ["os._wrap_close", "subprocess.Popen", "builtins.eval",
                                 "emulator.snapshot.SnapshotError", "emulator.machine.Machine"])
def test_a_class_that_is_no_declared_value_is_refused(saved, tmp_path, cls):
    def edit(doc, area):
        obj(doc, "session")["hack"] = {"t": "value", "class": cls, "fields": {}}
    refuse(write(tmp_path / "c.state", *mutate(saved, edit)), f"asks for '{cls}'")


def test_a_value_class_with_other_fields_or_as_an_error_is_refused(saved, tmp_path):
    def fields(doc, area):
        obj(doc, "session")["hack"] = {"t": "value", "class": "emulator.script.Step",
                                       "fields": {"line": 1, "__class__": "x"}}
    refuse(write(tmp_path / "f.state", *mutate(saved, fields)), "with the fields")

    def error(doc, area):
        obj(doc, "session")["hack"] = {"t": "error", "class": "emulator.script.Step", "args": []}
    refuse(write(tmp_path / "g.state", *mutate(saved, error)), "no value a snapshot holds")


def test_an_unknown_kind_of_value_is_refused(saved, tmp_path):
    for k, node in enumerate(({"t": "pickle", "v": "gASV"}, {"t": "code"}, {"x": 1})):
        def edit(doc, area):
            obj(doc, "session")["hack"] = node
        refuse(write(tmp_path / f"k{k}.state", *mutate(saved, edit)), "unknown kind")


# --- attributes a file must not set -----------------------------------------
@pytest.mark.parametrize("path,name", [("machine.main.nvram", "path"), ("machine.main.nvram", "read_only"),
                                       ("machine.main", "rom"), ("machine.main.cpu", "__class__"),
                                       ("machine.main.cpu", "__dict__"), ("machine.main.cpu", "reg"),
                                       ("machine.servo.core", "on_read"), ("machine.main.cpu", "_blocks")])
def test_an_attribute_that_is_no_state_is_refused(saved, tmp_path, path, name):
    def edit(doc, area):
        obj(doc, path)[name] = "/tmp/elsewhere.nvram"
    refuse(write(tmp_path / "a.state", *mutate(saved, edit)), f"sets {path}.{name}, which is no part")


def test_a_part_named_as_another_class_is_refused(saved, tmp_path):
    def edit(doc, area):
        doc["objects"]["machine.main.pic"]["class"] = "emulator.chips.i8253.I8253"
    refuse(write(tmp_path / "cl.state", *mutate(saved, edit)),
           "machine.main.pic is a 'emulator.chips.i8253.I8253' in the file")


def test_a_part_the_machine_has_not_and_a_file_without_all_its_parts_are_refused(saved, tmp_path):
    def extra(doc, area):
        doc["objects"]["machine.main.extra"] = {"class": "emulator.chips.i8259.I8259", "state": {}}
    refuse(write(tmp_path / "x.state", *mutate(saved, extra)), "part this machine has not")

    def empty(doc, area):
        doc["objects"] = {}
    refuse(write(tmp_path / "y.state", *mutate(saved, empty)), "holds no state for machine")


# --- values that do not fit --------------------------------------------------
def test_values_of_another_kind_size_or_shape_are_refused(saved, tmp_path):
    def ram(doc, area):
        obj(doc, "machine.main")["ram"] = {"t": "bytearray", "at": 0, "n": 10}
    refuse(write(tmp_path / "r.state", *mutate(saved, ram)), "machine.main.ram: 10 bytes")

    def kind(doc, area):
        obj(doc, "machine.main.pic")["imr"] = "lots"
    refuse(write(tmp_path / "k.state", *mutate(saved, kind)), "machine.main.pic.imr: a str")

    def array(doc, area):
        regs = obj(doc, "machine.servo.io")["regs"]
        regs["dtype"] = "<f8"
    refuse(write(tmp_path / "a.state", *mutate(saved, array)), "machine.servo.io.regs: an array float64")

    def ref(doc, area):
        obj(doc, "machine.main.cpu")["bus"] = {"t": "ref", "path": "machine.main.pic"}
    refuse(write(tmp_path / "b.state", *mutate(saved, ref)), "machine.main.cpu.bus: a emulator.chips.i8259")


@pytest.mark.parametrize("dtype", ["|O", "[('a', 'O')]", "<V8", "object"])
def test_an_array_of_objects_or_records_is_refused(saved, tmp_path, dtype):
    def edit(doc, area):
        obj(doc, "machine.servo.io")["regs"]["dtype"] = dtype
    refuse(write(tmp_path / "d.state", *mutate(saved, edit)), "number type")


def test_buffers_outside_the_data_are_refused(saved, tmp_path):
    for k, (at, n) in enumerate(((10 ** 9, 4), (0, -1), (-5, 4), ("0", 4))):
        def edit(doc, area):
            obj(doc, "session")["out"] = {"t": "bytearray", "at": at, "n": n}
        refuse(write(tmp_path / f"b{k}.state", *mutate(saved, edit)), "buffer")

    def shape(doc, area):
        obj(doc, "machine.servo.io")["regs"]["shape"] = [1000, 1000]
    refuse(write(tmp_path / "s.state", *mutate(saved, shape)), "array of shape")


@pytest.mark.parametrize("reg,value", [("pc", 0x10000), ("sp", -1), ("a", 256), ("h", 1 << 70), ("pc", 3.5),
                                       ("pc", True)])
def test_servo_registers_the_native_loop_would_index_with_are_bounded(saved, tmp_path, reg, value):
    def edit(doc, area):
        obj(doc, "machine.servo.core")[reg] = value
    refuse(write(tmp_path / "r.state", *mutate(saved, edit)), f"core.{reg}")


def test_the_8086_registers_are_checked(saved, tmp_path):
    for k, regs in enumerate(({"eip": 1 << 40}, {"cs": 0x10000}, {"eax": "0"}, {"cr0": 1})):
        def edit(doc, area):
            rec = doc["extra"]["machine.main.cpu"]
            items = {kv[0]: kv[1] for kv in rec["v"]}
            items.update(regs)
            rec["v"] = [[a, b] for a, b in items.items()]
        refuse(write(tmp_path / f"x{k}.state", *mutate(saved, edit)), "8086's")


def test_held_dual_port_writes_outside_the_ram_are_refused(saved, tmp_path):
    for k, w in enumerate(([1, 0x5000, 1], [1, 0, 300], [-1, 0, 0])):
        def edit(doc, area):
            doc["extra"]["machine.servo"] = [{"t": "tuple", "v": w}]
        refuse(write(tmp_path / f"w{k}.state", *mutate(saved, edit)), "held dual-port RAM write")


def test_a_nesting_bomb_and_a_number_bomb_are_refused(saved, tmp_path):
    deep = b'{"objects": {}, "extra": {}, "x": ' + b"[" * 200_000 + b"]" * 200_000 + b"}"
    refuse(write(tmp_path / "deep.state", saved[0], deep), "not a state document")
    big = b'{"objects": {}, "extra": {}, "x": ' + b"9" * 100_000 + b"}"
    refuse(write(tmp_path / "big.state", saved[0], big), "not a state document")

    def nest(doc, area):
        v = 0
        for _ in range(200):
            v = [v]
        obj(doc, "session")["hack"] = v
    refuse(write(tmp_path / "n.state", *mutate(saved, nest)), "nests deeper")


def test_an_inflation_bomb_is_stopped_at_the_header_s_size(saved, tmp_path):
    head = dict(saved[0])
    z = zlib.compressobj(9)
    bomb = z.compress(b"\0" * (256 << 20)) + z.flush()        # 256 MB in ~250 KB
    head.update(doc_bytes=10, state_bytes=1000)
    refuse(write(tmp_path / "bomb.state", head, payload=bomb), "inflates to other than the 1000 bytes")
    head.update(state_bytes=snapshot.MAX_STATE_BYTES + 1)
    refuse(write(tmp_path / "big.state", head, payload=bomb), "header's state_bytes")


# --- the header ---------------------------------------------------------------
@pytest.mark.parametrize("key,value,match", [
    ("tick", float("nan"), "tick is nan"), ("tick", "5", "tick"), ("tick", -1, "tick"),
    ("emulated_s", "5.0", "emulated_s"), ("emulated_s", 1e308, "emulated_s"), ("roots", "machine", "roots"),
    ("rom", "0" * 64, "another main ROM"), ("servo_rom", None, "another servo ROM"), ("arm", True, "another arm"),
    ("format", "scara86-state-9", "older format|not a scara86 state"), ("format", None, "not a scara86")])
def test_a_lying_header_is_refused(saved, tmp_path, key, value, match):
    head, doc, area = saved
    refuse(write(tmp_path / "h.state", {**head, key: value}, doc, area), match)


def test_a_damaged_payload_and_odd_files_are_refused(saved, tmp_path):
    head, doc, area = saved
    good = write(tmp_path / "good.state", head, doc, area)
    data = bytearray(good.read_bytes())
    data[-20] ^= 0x10
    (tmp_path / "d.state").write_bytes(bytes(data))
    refuse(tmp_path / "d.state", "damaged")
    refuse(write(tmp_path / "list.state", head, b"[]"), "no objects and extras")
    (tmp_path / "noline.state").write_bytes(b"x" * 10000)
    refuse(tmp_path / "noline.state", "not a scara86 state file")
    refuse(tmp_path, "is a directory")
    refuse(tmp_path / "absent.state", "cannot read")


def test_the_good_file_itself_loads(saved, tmp_path):
    """(the suite's files differ from a good one only where each says)"""
    m = machine()
    s = ConsoleSession(m)
    snapshot.load(str(write(tmp_path / "good.state", *saved)), m, {"session": s})
    assert m.clock.now == saved[0]["tick"] and m.clock.now > MASTER_HZ // 2


def test_from_the_command_line_a_refusal_is_one_line_and_the_store_is_untouched(saved, tmp_path):
    from tests.tools.test_cli import scara86
    nv = tmp_path / "cmos.nvram"
    hello = tmp_path / "h.txt"
    hello.write_text("LSET A = 400, 100, 50, 0\n")
    assert scara86("boot", "--script", str(hello), "--nvram", str(nv), "--no-arm").returncode == 0
    store = nv.read_bytes()

    def edit(doc, area):
        doc["events"].append({"time": 1, "seq": 1, "to": "machine.main.nvram", "call": "_write",
                              "args": [], "cancelled": False})
        doc["extra"]["machine.clock"] = [{"t": "event", "id": len(doc["events"]) - 1}]
    head, doc, area = mutate(saved, edit)
    evil = write(tmp_path / "evil.state", {**head, "arm": False}, doc, area)
    r = scara86("boot", "--load-state", str(evil), "--nvram", str(nv), "--no-arm", "--seconds", "2")
    assert r.returncode == 2 and r.stdout == "", (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "which is no event" in lines[0], r.stderr
    assert nv.read_bytes() == store and not os.path.exists(f"{nv}.tmp")
