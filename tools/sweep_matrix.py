"""A sweep's matrix file: named axes and their values, the cells (their
product less the excluded, or a list), what each cell runs and what is
checked -- read from TOML and checked, every key and value, before
anything runs.

    [sweep]
    seconds = 25.0                    # emulated seconds a cell runs
    baselines = "baselines"           # a servo-timing baseline per cell, <cell>.json (beside this file)
    check = ["servo.duration.max"]    # the figures checked (default: every figure of the baseline)
    baseline_axes = ["script", "gains"]   # the axes a baseline is named by (default: all); the others
                                      # are under test: their cells share the baseline

    [axes]                            # each axis: a table of named values
    script = { demo = "palletize.txt" }
    servo_rom = { committed = "", slow = "slow_servo.rom" }
    gains = { default = [], soft = [[1, 20, 2, 40]] }

    [[exclude]]                       # cells left out of the product
    servo_rom = "slow"
    gains = "soft"

    [tolerance]                       # a figure's tolerance, over the baseline's
    "servo.duration.max" = 60

or, instead of the product, `[[cell]]` tables naming a value of every axis.

The axes (AXES below): script (a console script, as `boot --script`
takes: beside the matrix file, else the shipped examples), main_rom and
servo_rom (an image; "" the committed one), gains (GAIN lines typed
before the script: [axis, kp, ki, kd] each, the ranges GAIN checks),
payload (kg carried on the wrist: sim/model.py), friction (a factor on
every joint's viscous and Coulomb friction), physics_dt (the physics
step, s: a convergence check), fault (a part broken on purpose,
emulator/inject.py's words without `at`: "" none) and fault_at (when, in
emulated seconds after power-on).
A cell is named by its values' names in the axes' order:
"script=demo,servo_rom=slow,gains=soft".
"""
from __future__ import annotations

import itertools
import math
import os
import re
import tomllib
from dataclasses import dataclass, field

from scara86.resources import EXAMPLES, shipped


MAX_CELLS = 100_000      # (a sweep of "dozens to thousands": past this a matrix is a mistake)


class MatrixError(ValueError):
    """A bad matrix file: the message names the file, the line where it can
    be found, the key and what is wrong."""


def _check_path(where: str, v, base: str, fallback: str | None):
    if not isinstance(v, str):
        return f"{where}: a file name (a string), not {v!r}"
    if v == "":
        return None
    path = v if os.path.isabs(v) else os.path.join(base, v)
    if os.path.exists(path) or (fallback is not None and os.path.exists(shipped(v, fallback))):
        return None
    return f"{where}: no such file {v!r} (beside the matrix{' or among the shipped examples' if fallback else ''})"


def _check_gains(where: str, v, base: str, fallback):
    # (GAIN axis, kp, ki, kd: docs/language.md's ranges)
    limits = (("axis", 1, 4), ("kp", 0, 127), ("ki", 0, 8), ("kd", 0, 127))
    if not isinstance(v, list):
        return f"{where}: a list of [axis, kp, ki, kd], not {v!r}"
    for k, g in enumerate(v):
        if not (isinstance(g, list) and len(g) == 4 and all(type(x) is int for x in g)):
            return f"{where}[{k}]: [axis, kp, ki, kd] as four whole numbers, not {g!r}"
        for x, (name, lo, hi) in zip(g, limits):
            if not lo <= x <= hi:
                return f"{where}[{k}]: {name} {x} is outside {lo}..{hi}"
    return None


def _check_payload(where: str, v, base: str, fallback):
    from scara86.sim.arm import MAX_PAYLOAD_KG
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= MAX_PAYLOAD_KG:
        return f"{where}: a payload in kg, 0 to {MAX_PAYLOAD_KG}, not {v!r}"
    return None


def _check_factor(lo: float, hi: float, what: str):
    def check(where: str, v, base: str, fallback):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            return f"{where}: {what}, {lo:g} to {hi:g}, not {v!r}"
        return None
    return check


def _check_fault(where: str, v, base: str, fallback):
    from scara86.emulator.inject import FaultError, parse
    if not isinstance(v, str):
        return f"{where}: a fault as --fault takes it (KIND TARGET [VALUE ...] [for S]), or \"\" for none, not {v!r}"
    if not v:
        return None
    try:
        f = parse(v, where)
    except FaultError as e:
        return str(e)
    if f.at is not None:
        return f"{where}: give the fault's time on the fault_at axis, not with 'at' in it"
    return None


def _check_fault_at(where: str, v, base: str, fallback):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= 1e6:
        return f"{where}: emulated seconds after power-on, 0 or more, not {v!r}"
    return None


