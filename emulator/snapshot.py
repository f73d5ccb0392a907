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
8086's registers (Unicorn's context) and the MuJoCo state (all of MjData,
so the contacts and the solver's warm start resume as they were).

A snapshot is taken between two quanta of `Machine.run`, where nothing is
half done, and loading continues that loop: a resumed run is the run that
never stopped, cycle for cycle (tests/test_snapshot.py).

The file: one JSON header line (format, the images' hashes, the emulated
time, the payload's size and SHA-256), then the payload, a zlib-compressed
pickle read back with an allowlist of classes (a state file runs no code).
"""
from __future__ import annotations

import collections
import dataclasses
import hashlib
import importlib
import io
import json
import os
import pickle
import time
import types
import zlib

import numpy as np

from .clock import Event, MASTER_HZ
from .inputs import image_hash

FORMAT = "scara86-state-2"
OURS = ("emulator", "sim")


class SnapshotError(ValueError):
    pass


def _ours(obj) -> bool:
    """An object of the machine (walked, saved by reference), as opposed
    to a value (saved as it is)."""
    t = type(obj)
    return (t.__module__.split(".")[0] in OURS and hasattr(obj, "__dict__")
            and getattr(t, "SNAPSHOT", True) is not False
            and not isinstance(obj, (list, dict, BaseException, Event, type))
            and not dataclasses.is_dataclass(obj))


_SCALARS = (type(None), bool, int, float, complex, str, bytes, np.generic)


def _is_state(v, depth: int = 0) -> bool:
    if isinstance(v, _SCALARS) or isinstance(v, Event):
        return True
    if depth > 6:
        return False
    if isinstance(v, (bytearray, np.ndarray)):
        return not isinstance(v, np.ndarray) or v.dtype != object
    if isinstance(v, (list, tuple, set, frozenset, collections.deque)):
        return all(_is_state(x, depth + 1) for x in v)
    if isinstance(v, dict):
        return all(_is_state(k, depth + 1) and _is_state(x, depth + 1) for k, x in v.items())
    if isinstance(v, BaseException):
        return type(v).__module__.split(".")[0] in OURS and _is_state(v.args, depth + 1)
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return all(_is_state(getattr(v, f.name), depth + 1) for f in dataclasses.fields(v))
    return _ours(v)


def _plain(v):
    """A container as its plain type (a list subclass's extra attributes are
    wiring, not state)."""
    if isinstance(v, list) and type(v) is not list:
        return [_plain(x) for x in v]
    if isinstance(v, collections.deque):
        return collections.deque(v, v.maxlen)
    return v


def walk(roots: dict) -> dict:
    """path -> object, for every object of the machine reachable from the
    roots (name -> object), in a fixed order."""
    objs, seen = {}, set()

    def visit(obj, path):
        if id(obj) in seen:
            return
        seen.add(id(obj))
        objs[path] = obj
        skip = getattr(type(obj), "SNAPSHOT_SKIP", ())
        for name, value in vars(obj).items():
            if name not in skip:
                children(value, f"{path}.{name}", 0)

    def children(value, path, depth):
        if _ours(value):
            visit(value, path)
        elif depth < 3 and isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                children(v, f"{path}[{i}]", depth + 1)
        elif depth < 3 and isinstance(value, dict):
            for k, v in value.items():
                if isinstance(k, (str, int)):
                    children(v, f"{path}[{k!r}]", depth + 1)

    for name, obj in roots.items():
        visit(obj, name)
    return objs


def _state(obj) -> dict:
    skip = getattr(type(obj), "SNAPSHOT_SKIP", ())
    return {name: _plain(v) for name, v in vars(obj).items() if name not in skip and _is_state(v)}


class _Pickler(pickle.Pickler):
    def __init__(self, f, objs):
        super().__init__(f, protocol=4)
        self.paths = {id(o): p for p, o in objs.items()}

    def persistent_id(self, obj):
        path = self.paths.get(id(obj))
        if path is not None:
            return ("obj", path)
        if type(obj) is types.MethodType:
            owner = self.paths.get(id(obj.__self__))
            if owner is None:
                raise SnapshotError(f"a pending event calls {obj.__qualname__} of an object outside the machine")
            return ("method", owner, obj.__func__.__name__)
        if type(obj) is types.FunctionType:
            if obj.__module__.split(".")[0] not in OURS or "<" in obj.__qualname__:
                raise SnapshotError(f"a pending event calls {obj.__module__}.{obj.__qualname__}, "
                                    "which a snapshot cannot name")
            return ("func", obj.__module__, obj.__qualname__)
        return None


def _dropped(*args) -> None:
    """Stands in for an event of a root the loading run replaced."""


# What a state file may make: values, and the two foreign states.
_ALLOWED = {("builtins", n) for n in ("bytearray", "set", "frozenset", "complex")} | {
    ("collections", "deque"), ("copyreg", "_reconstructor"), ("builtins", "object"),
    ("numpy", "ndarray"), ("numpy", "dtype"), ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "scalar"),
    ("numpy._core.multiarray", "scalar"), ("numpy._core.numeric", "_frombuffer"),
    ("numpy.core.numeric", "_frombuffer"),
    ("unicorn.unicorn_py3.unicorn", "UcContext"), ("mujoco._structs", "MjData"),
}


class _Unpickler(pickle.Unpickler):
    def __init__(self, f, objs, dropped):
        super().__init__(f)
        self.objs = objs
        self.dropped = dropped

    def find_class(self, module, name):
        ok = (module, name) in _ALLOWED
        if not ok and module.split(".")[0] in OURS:
            cls = getattr(importlib.import_module(module), name, None)
            ok = isinstance(cls, type) and (dataclasses.is_dataclass(cls) or issubclass(cls, (Event, BaseException)))
        if not ok:
            raise SnapshotError(f"the state file asks for {module}.{name}, which no snapshot holds")
        return super().find_class(module, name)

    def persistent_load(self, pid):
        kind = pid[0]
        if kind == "obj":
            return self._obj(pid[1])
        if kind == "method":
            if pid[1].split(".")[0] in self.dropped:
                return _dropped
            return getattr(self._obj(pid[1]), pid[2])
        if kind == "func" and pid[1].split(".")[0] in OURS:
            fn = importlib.import_module(pid[1])
            for part in pid[2].split("."):
                fn = getattr(fn, part)
            return fn
        raise SnapshotError(f"the state file holds an unknown reference {pid!r}")

    def _obj(self, path):
        obj = self.objs.get(path)
        if obj is None:
            raise SnapshotError(f"the snapshot refers to {path}, which this machine has not")
        return obj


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


def _roots(machine, extra) -> dict:
    """The machine, its instruments' probe when one is attached (a root of
    its own: the loading run may have none, or one of its own), and the
    host objects."""
    roots = {"machine": machine}
    if machine.probe is not None:
        roots["probe"] = machine.probe
    return {**roots, **{k: v for k, v in (extra or {}).items() if v is not None}}


def _header_of(machine) -> dict:
    return {"format": FORMAT, "rom": image_hash(machine.main.rom),
            "servo_rom": image_hash(machine.servo.rom) if machine.servo is not None else None,
            "arm": machine.bridge is not None}


def save(path: str, machine, extra: dict | None = None) -> dict:
    """Write the machine (and the host objects in `extra`, name -> object)
    to `path`; returns what was written: time, bytes, seconds taken."""
    t0 = time.perf_counter()
    objs = walk(_roots(machine, extra))
    payload = {"objects": {p: _state(o) for p, o in objs.items()},
               "extra": {p: o.snapshot_extra() for p, o in objs.items() if hasattr(o, "snapshot_extra")}}
    buf = io.BytesIO()
    _Pickler(buf, objs).dump(payload)
    blob = zlib.compress(buf.getvalue(), 6)
    head = {**_header_of(machine), "tick": machine.clock.now, "emulated_s": machine.clock.now / MASTER_HZ,
            "cycles": machine.cycles(), "roots": sorted(_roots(machine, extra)),
            "payload_bytes": len(blob), "payload_sha256": hashlib.sha256(blob).hexdigest()}
    tmp = f"{path}.tmp"
    try:
        with open(tmp, "wb") as f:
            f.write(json.dumps(head).encode("ascii") + b"\n")
            f.write(blob)
        os.replace(tmp, path)
    except OSError as e:
        raise SnapshotError(f"cannot write the state file {path}: {e.strerror}") from None
    size = len(blob) + len(json.dumps(head)) + 1
    return {"path": path, "emulated_s": head["emulated_s"], "bytes": size,
            "seconds": time.perf_counter() - t0}


def read_header(path: str) -> tuple:
    """(header, payload) of a state file, checked; SnapshotError says what is wrong."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except IsADirectoryError:
        raise SnapshotError(f"{path} is a directory, not a state file") from None
    except OSError as e:
        raise SnapshotError(f"cannot read the state file {path}: {e.strerror}") from None
    line, nl, blob = data.partition(b"\n")
    try:
        head = json.loads(line.decode("ascii")) if nl else None
    except (UnicodeDecodeError, ValueError):
        head = None
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        raise SnapshotError(f"{path}: not a scara86 state file (no '{FORMAT}' header)")
    if len(blob) != head.get("payload_bytes") or hashlib.sha256(blob).hexdigest() != head.get("payload_sha256"):
        raise SnapshotError(f"{path}: the state file is damaged (its payload is {len(blob)} bytes, "
                            f"the header says {head.get('payload_bytes')}, or its checksum differs)")
    return head, blob


def load(path: str, machine, extra: dict | None = None) -> dict:
    """Put the state saved in `path` into `machine` (built from the same
    images, not yet run) and the host objects of `extra`; a root the
    snapshot has but `extra` leaves out (a new script replacing the saved
    one) is dropped, with its pending events.  Returns the header."""
    t0 = time.perf_counter()
    head, blob = read_header(path)
    mine = _header_of(machine)
    for key, what in (("rom", "main ROM"), ("servo_rom", "servo ROM"), ("arm", "arm")):
        if head.get(key) != mine[key]:
            raise SnapshotError(f"{path}: saved on a machine with another {what} "
                                f"({'with' if head.get(key) else 'without'} one, or another image); "
                                "load it with the images it was saved with")
    roots = _roots(machine, extra)
    dropped = set(head.get("roots", ())) - set(roots)
    objs = walk(roots)
    try:
        payload = _Unpickler(io.BytesIO(zlib.decompress(blob)), objs, dropped).load()
    except SnapshotError:
        raise
    except Exception as e:       # (a payload that passed its checksum yet does not load)
        raise SnapshotError(f"{path}: the state does not load into this machine ({type(e).__name__}: {e})") from None
    saved = payload["objects"]
    missing = [p for p in saved if p not in objs and p.split(".")[0] not in dropped]
    if missing:
        raise SnapshotError(f"{path}: saved with parts this machine has not ({', '.join(missing[:4])})")
    for p, state in saved.items():
        obj = objs.get(p)
        if obj is None:
            continue
        for name, value in state.items():
            setattr(obj, name, _into(getattr(obj, name, None), value))
    for p, data in payload["extra"].items():
        if p in objs:
            objs[p].restore_extra(data)
    return {**head, "seconds": time.perf_counter() - t0}
