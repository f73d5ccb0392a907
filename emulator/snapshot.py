"""Snapshots: the whole machine saved at one moment and resumed later.

    scara86 boot ... --save-state FILE [--at T]     (the run goes on)
    scara86 boot --load-state FILE [...]            (and on from there)

What is saved is found, not listed: every object of the machine (the
emulator's and the simulator's classes) reachable from the roots -- the
machine, and the host's console session, output log and script runner --
gives the attributes that are state: numbers, strings, byte buffers, numpy
arrays, containers and data classes of those, references to other objects
of the machine, and the clock's pending events.  Callbacks, host files and
caches are not state: the wiring is made again by building the machine
from the same images, and a cache fills itself again (an object names what
it keeps only as a cache in `SNAPSHOT_SKIP`; a class with `SNAPSHOT = False`
is left out whole).  Two things live outside Python and come by hooks: the
8086's registers (read from Unicorn by name) and the MuJoCo state (MjData's
fixed-size fields, so the solver's warm start and what the sensors read
resume as they were).

A snapshot is taken between two quanta of `Machine.run`, where nothing is
half done, and loading continues that loop: a resumed run is the run that
never stopped, cycle for cycle (tests/tools/test_snapshot.py).

The file is data only, and cannot name code (docs/snapshot.md): one JSON
header line, then a zlib stream that inflates -- to at most
`MAX_STATE_BYTES` -- into a JSON document and the binary area its buffers
point into.  A value is a JSON number, string, list, or a tagged object of
a fixed set of kinds (bytes, arrays of plain numeric dtypes, tuples, dicts,
sets, a reference to an object of the machine by its path, a pending event
as the path of its object and one of the event names that object's class
declares in `SNAPSHOT_EVENTS`, a value class that declares
`SNAPSHOT_VALUE`).  Loading decodes and checks everything against the
running machine first -- every path, class, attribute name, kind, buffer
size, array shape, and each class's declared `SNAPSHOT_RANGES` and
`snapshot_check` -- and changes the machine only when all of it fits.
"""
from __future__ import annotations

import collections
import dataclasses
import hashlib
import json
import math
import os
import time
import zlib

import numpy as np

from .clock import MASTER_HZ
from .inputs import image_hash
from .snapshot_codec import (
    _class_name, _empty_slot, FORMAT, MAX_STATE_BYTES, _ours, _Reader, SnapshotError, _state, walk, _Writer)

# --- checks against the running machine -----------------------------------
def _kind(v) -> str:
    if isinstance(v, bool) or isinstance(v, np.bool_):
        return "bool"
    if isinstance(v, (int, float, np.integer, np.floating)):
        return "number"
    if isinstance(v, (bytes, bytearray)):
        return "bytes"
    if _ours(v):
        return "object"
    if dataclasses.is_dataclass(v) or isinstance(v, BaseException):
        return "value"
    return type(v).__name__


def _fits(cur, new) -> str | None:
    """Why `new` cannot take the place of the running machine's `cur` (None: it can)."""
    if cur is None or new is None:
        return None
    kc, kn = _kind(cur), _kind(new)
    if kc != kn:
        return f"a {kn} where the machine has a {kc}"
    if isinstance(cur, bytearray) and cur and len(new) != len(cur):
        return f"{len(new)} bytes where the machine's buffer has {len(cur)}"
    if isinstance(cur, np.ndarray) and (new.dtype != cur.dtype or new.shape != cur.shape):
        return f"an array {new.dtype}{list(new.shape)} where the machine's is {cur.dtype}{list(cur.shape)}"
    if kc in ("object", "value") and type(new) is not type(cur):
        return f"a {_class_name(type(new))} where the machine has a {_class_name(type(cur))}"
    return None


def _check_ranges(obj, path: str, state: dict) -> None:
    for name, (lo, hi) in getattr(type(obj), "SNAPSHOT_RANGES", {}).items():
        if name in state:
            v = state[name]
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise SnapshotError(f"{path}.{name} is {v!r}, outside {lo}..{hi}")


# --- the file ----------------------------------------------------------------
def _roots(machine, extra) -> dict:
    """The machine, its instruments' probe when one is attached (a root of
    its own: the loading run may have none, or one of its own), and the
    host objects."""
    roots = {"machine": machine}
    if machine.probe is not None:
        roots["probe"] = machine.probe
    return {**roots, **{k: v for k, v in (extra or {}).items() if v is not None}}


def _header_of(machine) -> dict:
    return {"format": FORMAT, "rom": image_hash(machine.main.image()),
            "servo_rom": image_hash(machine.servo.rom) if machine.servo is not None else None,
            "arm": machine.bridge is not None}


def _write_atomically(path: str, data: bytes) -> None:
    tmp = f"{path}.tmp"
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise SnapshotError(f"cannot write the state file {path}: {e.strerror}") from None