def _ranges():
    from scara86.sim.arm import FRICTION_RANGE, PHYSICS_DT_RANGE
    return FRICTION_RANGE, PHYSICS_DT_RANGE


# axis -> (its check, the folder a bare name falls back to)
AXES = {
    "script": (_check_path, EXAMPLES),
    "main_rom": (_check_path, None),
    "servo_rom": (_check_path, None),
    "gains": (_check_gains, None),
    "payload": (_check_payload, None),
    "friction": (_check_factor(*_ranges()[0], "a factor on every joint's viscous and Coulomb friction"), None),
    "physics_dt": (_check_factor(*_ranges()[1], "the physics step in seconds"), None),
    "fault": (_check_fault, None),
    "fault_at": (_check_fault_at, None),
}


def figure_names() -> set:
    """Every figure a cell measures (servo-timing's)."""
    from scara86.tools.servotiming import COUNTS, METRICS
    return {f"{m}.{s}" for m in METRICS for s in ("count", "min", "mean", "p99", "max")} | set(COUNTS)


@dataclass
class Cell:
    name: str
    values: dict                 # axis -> value name
    params: dict                 # axis -> value (paths resolved)


@dataclass
class Matrix:
    path: str
    seconds: float
    baselines: str | None
    check: list | None
    tolerance: dict
    axes: dict                   # axis -> {value name: value}
    cells: list = field(default_factory=list)
    baseline_axes: list = field(default_factory=list)

    def baseline_name(self, cell: Cell) -> str:
        """The name of the cell's baseline (its file: NAME.json): its values on
        the baseline axes (cells that differ only on the others share it)."""
        return ",".join(f"{a}={cell.values[a]}" for a in self.baseline_axes) or "all"

    def only(self, pattern: str | None) -> list:
        """The cells whose name matches `pattern` (a regular expression; all if None)."""
        if not pattern:
            return list(self.cells)
        rx = re.compile(pattern)
        return [c for c in self.cells if rx.search(c.name)]


def _line_of(text: str, key: str) -> int | None:
    """The first line that defines `key` -- a key before its `=` or a table's
    header -- for the message (tomllib keeps no lines)."""
    k = re.escape(key)
    for rx in (rf'(?<![\w."])"?{k}"?\s*=', rf'^[ \t]*\[+[ \t]*{k}[ \t]*\]', rf'^[ \t]*\[+[ \t]*{k}\b'):
        m = re.search(rx, text, re.M)
        if m:
            return text.count("\n", 0, m.start()) + 1
    return None


