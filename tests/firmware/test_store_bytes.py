"""One corrupted byte of the CMOS store (issue 27 items 4 and 5): for every
byte of a populated store's tables and records, and of its programs'
images, two other values; each time the board boots from it and the store
is decoded from emulated RAM.  The byte's damage must be said at power-on
by name, or change nothing; and it may cost at most the record it is in
(a program, a variable, a location, an axis' limits, SPEED), never
another, never the store.

`make sweep` (SCARA86_FULL_SWEEP=1) takes every byte with both values;
`make test` every byte of one record of each kind and every 9th of the
rest, with one value each."""

import pytest

from tests.firmware.test_store_power import FULL, LAY, SETUP, boot
from scara86.tools import icode

POPULATED = SETUP + ["EDIT V", "10 SETI K = 7", "20 SETI J = 300", "E", "RUN V", "SPEED 40",
                     "LLIMIT 2, -100", "ULIMIT 3, 150"]
# What the boot check says when it finds damage (mcom20_boot.c's told()
# and store_open's question).
SAID = ("damaged", "wrong", "out of range", "another ROM version", "kept; checking")


def meaning(st: bytes) -> dict:
    """The store's meaning, by record: what a corrupted byte may cost."""
    out = {("prog", name): img for name, img in icode.programs(st).items()}
    out.update({("loc", e["name"]): e["pose_mm"] for e in icode.locations(st)})
    out.update({("var", v["name"]): v["value"] for v in icode.variables(st)})
    lim = LAY["ST_LIMITS"]
    out.update({("limits", a): st[lim + a * LAY["LIM_SIZE"]:][:8] for a in range(4)})
    out[("speed",)] = st[LAY["ST_SPEED"]]
    return out


def record_of(st: bytes, off: int):
    """The record a byte belongs to (its key in `meaning`), or None for a
    byte whose record carries no meaning of its own (the mark, the journal,
    the move record, the directory's checksum, free space)."""
    def entry(base, count, size):
        if base <= off < base + count * size:
            e = st[base + (off - base) // size * size:][:size]
            return icode._name(e[:6]) or None
    if LAY["ST_SPEED"] <= off < LAY["ST_SPEED"] + 2:
        return ("speed",)
    if LAY["ST_LIMITS"] <= off < LAY["ST_LIMITS"] + 4 * LAY["LIM_SIZE"]:
        return ("limits", (off - LAY["ST_LIMITS"]) // LAY["LIM_SIZE"])
    for kind, base, count, size in (("var", "ST_VARS", "NVARS", "VAR_SIZE"), ("loc", "ST_LOCS", "NLOCS", "LOC_SIZE"),
                                    ("prog", "ST_DIR", "NPROGS", "DIR_SIZE")):
        name = entry(LAY[base], LAY[count], LAY[size])
        if name:
            return (kind, name)
    for name, (at, n) in icode.program_spans(st).items():
        if at <= off < at + n:
            return ("prog", name)
    return None


@pytest.fixture(scope="module")
def populated():
    m, s = boot(lines=POPULATED)
    st = bytes(m.main.nvram.data)
    assert "RUN V: done" in s.transcript
    return st, meaning(icode.store_bytes(m.main))


def offsets(st: bytes) -> list:
    """(offset, [values]) to try."""
    spans = icode.program_spans(st)
    ends = [at + n for at, n in spans.values()]
    every = list(range(LAY["ST_HEAP"])) + [o for at, n in spans.values() for o in range(at, at + n)]
    every += list(range(max(ends), max(ends) + 64))                  # (free heap: without effect)
    if FULL:
        return [(o, [st[o] ^ 0xFF, st[o] ^ 0x01]) for o in every]
    first = {LAY["ST_VARS"], LAY["ST_LOCS"], LAY["ST_DIR"]}
    whole = set(range(0, LAY["ST_VARS"]))                             # (mark, SPEED, limits)
    for base, size in ((LAY["ST_VARS"], LAY["VAR_SIZE"]), (LAY["ST_LOCS"], LAY["LOC_SIZE"]),
                       (LAY["ST_DIR"], LAY["DIR_SIZE"]),
                       (LAY["ST_DIRSUM"], LAY["ST_UNDO"] + LAY["UNDO_DATA"] - LAY["ST_DIRSUM"])):   # (the marks)
        whole |= set(range(base, base + size))
    assert first <= whole
    at, n = spans["ABC"]
    whole |= set(range(at, at + n))
    return [(o, [st[o] ^ (0xFF if k % 2 else 0x01)]) for k, o in enumerate(every) if o in whole or k % 9 == 0]


def test_every_single_corrupted_byte_is_said_or_harmless_and_costs_at_most_its_record(populated):
    st, before = populated
    counts = {"said": 0, "harmless": 0, "cost its record": 0}
    for off, values in offsets(st):
        own = record_of(st, off)
        for v in values:
            bad = bytearray(st)
            bad[off] = v
            m, s = boot(bytes(bad), ["N"])                   # (N: if asked to format, keep it)
            t = s.transcript
            after = meaning(icode.store_bytes(m.main))
            lost = {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)}
            where = f"+{off:04X}h = {v:02X}h ({own})"
            assert lost <= ({own} if own else set()), f"{where}: lost {sorted(lost, key=str)}\n{t[-400:]}"
            said = any(w in t.split("Servo board")[0] for w in SAID)
            assert said or not lost, f"{where}: {sorted(lost, key=str)} changed without a word"
            assert "CMOS store: blank, formatted" not in t and "formatted\n" not in t, where
            counts["said" if said else "harmless"] += 1
            counts["cost its record"] += bool(lost)
    print(f"\n{sum(len(v) for _, v in offsets(st))} corruptions of {len(offsets(st))} bytes: {counts}")