def save(path: str, machine, extra: dict | None = None) -> dict:
    """Write the machine (and the host objects in `extra`, name -> object)
    to `path`; returns what was written: time, bytes, seconds taken."""
    t0 = time.perf_counter()
    objs = walk(_roots(machine, extra))
    w = _Writer(objs)
    doc = {"objects": {p: {"class": _class_name(type(o)), "state": {n: w.enc(v) for n, v in _state(o).items()}}
                       for p, o in objs.items()},
           "extra": {p: w.enc(o.snapshot_extra()) for p, o in objs.items() if hasattr(o, "snapshot_extra")}}
    doc["events"] = w.events                  # (last: encoding the rest finds them)
    text = json.dumps(doc, allow_nan=False, separators=(",", ":")).encode("utf-8")
    inflated = text + b"".join(w.blobs)
    blob = zlib.compress(inflated, 6)
    head = {**_header_of(machine), "tick": machine.clock.now, "emulated_s": machine.clock.now / MASTER_HZ,
            "cycles": machine.cycles(), "roots": sorted(_roots(machine, extra)),
            "doc_bytes": len(text), "state_bytes": len(inflated),
            "payload_bytes": len(blob), "payload_sha256": hashlib.sha256(blob).hexdigest()}
    line = json.dumps(head, allow_nan=False).encode("ascii") + b"\n"
    _write_atomically(path, line + blob)
    return {"path": path, "emulated_s": head["emulated_s"], "bytes": len(line) + len(blob),
            "seconds": time.perf_counter() - t0}


# A header's fields and what each must be.
def _whole(v) -> bool:
    return type(v) is int and v >= 0


_HEADER = {"rom": lambda v: isinstance(v, str), "servo_rom": lambda v: v is None or isinstance(v, str),
           "arm": lambda v: isinstance(v, bool), "tick": _whole,
           "emulated_s": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
           "roots": lambda v: isinstance(v, list) and all(isinstance(r, str) for r in v),
           "doc_bytes": _whole, "state_bytes": lambda v: _whole(v) and v <= MAX_STATE_BYTES,
           "payload_bytes": _whole, "payload_sha256": lambda v: isinstance(v, str)}


def read_header(path: str) -> tuple:
    """(header, payload) of a state file, checked; SnapshotError says what is wrong."""
    try:
        with open(path, "rb") as f:
            line = f.readline(4096)
            data = f.read(MAX_STATE_BYTES + 1)
    except IsADirectoryError:
        raise SnapshotError(f"{path} is a directory, not a state file") from None
    except OSError as e:
        raise SnapshotError(f"cannot read the state file {path}: {e.strerror}") from None
    try:
        head = json.loads(line.decode("ascii")) if line.endswith(b"\n") else None
    except (UnicodeDecodeError, ValueError, RecursionError):
        head = None
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        old = isinstance(head, dict) and str(head.get("format", "")).startswith("scara86-state-")
        raise SnapshotError(f"{path}: " + (f"a state file of the older format {head['format']!r}, which this "
                                             f"version does not read (save it again)" if old else
                                             f"not a scara86 state file (no '{FORMAT}' header)"))
    for key, ok in _HEADER.items():
        if not ok(head.get(key)):
            raise SnapshotError(f"{path}: the header's {key} is {head.get(key)!r}: not what a state file has")
    if abs(head["emulated_s"] - head["tick"] / MASTER_HZ) > 1e-6:
        raise SnapshotError(f"{path}: the header's emulated_s ({head['emulated_s']}) is not its tick's time")
    blob = data
    if len(blob) != head["payload_bytes"] or hashlib.sha256(blob).hexdigest() != head["payload_sha256"]:
        raise SnapshotError(f"{path}: the state file is damaged (its payload is {len(blob)} bytes, "
                            f"the header says {head['payload_bytes']}, or its checksum differs)")
    return head, blob


