"""A state file's encoding (emulator/snapshot.py writes and reads the file):
the machine's objects walked from their roots, each value as data only
(numbers, strings, bytes, arrays by dtype and shape, references to other
objects by path, pending clock events by owner and method name), never
code; read back against a fixed schema of the running machine.
"""
from __future__ import annotations

import collections
import dataclasses
import json
import math
import sys

import numpy as np

from .clock import Event, dropped

FORMAT = "scara86-state-3"
OURS = ("emulator", "sim")
# A state names a class by its module without the package (emulator.x.Y,
# not scara86.emulator.x.Y): the files' names stay what they were before
# the code moved under the scara86 package, and do not depend on it.
_PACKAGE = "scara86."


def _module(name: str) -> str:
    """A module's name as a state file writes it."""
    return name[len(_PACKAGE):] if name.startswith(_PACKAGE) else name
# The inflated payload's bound: a whole machine is ~0.6 MB; a file that
# would inflate past this is refused before it is inflated further.
MAX_STATE_BYTES = 64 << 20
MAX_DEPTH = 32                 # how deep a saved value may nest
# The numeric dtypes an array or scalar may have (nothing that holds an
# object or a record).
_DTYPES = {np.dtype(t).str: np.dtype(t) for t in
           ("bool", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64",
            "float32", "float64", "complex128")}


class SnapshotError(ValueError):
    pass


