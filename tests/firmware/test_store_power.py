"""The CMOS store across power cuts: the power goes after every single
write the firmware makes into the store during a save (E), an FDEL, an
LSET, an LDELETE and an INITIAL; each time the board boots again from what
the battery kept, and the store -- decoded from emulated RAM -- must be
the state before the command or the state after it, nothing else.  And a
store damaged in other ways is said to be, with what is whole kept."""
import os

import pytest
import unicorn

from scara86.emulator import board as B
from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.console import ConsoleSession
from scara86.emulator.machine import Machine
from scara86.emulator.romimage import load
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM
from scara86.tools import icode

NV = B.region("nvram")
LAY = icode.store_layout()


def boot(nvram: bytes | None = None, lines=()):
    m = Machine(load(str(MAIN_ROM)), symbols=SymbolMap.beside(str(MAIN_ROM)))
    if nvram is not None:
        m.main.nvram.data[:] = nvram
    s = ConsoleSession(m)
    assert s.run_script(list(lines), 60 * MASTER_HZ), s.transcript[-400:]
    return m, s


def state(m) -> tuple:
    """The store's meaning: programs (name -> image), locations, limits, SPEED."""
    st = icode.store_bytes(m.main)
    locs = tuple((e["name"], tuple(e["pose_mm"]) if e["pose_mm"] else None) for e in icode.locations(st))
    limits = st[LAY["ST_LIMITS"]:LAY["ST_LIMITS"] + 4 * LAY["LIM_SIZE"]]
    return tuple(sorted(icode.programs(st).items())), locs, limits, st[LAY["ST_SPEED"]]


def writes_during(m, s, lines):
    """Run `lines` (at the prompt), keeping every write into the store:
    (offset, size, value) in order."""
    got = []

    def hook(uc, access, address, size, value, _):
        got.append((address - NV.base, size, value))
    h = m.main.cpu.uc.hook_add(unicorn.UC_HOOK_MEM_WRITE, hook, None, NV.base, NV.end - 1)
    m.main.cpu.uc.ctl_remove_cache(0, 0x100000)
    assert s.run_script(lines, m.clock.now + 60 * MASTER_HZ), s.transcript[-400:]
    m.main.cpu.uc.hook_del(h)
    return got


# `make sweep` (SCARA86_FULL_SWEEP=1) cuts after every write; `make test`
# after each write that begins or ends a run of neighbouring bytes (a
# record's field, a copy's first and last byte, up or down) and every
# 37th write besides.
FULL = os.environ.get("SCARA86_FULL_SWEEP") == "1"


def cut_points(writes) -> list:
    if FULL:
        return list(range(len(writes)))
    def next_to(a, b):                              # (copies run up or down)
        return a is not None and b is not None and abs(a[0] - b[0]) == a[1] == b[1]
    ends = set()
    for k, w in enumerate(writes):
        prev = writes[k - 1] if k else None
        nxt = writes[k + 1] if k + 1 < len(writes) else None
        if not next_to(prev, w) or not next_to(w, nxt) or k % 37 == 0:
            ends.add(k)
    return sorted(ends)


SETUP = ["EDIT ABC", "SIGNAL 1", "SIGNAL 2", "E", "EDIT XY", "SIGNAL 3", "E", "LSET P = 500, 300, 50, 0",
         "LSET Q = 400, 200, 20, 10"]
OPERATIONS = {
    "E (a longer ABC, before XY)": ["EDIT ABC", "SIGNAL 4", "DELAY 5", "E"],
    "FDEL ABC": ["FDEL ABC"],
    "LSET P": ["LSET P = 510, 310, 60, 5"],
    "LDELETE Q": ["LDELETE Q"],
    "INITIAL": ["INITIAL", "Y"],
}


@pytest.mark.parametrize("op", OPERATIONS)
def test_every_cut_point_of_a_store_change_boots_to_the_old_or_the_new_store(op):
    m, s = boot(lines=SETUP)
    base = bytes(m.main.nvram.data)
    writes = writes_during(m, s, OPERATIONS[op])
    old = state(boot(base)[0])
    new = state(boot(bytes(m.main.nvram.data))[0])
    assert old != new
    mem = bytearray(base)
    seen = {"old": 0, "new": 0}
    points = cut_points(writes)
    done = 0
    for k in points:
        for off, size, value in writes[done:k + 1]:
            mem[off:off + size] = value.to_bytes(size, "little")
        done = k + 1
        after, text = boot(bytes(mem))
        got = state(after)
        assert got in (old, new), f"{op}: cut after write {k + 1} of {len(writes)} (at +{writes[k][0]:04X}h)"
        seen["old" if got == old else "new"] += 1
        assert "damaged" not in text.transcript, text.transcript[-300:]
    print(f"\n{op}: {len(writes)} store writes, cut after {len(points)} of them: "
          f"{seen['old']} booted to the old store, {seen['new']} to the new")
    assert got == new                                # (the last cut: the command had finished)