def _inflate(path: str, head: dict, blob: bytes) -> tuple:
    """(document, binary area): inflated no further than the header's size."""
    z = zlib.decompressobj()
    try:
        data = z.decompress(blob, head["state_bytes"] + 1)
    except zlib.error as e:
        raise SnapshotError(f"{path}: the payload does not inflate ({e})") from None
    if len(data) != head["state_bytes"] or not z.eof or z.unconsumed_tail:
        raise SnapshotError(f"{path}: the payload inflates to other than the {head['state_bytes']} bytes "
                            f"its header says (stopped at {len(data)})")
    if head["doc_bytes"] > len(data):
        raise SnapshotError(f"{path}: the header's doc_bytes lies past the payload")
    try:
        doc = json.loads(data[:head["doc_bytes"]].decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        raise SnapshotError(f"{path}: the payload is not a state document ({type(e).__name__})") from None
    if (not isinstance(doc, dict) or not isinstance(doc.get("objects"), dict)
            or not isinstance(doc.get("extra"), dict)):
        raise SnapshotError(f"{path}: the payload has no objects and extras")
    return doc, data[head["doc_bytes"]:]


def load(path: str, machine, extra: dict | None = None) -> dict:
    """Put the state saved in `path` into `machine` (built from the same
    images, not yet run) and the host objects of `extra`; a root the
    snapshot has but `extra` leaves out (a new script replacing the saved
    one) is dropped, with its pending events.  Everything is checked
    before anything changes.  Returns the header."""
    t0 = time.perf_counter()
    head, blob = read_header(path)
    mine = _header_of(machine)
    for key, what in (("rom", "main ROM"), ("servo_rom", "servo ROM"), ("arm", "arm")):
        if head.get(key) != mine[key]:
            raise SnapshotError(f"{path}: saved on a machine with another {what} "
                                f"({'with' if head.get(key) else 'without'} one, or another image); "
                                "load it with the images it was saved with")
    roots = _roots(machine, extra)
    dropped = set(head["roots"]) - set(roots)
    objs = walk(roots)
    doc, area = _inflate(path, head, blob)
    try:
        plan = _plan(doc, area, objs, dropped, set(roots) - set(head["roots"]))
    except SnapshotError as e:
        raise SnapshotError(f"{path}: {e}") from None
    for obj, name, value in plan["attrs"]:
        setattr(obj, name, _into(getattr(obj, name, None), value))
    for obj, data in plan["extra"]:
        obj.restore_extra(data)
    return {**head, "seconds": time.perf_counter() - t0}


def _plan(doc: dict, area: bytes, objs: dict, dropped: set, new_roots: set) -> dict:
    """What loading will set, every piece checked against the running
    machine (nothing is changed here)."""
    r = _Reader(doc, area, objs, dropped)
    absent = [p for p in objs if p not in doc["objects"] and p.split(".")[0] not in new_roots]
    if absent:
        raise SnapshotError(f"it holds no state for {', '.join(absent[:3])}"
                            f"{f' and {len(absent) - 3} more parts' if len(absent) > 3 else ''} of this machine")
    attrs, extras = [], []
    for p, rec in doc["objects"].items():
        if p.split(".")[0] in dropped:
            continue
        obj = objs.get(p)
        if obj is None:
            raise SnapshotError(f"saved with a part this machine has not ({p})")
        if not isinstance(rec, dict) or rec.get("class") != _class_name(type(obj)) or not isinstance(
                rec.get("state"), dict):
            raise SnapshotError(f"{p} is a {rec.get('class') if isinstance(rec, dict) else rec!r} in the file, "
                                f"a {_class_name(type(obj))} in this machine")
        current = _state(obj)
        skip = getattr(type(obj), "SNAPSHOT_SKIP", ())
        state = {}
        for name, node in rec["state"].items():
            if isinstance(name, str) and _empty_slot(name, node) and name not in current:
                continue                # (an empty slot, as files saved before they were left out hold)
            # (an attribute the object makes only as it runs is state too;
            # a skipped one, a callback, a method or a property never)
            if name not in current and (not isinstance(name, str) or not name.isidentifier()
                                        or name.startswith("__") or name in skip or name in vars(obj)
                                        or hasattr(type(obj), name)):
                raise SnapshotError(f"it sets {p}.{name}, which is no part of a machine's state")
            value = r.val(node)
            why = _fits(current.get(name), value)
            if why:
                raise SnapshotError(f"{p}.{name}: {why}")
            state[name] = value
        _check_ranges(obj, p, state)
        attrs.extend((obj, n, v) for n, v in state.items())
    for p, node in doc["extra"].items():
        if p.split(".")[0] in dropped:
            continue
        obj = objs.get(p)
        if obj is None or not hasattr(obj, "restore_extra"):
            raise SnapshotError(f"an extra state for {p}, which this machine has not")
        data = r.val(node)
        try:
            obj.snapshot_check(data)
        except (ValueError, TypeError, KeyError) as e:
            raise SnapshotError(f"{p}: {e}") from None
        extras.append((obj, data))
    missing = [p for p, o in objs.items() if hasattr(o, "restore_extra") and p not in doc["extra"]
               and not getattr(o, "SNAPSHOT_OPTIONAL", False)]   # (an instrument's, absent from a run without it)
    if missing:
        raise SnapshotError(f"no state for {', '.join(missing[:4])}")
    return {"attrs": attrs, "extra": extras}


def _into(cur, new):
    """`new` put into `cur` where `cur` is a buffer or container others may
    hold (Unicorn maps the RAM's bytearrays): the same object, new contents."""
    if isinstance(cur, bytearray) and isinstance(new, (bytes, bytearray)) and len(cur) == len(new):
        cur[:] = new
        return cur
    if isinstance(cur, np.ndarray) and isinstance(new, np.ndarray) and cur.shape == new.shape:
        cur[...] = new
        return cur
    if isinstance(cur, list) and isinstance(new, list):
        if len(cur) == len(new):
            new = [_into(a, b) for a, b in zip(cur, new)]
        cur[:] = new
        return cur
    if isinstance(cur, dict) and isinstance(new, dict):
        merged = {k: _into(cur[k], v) if k in cur else v for k, v in new.items()}
        cur.clear()
        cur.update(merged)
        return cur
    if isinstance(cur, collections.deque) and isinstance(new, collections.deque):
        cur.clear()
        cur.extend(new)
        return cur
    if isinstance(cur, set) and isinstance(new, set):
        cur.clear()
        cur.update(new)
        return cur
    return new