def _ours(obj) -> bool:
    """An object of the machine (walked, saved by reference), as opposed
    to a value (saved as it is)."""
    t = type(obj)
    return (_module(t.__module__).split(".")[0] in OURS and hasattr(obj, "__dict__")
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
        return _module(type(v).__module__).split(".")[0] in OURS and _is_state(v.args, depth + 1)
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


def _empty_slot(name: str, v) -> bool:
    """An `on_*` callback slot left empty: the host's wiring (an instrument's,
    a debugger's) not made in this run -- no state.  So a run saved without
    an instrument loads into one with it (its callback there, no state
    either), and the other way round.  (A slot holding one of the
    machine's own parts is that part: state.)"""
    return v is None and name.startswith("on_")


def _state(obj) -> dict:
    skip = getattr(type(obj), "SNAPSHOT_SKIP", ())
    return {name: _plain(v) for name, v in vars(obj).items()
            if name not in skip and not _empty_slot(name, v) and _is_state(v)}


def _class_name(cls) -> str:
    return f"{_module(cls.__module__)}.{cls.__qualname__}"


def _events_of(cls) -> tuple:
    """The methods of `cls` a pending event may call (its SNAPSHOT_EVENTS
    and its bases')."""
    names = []
    for c in cls.__mro__:
        names.extend(c.__dict__.get("SNAPSHOT_EVENTS", ()))
    return tuple(names)


# --- the encoding ----------------------------------------------------------
class _Writer:
    def __init__(self, objs: dict):
        self.paths = {id(o): p for p, o in objs.items()}
        self.blobs, self.size = [], 0
        self.events, self.event_ids = [], {}

    def _blob(self, data) -> dict:
        data = bytes(data)
        at = self.size
        self.blobs.append(data)
        self.size += len(data)
        return {"at": at, "n": len(data)}

    def enc(self, v):
        if v is None or isinstance(v, (bool, str)):
            return v
        if isinstance(v, int):
            return int(v)
        if isinstance(v, float):
            return v if math.isfinite(v) else {"t": "float", "v": repr(v)}
        if isinstance(v, list):
            return [self.enc(x) for x in v]
        if isinstance(v, tuple):
            return {"t": "tuple", "v": [self.enc(x) for x in v]}
        if isinstance(v, dict):
            return {"t": "dict", "v": [[self.enc(k), self.enc(x)] for k, x in v.items()]}
        if isinstance(v, (set, frozenset)):
            items = [self.enc(x) for x in v]
            items.sort(key=lambda x: json.dumps(x, sort_keys=True))    # (a file the same byte for byte)
            return {"t": "frozenset" if isinstance(v, frozenset) else "set", "v": items}
        if isinstance(v, collections.deque):
            return {"t": "deque", "v": [self.enc(x) for x in v], "maxlen": v.maxlen}
        if isinstance(v, complex):
            return {"t": "complex", "v": [self.enc(v.real), self.enc(v.imag)]}
        if isinstance(v, bytes):
            return {"t": "bytes", **self._blob(v)}
        if isinstance(v, bytearray):
            return {"t": "bytearray", **self._blob(v)}
        if isinstance(v, np.ndarray):
            if v.dtype.str not in _DTYPES:
                raise SnapshotError(f"an array of {v.dtype} cannot be saved")
            return {"t": "array", "dtype": v.dtype.str, "shape": list(v.shape),
                    **self._blob(np.ascontiguousarray(v).tobytes())}
        if isinstance(v, np.generic):
            if v.dtype.str not in _DTYPES:
                raise SnapshotError(f"a number of {v.dtype} cannot be saved")
            return {"t": "scalar", "dtype": v.dtype.str, **self._blob(v.tobytes())}
        if isinstance(v, Event):
            return {"t": "event", "id": self._event(v)}
        path = self.paths.get(id(v))
        if path is not None:
            return {"t": "ref", "path": path}
        cls = type(v)
        if cls.__dict__.get("SNAPSHOT_VALUE") is True:
            if isinstance(v, BaseException):
                return {"t": "error", "class": _class_name(cls), "args": [self.enc(a) for a in v.args]}
            if dataclasses.is_dataclass(v):
                return {"t": "value", "class": _class_name(cls),
                        "fields": {f.name: self.enc(getattr(v, f.name)) for f in dataclasses.fields(v)}}
        raise SnapshotError(f"a {_class_name(cls)} cannot be saved (not a value of the machine; "
                            "a value class declares SNAPSHOT_VALUE = True)")

    def _event(self, ev: Event) -> int:
        k = self.event_ids.get(id(ev))
        if k is not None:
            return k
        fn = ev.fn
        owner = getattr(fn, "__self__", None)
        name = getattr(fn, "__name__", "?")
        path = self.paths.get(id(owner))
        if path is None:
            raise SnapshotError(f"a pending event calls {getattr(fn, '__qualname__', fn)!r} "
                                "of an object outside the machine")
        if name not in _events_of(type(owner)):
            raise SnapshotError(f"a pending event calls {_class_name(type(owner))}.{name}, which its class "
                                "does not declare in SNAPSHOT_EVENTS")
        k = self.event_ids[id(ev)] = len(self.events)
        self.events.append(None)             # (its place, before its arguments may add events of their own)
        self.events[k] = {"time": int(ev.time), "seq": int(ev.seq), "to": path, "call": name,
                          "args": [self.enc(a) for a in ev.args], "cancelled": bool(ev.cancelled)}
        return k


class _Reader:
    """The document's values made again, against the running machine's
    objects; anything not of the fixed kinds is an error."""

    def __init__(self, doc: dict, area: bytes, objs: dict, dropped: set):
        self.area = area
        self.objs = objs
        self.dropped = dropped
        events = doc.get("events", [])
        if not isinstance(events, list):
            raise SnapshotError("its events are not a list")
        self.event_docs = events
        self.events: dict = {}

    def _int(self, v, what: str, lo: int = 0, hi: int | None = None) -> int:
        if type(v) is not int or v < lo or (hi is not None and v > hi):
            raise SnapshotError(f"{what} is {v!r}, not a whole number in range")
        return v

    def _blob(self, node: dict) -> bytes:
        at = self._int(node.get("at"), "a buffer's offset")
        n = self._int(node.get("n"), "a buffer's length")
        if at + n > len(self.area):
            raise SnapshotError(f"a buffer of {n} bytes at {at} lies past the data's end ({len(self.area)})")
        return self.area[at:at + n]

    def _dtype(self, name):
        dt = _DTYPES.get(name) if isinstance(name, str) else None
        if dt is None:
            raise SnapshotError(f"a number type {name!r} that no snapshot holds")
        return dt

    def _class(self, name, want: str):
        """A value class by its name: one already loaded, of the machine,
        that declares itself one (nothing is imported for a file)."""
        mod, _, qual = name.rpartition(".") if isinstance(name, str) else ("", "", "")
        cls = getattr(sys.modules.get(_PACKAGE + mod), qual, None) if mod.split(".")[0] in OURS else None
        if not isinstance(cls, type) or cls.__dict__.get("SNAPSHOT_VALUE") is not True or (
                want == "error") != issubclass(cls, BaseException):
            raise SnapshotError(f"it asks for {name!r}, which is no value a snapshot holds")
        return cls

    def obj(self, path):
        obj = self.objs.get(path) if isinstance(path, str) else None
        if obj is None:
            raise SnapshotError(f"it refers to {path!r}, which this machine has not")
        return obj

    def val(self, node, depth: int = 0):
        if depth > MAX_DEPTH:
            raise SnapshotError(f"a value nests deeper than {MAX_DEPTH}")
        if node is None or isinstance(node, (bool, int, str)):
            return node
        if isinstance(node, float):
            return node
        if isinstance(node, list):
            return [self.val(x, depth + 1) for x in node]
        if not isinstance(node, dict):
            raise SnapshotError(f"a value of an unknown kind ({type(node).__name__})")
        t = node.get("t")
        items = node.get("v")
        if t in ("tuple", "set", "frozenset", "deque", "complex", "dict") and not isinstance(items, list):
            raise SnapshotError(f"a {t} without its items")
        read = self._KINDS.get(t) if isinstance(t, str) else None
        if read is None:
            raise SnapshotError(f"a value of an unknown kind {t!r}")
        return read(self, node, items, depth + 1)

    # (a value of each kind, from its node; `items` its "v", `depth` its items')
    def _read_tuple(self, node, items, depth):
        return tuple(self.val(x, depth) for x in items)

    def _read_dict(self, node, items, depth):
        out = {}
        for pair in items:
            if not isinstance(pair, list) or len(pair) != 2:
                raise SnapshotError("a dict's item is not a pair")
            k = self.val(pair[0], depth)
            try:
                out[k] = self.val(pair[1], depth)
            except TypeError:
                raise SnapshotError("a dict's key is not a plain value") from None
        return out

    def _read_set(self, node, items, depth):
        try:
            s = {self.val(x, depth) for x in items}
        except TypeError:
            raise SnapshotError("a set's item is not a plain value") from None
        return frozenset(s) if node.get("t") == "frozenset" else s

    def _read_deque(self, node, items, depth):
        maxlen = node.get("maxlen")
        if maxlen is not None:
            self._int(maxlen, "a deque's length bound")
        return collections.deque((self.val(x, depth) for x in items), maxlen)

    def _read_complex(self, node, items, depth):
        parts = [self.val(x, depth) for x in items]     # (a part may be a non-finite float's node)
        if len(parts) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in parts):
            raise SnapshotError("a complex number is not two numbers")
        return complex(parts[0], parts[1])

    def _read_float(self, node, items, depth):
        if items not in ("nan", "inf", "-inf"):
            raise SnapshotError(f"a float {items!r}")
        return float(items)

    def _read_bytes(self, node, items, depth):
        return bytes(self._blob(node))

    def _read_bytearray(self, node, items, depth):
        return bytearray(self._blob(node))

    def _read_array(self, node, items, depth):
        dt = self._dtype(node.get("dtype"))
        shape = node.get("shape")
        if (not isinstance(shape, list) or len(shape) > 4
                or not all(type(n) is int and 0 <= n <= MAX_STATE_BYTES for n in shape)):
            raise SnapshotError(f"an array's shape {shape!r}")
        data = self._blob(node)
        if math.prod(shape) * dt.itemsize != len(data):
            raise SnapshotError(f"an array of shape {shape} and {dt} in {len(data)} bytes")
        return np.frombuffer(data, dt).reshape(shape).copy()

    def _read_scalar(self, node, items, depth):
        dt = self._dtype(node.get("dtype"))
        data = self._blob(node)
        if len(data) != dt.itemsize:
            raise SnapshotError(f"a {dt} number in {len(data)} bytes")
        return np.frombuffer(data, dt)[0]

    def _read_ref(self, node, items, depth):
        return self.obj(node.get("path"))

    def _read_event(self, node, items, depth):
        return self.event(node.get("id"))

    def _read_value(self, node, items, depth):
        cls = self._class(node.get("class"), "value")
        fields = node.get("fields")
        names = [f.name for f in dataclasses.fields(cls)] if dataclasses.is_dataclass(cls) else None
        if names is None or not isinstance(fields, dict) or sorted(fields) != sorted(names):
            raise SnapshotError(f"a {node.get('class')} with the fields {sorted(fields or {})!r}, "
                                f"not {names!r}")
        v = object.__new__(cls)
        for name in names:
            object.__setattr__(v, name, self.val(fields[name], depth))
        return v

    def _read_error(self, node, items, depth):
        cls = self._class(node.get("class"), "error")
        args = node.get("args")
        if not isinstance(args, list):
            raise SnapshotError("an error's arguments are not a list")
        return BaseException.__new__(cls, *(self.val(a, depth) for a in args))

    _KINDS = {"tuple": _read_tuple, "dict": _read_dict, "set": _read_set, "frozenset": _read_set,
              "deque": _read_deque, "complex": _read_complex, "float": _read_float, "bytes": _read_bytes,
              "bytearray": _read_bytearray, "array": _read_array, "scalar": _read_scalar, "ref": _read_ref,
              "event": _read_event, "value": _read_value, "error": _read_error}

    def event(self, k):
        ev = self.events.get(k) if type(k) is int else None
        if ev is not None:
            return ev
        if type(k) is not int or not 0 <= k < len(self.event_docs):
            raise SnapshotError(f"an event numbered {k!r}, which the file does not hold")
        d = self.event_docs[k]
        if not isinstance(d, dict):
            raise SnapshotError(f"event {k} is not a record")
        path, name = d.get("to"), d.get("call")
        owner = self.obj(path) if not (isinstance(path, str) and path.split(".")[0] in self.dropped) else None
        if owner is None:
            fn = dropped                  # (an event of a root the loading run replaced)
        elif not isinstance(name, str) or name not in _events_of(type(owner)):
            raise SnapshotError(f"event {k} calls {name!r} of {path}, which is no event of a "
                                f"{_class_name(type(owner))}")
        else:
            fn = getattr(owner, name)
        when = self._int(d.get("time"), f"event {k}'s time")
        seq = self._int(d.get("seq"), f"event {k}'s number")
        args = d.get("args")
        if not isinstance(args, list) or not isinstance(d.get("cancelled"), bool):
            raise SnapshotError(f"event {k}'s arguments or cancel mark")
        ev = Event(when, seq, fn, ())
        self.events[k] = ev
        ev.args = tuple(self.val(a, 1) for a in args)
        ev.cancelled = d["cancelled"]
        return ev