def test_a_damaged_program_is_said_to_be_and_the_rest_kept():
    m, s = boot(lines=SETUP)
    st = bytearray(m.main.nvram.data)
    abc = icode.programs(bytes(st))["ABC"]
    off = bytes(st).index(abc)
    st[off + len(abc) - 2] ^= 0x5A                          # a flipped byte inside ABC's last record
    m2, s2 = boot(bytes(st), ["EDIT ABC", "RUN ABC", "RUN XY", "FDIR", "LDIR"])
    t = s2.transcript
    assert "CMOS store: program ABC is damaged (its checksum): EDIT and RUN refuse it; FDEL it" in t
    assert "? EDIT: ABC is damaged" in t and "? RUN: ABC is damaged" in t
    assert "RUN XY: done" in t and "P " in t and "Q " in t


def test_a_corrupt_directory_entry_is_dropped_not_followed():
    m, s = boot(lines=SETUP)
    st = bytearray(m.main.nvram.data)
    d = LAY["ST_DIR"]                                      # ABC's entry, the first
    st[d + LAY["DIR_BYTES"] + 1] = 0x7F                     # its byte count: 32 KB and more
    m2, s2 = boot(bytes(st), ["FDIR", "EDIT ABC", "Q", "RUN XY"])
    t = s2.transcript
    assert "the directory's checksum is wrong" in t and "directory entry ABC is damaged (its check): dropped" in t
    assert "EDIT ABC: new program" in t and "RUN XY: done" in t and not m2.faults


def test_a_damaged_mark_asks_before_formatting():
    m, s = boot(lines=SETUP)
    st = bytearray(m.main.nvram.data)
    st[2] ^= 0x01                                          # one bit of "SC86"
    kept = boot(bytes(st), ["N", "FDIR"])[1].transcript
    assert "its mark is damaged; format it, erasing everything? (Y/N)" in kept
    assert "CMOS store: kept; checking what it holds" in kept and "ABC " in kept and "XY " in kept
    gone = boot(bytes(st), ["Y", "FDIR"])[1].transcript
    assert "CMOS store: formatted" in gone and "no programs" in gone


def test_values_out_of_range_are_put_back():
    """(whole records -- their checks right -- with values no command sets)"""
    m, s = boot(lines=SETUP)
    st = bytearray(m.main.nvram.data)
    st[LAY["ST_SPEED"]:LAY["ST_SPEED"] + 2] = bytes([0, 0xFF])     # SPEED 0, and its complement
    lim = LAY["ST_LIMITS"]
    st[lim:lim + 8] = st[lim + 4:lim + 8] + st[lim:lim + 4]   # J1's lower and upper swapped
    st[lim + LAY["LIM_CHECK"]:lim + LAY["LIM_CHECK"] + 2] = (~icode.st_sum(st[lim:lim + 8]) & 0xFFFF).to_bytes(2,
                                                                                                               "little")
    t = boot(bytes(st), ["SPEED", "LLIMIT"])[1].transcript
    assert "SPEED was out of range: 100 again" in t and "SPEED 100" in t.replace("SPEED: ", "SPEED ")
    assert "the soft limits of J1 were out of range" in t


def _entry_at(st, table: str, name: str) -> int:
    base, size = {"vars": (LAY["ST_VARS"], LAY["VAR_SIZE"]), "locs": (LAY["ST_LOCS"], LAY["LOC_SIZE"])}[table]
    return base + icode.names(bytes(st), table).index(name) * size


def test_a_damaged_location_is_said_by_name_and_refused_for_motion_until_lset():
    m, s = boot(lines=SETUP + ["EDIT MV", "MOVE P", "E"])
    st = bytearray(m.main.nvram.data)
    st[_entry_at(st, "locs", "P") + LAY["LOC_POSE"]] ^= 0x10        # P's x moves by 1.60 mm
    m2, s2 = boot(bytes(st), ["LDIR", "RUN MV", "LSET P = 500, 300, 50, 0", "LDIR"])
    t = s2.transcript
    assert "CMOS store: location P is damaged (its check): refused for motion until LSET again" in t
    assert "(damaged: its check failed at power-on; LSET it again)" in t
    assert "? line 1: location damaged (LSET it again): P" in t
    assert "X  500.00 mm  Y  300.00 mm" in t.split("LSET P")[-1]
    # (set again: whole, and the next power-on says nothing of it)
    t3 = boot(bytes(m2.main.nvram.data), ["LDIR"])[1].transcript
    assert "damaged" not in t3 and "500.00" in t3


def test_a_damaged_entry_named_as_another_is_not_said_under_that_name():
    """A corrupted name byte can turn one variable's name into another's:
    the damaged entry must neither blame nor shadow the intact one."""
    m, s = boot(lines=SETUP + ["EDIT V", "10 SETI K = 7", "20 SETI J = 300", "E", "RUN V"])
    st = bytearray(m.main.nvram.data)
    j = _entry_at(st, "vars", "J")
    st[j] = ord("K")                                             # J's entry now says K
    m2, s2 = boot(bytes(st))
    t = s2.transcript
    assert "CMOS store: variable (a garbled name) is damaged" in t and "variable K is damaged" not in t
    assert [(v["name"], v["value"]) for v in icode.variables(icode.store_bytes(m2.main))] == [("K", 7)]