def load(path: str) -> Matrix:
    """The matrix at `path`, checked; MatrixError says what and where."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise MatrixError(f"{path}: cannot read it: {e.strerror}") from None
    text = raw.decode("utf-8", errors="replace")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise MatrixError(f"{path}: not TOML: {e}") from None
    return _Checker(path, text, doc).matrix()


class _Checker:
    def __init__(self, path: str, text: str, doc: dict):
        self.path, self.text, self.doc = path, text, doc
        self.base = os.path.dirname(os.path.abspath(path))

    def fail(self, key: str, msg: str):
        line = _line_of(self.text, key)
        raise MatrixError(f"{self.path}:{line}: {msg}" if line else f"{self.path}: {msg}")

    def matrix(self) -> Matrix:
        doc = self.doc
        for k in doc:
            if k not in ("sweep", "axes", "exclude", "cell", "tolerance"):
                self.fail(k, f"unknown table [{k}] (a matrix has [sweep], [axes], [[exclude]], [[cell]], [tolerance])")
        sweep = self._table("sweep", required=True)
        for k in sweep:
            if k not in ("seconds", "baselines", "check", "baseline_axes"):
                self.fail(k, f"[sweep] {k}: unknown key (seconds, baselines, check, baseline_axes)")
        seconds = sweep.get("seconds")
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not 0 < seconds <= 3600:
            self.fail("seconds", f"[sweep] seconds: emulated seconds a cell, above 0 and at most 3600, not {seconds!r}")
        baselines = sweep.get("baselines")
        if baselines is not None and not isinstance(baselines, str):
            self.fail("baselines", f"[sweep] baselines: a folder's name, not {baselines!r}")
        names = figure_names()
        check = sweep.get("check")
        if check is not None:
            if not (isinstance(check, list) and all(isinstance(c, str) for c in check)):
                self.fail("check", f"[sweep] check: a list of figure names, not {check!r}")
            self._figures("check", check, names)
        tolerance = self._table("tolerance")
        self._figures("tolerance", list(tolerance), names)
        for k, v in tolerance.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0:
                self.fail(k, f"[tolerance] {k}: a number of 0 or more, not {v!r}")
        axes = self._axes()
        by = sweep.get("baseline_axes", list(axes))
        if not (isinstance(by, list) and all(isinstance(a, str) for a in by)):
            self.fail("baseline_axes", f"[sweep] baseline_axes: a list of axes, not {by!r}")
        for a in by:
            if a not in axes:
                self.fail("baseline_axes", f"[sweep] baseline_axes: {a!r} is not an axis of [axes] ({', '.join(axes)})")
        m = Matrix(self.path, float(seconds), os.path.join(self.base, baselines) if baselines else None,
                   check, dict(tolerance), axes, baseline_axes=[a for a in axes if a in by])
        m.cells = self._cells(axes)
        return m

    def _table(self, name: str, required: bool = False) -> dict:
        t = self.doc.get(name)
        if t is None:
            if required:
                raise MatrixError(f"{self.path}: no [{name}] table")
            return {}
        if not isinstance(t, dict):
            self.fail(name, f"{name}: a table, not {t!r}")
        return t

    def _figures(self, key: str, figs: list, names: set) -> None:
        for f in figs:
            if f not in names:
                near = sorted(n for n in names if n.split(".")[0] == f.split(".")[0])[:6]
                self.fail(f, f"[{'sweep' if key == 'check' else key}] {f}: no such figure"
                          + (f" (figures of {f.split('.')[0]}: {', '.join(near)} ...)" if near else
                             f" (the figures: {', '.join(sorted({n.rsplit('.', 1)[0] for n in names}))})"))

    def _axes(self) -> dict:
        axes = self._table("axes", required=True)
        if not axes:
            self.fail("axes", "[axes] has no axis")
        for axis, values in axes.items():
            if axis not in AXES:
                self.fail(axis, f"[axes] {axis}: unknown axis (the axes: {', '.join(AXES)})")
            if not isinstance(values, dict) or not values:
                self.fail(axis, f"[axes] {axis}: a table of named values, e.g. {axis} = {{ name = ... }}, "
                          f"not {values!r}")
            check, fallback = AXES[axis]
            for name, v in values.items():
                msg = check(f"[axes] {axis}.{name}", v, self.base, fallback)
                if msg:
                    self.fail(name, msg)
        return axes

    def _cells(self, axes: dict) -> list:
        order = list(axes)
        listed = self.doc.get("cell")
        excludes = self.doc.get("exclude", [])
        size = math.prod(len(axes[a]) for a in order)
        if listed is None and size > MAX_CELLS:
            self.fail("axes", f"[axes]: a product of {size:,} cells, over the {MAX_CELLS:,} a sweep takes "
                      "(fewer values, or [[cell]] to list them)")
        if listed is not None and excludes:
            self.fail("exclude", "[[exclude]] goes with the product; with [[cell]] list only the cells wanted")
        rows = listed if listed is not None else [dict(zip(order, combo)) for combo in
                                                   itertools.product(*(list(axes[a]) for a in order))]
        if not isinstance(rows, list) or not isinstance(excludes, list):
            self.fail("cell" if listed is not None else "exclude", "[[cell]] and [[exclude]] are arrays of tables")
        for kind, group in (("cell", listed or []), ("exclude", excludes)):
            for row in group:
                if not isinstance(row, dict):
                    self.fail(kind, f"[[{kind}]]: a table, not {row!r}")
                for a, v in row.items():
                    if a not in axes:
                        self.fail(a, f"[[{kind}]] {a}: not an axis of [axes] ({', '.join(order)})")
                    if v not in axes[a]:
                        self.fail(a, f"[[{kind}]] {a} = {v!r}: not a value of axis {a} ({', '.join(axes[a])})")
                if kind == "cell" and set(row) != set(order):
                    self.fail(kind, f"[[cell]] {row}: a cell names a value of every axis ({', '.join(order)})")
        cells, seen = [], set()
        for row in rows:
            if any(all(row.get(a) == v for a, v in ex.items()) for ex in excludes):
                continue
            name = ",".join(f"{a}={row[a]}" for a in order)
            if name in seen:
                self.fail("cell", f"[[cell]] {name} is listed twice")
            seen.add(name)
            cells.append(Cell(name, {a: row[a] for a in order}, {a: self._value(a, axes[a][row[a]]) for a in order}))
        if not cells:
            self.fail("exclude" if excludes else "axes", "the matrix has no cell (every one excluded)")
        return cells

    def _value(self, axis: str, v):
        if AXES[axis][0] is _check_path and v:
            path = v if os.path.isabs(v) else os.path.join(self.base, v)
            fallback = AXES[axis][1]
            return path if os.path.exists(path) or fallback is None else shipped(v, fallback)
        return v
