"""`scara86 sweep MATRIX.toml`: a matrix of runs (tools/sweep_matrix.py),
each cell a deterministic single-threaded run (tools/sweep_cell.py), on
every core of this machine or on a Ray cluster (tools/sweep_engines.py);
each checked against its servo-timing baseline.

    scara86 sweep MATRIX.toml [-j N | --ray auto|HOST:PORT] [--out DIR] [--only PATTERN] [--resume]
                  [--update-baselines]

Writes into DIR (default: MATRIX.out beside where it is run):
  results.jsonl   a line a cell, in the matrix's order: its values and
                  parameters (images by hash), the figures, the outcome,
                  the signature, the wall time, its regressions
  junit.xml       a testcase a cell (a failure names the figure, the
                  baseline's value and the excess): what CI systems read
  report.html     one page, nothing fetched: the table, and each checked
                  figure against each swept axis (regressions marked)
  faults.md       with a fault axis: the fault table (tools/faulttable.py):
                  each fault, found or not, how fast, how far the arm moved
  cells/KEY.json  each cell's result under the hash of its images,
                  parameters, seconds and the emulator's version
                  (--resume runs only the cells without one)
and prints a table.  Exit 0: every cell within its baseline; 1: some
regressed, failed or had no baseline (listed); 2: a bad matrix or option.
Ctrl-C keeps every finished cell and says how many are left.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import threading
import time
from xml.sax.saxutils import quoteattr

from scara86.tools.sweep_cell import cell_files, result_key
from scara86.tools.sweep_matrix import MatrixError, load


def version() -> str:
    """The emulator's version as far as a result depends on it: the hash of
    the code's files (a changed core runs every cell again)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    h = hashlib.sha256()
    for folder in ("emulator", "sim", "tools"):
        base = os.path.join(root, folder)
        for dirpath, dirs, files in sorted(os.walk(base)):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(files):
                if name.endswith(".py"):
                    with open(os.path.join(dirpath, name), "rb") as f:
                        h.update(name.encode() + hashlib.sha256(f.read()).digest())
    return h.hexdigest()[:16]


def _baseline_of(matrix, cell):
    from scara86.tools.servotiming import load_baseline
    if matrix.baselines is None:
        return None
    path = os.path.join(matrix.baselines, matrix.baseline_name(cell) + ".json")
    return load_baseline(path) if os.path.exists(path) else None


def regressions(matrix, base: dict, result) -> list:
    """(figure, measured, baseline, tol, excess) of the cell's checked figures
    outside their tolerance (the matrix's [tolerance] over its baseline's)."""
    from scara86.tools.servotiming import check
    figs = dict(base["figures"])
    if matrix.check is not None:
        figs = {k: v for k, v in figs.items() if k in matrix.check}
    for k, tol in matrix.tolerance.items():
        if k in figs:
            figs[k] = {**figs[k], "tol": tol}
    return check(_nested(result["figures"]), {**base, "figures": figs})


def _nested(flat: dict) -> dict:
    """servo-timing's figures in its nested form (what check and
    make_baseline take) from their flat names."""
    from scara86.tools.servotiming import COUNTS, METRICS
    out = {name: {} for name in METRICS}
    out.update({name: {"count": flat.get(name)} for name in COUNTS})
    for name, v in flat.items():
        if name not in COUNTS:
            group, stat = name.rsplit(".", 1)
            out[group][stat] = v
    return out


def _status(matrix, cell, result) -> tuple:
    if "error" in result:
        return "error", []
    if matrix.baselines is None:
        return "ran", []
    base = _baseline_of(matrix, cell)
    if base is None:
        return "no baseline", []
    bad = regressions(matrix, base, result)
    return ("regressed" if bad else "pass"), bad


def _image_hashes(params: dict) -> dict:
    files = cell_files(params)
    out = {}
    for axis in ("main_rom", "servo_rom"):
        with open(files[axis], "rb") as f:
            out[axis] = hashlib.sha256(f.read()).hexdigest()[:16]
    return out


class _Progress:
    """Cells done / not passed / left and the time to go: a bar at a
    terminal (rich), a line a cell otherwise (a CI log)."""

    def __init__(self, total: int):
        self.total, self.bad = total, 0
        self.bar = None
        if sys.stderr.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
            self.bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[bad]} not passed"), TimeRemainingColumn(),
                                transient=False)
            self.task = self.bar.add_task("cells", total=total, bad=0)

    def __enter__(self):
        if self.bar is not None:
            self.bar.start()
        return self

    def done(self, n: int, name: str, status: str, wall: float) -> None:
        self.bad += status not in ("pass", "ran")
        if self.bar is not None:
            self.bar.update(self.task, completed=n, bad=self.bad)
            if status not in ("pass", "ran"):
                self.bar.console.print(f"{name}: {status}")
        else:
            print(f"[{n}/{self.total}] {name}: {status}, {wall:.1f} s", file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False


def write_junit(path: str, matrix, rows: list) -> None:
    name = os.path.splitext(os.path.basename(matrix.path))[0]
    failures = sum(1 for r in rows if r["status"] in ("regressed", "no baseline"))
    errors = sum(1 for r in rows if r["status"] == "error")
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuite name={quoteattr(name)} tests="{len(rows)}" failures="{failures}" errors="{errors}" '
           f'time="{sum(r.get("wall_s", 0) for r in rows):.3f}">']
    for r in rows:
        out.append(f'  <testcase classname={quoteattr(name)} name={quoteattr(r["cell"])} '
                   f'time="{r.get("wall_s", 0):.3f}">')
        if r["status"] == "regressed":
            for g in r["regressions"]:
                msg = (f"{g['figure']}: {g['measured']} against the baseline's {g['baseline']}: "
                       f"{g['excess']:+g} (tolerance {g['tol']:g})" if g["measured"] is not None else
                       f"{g['figure']}: not measured (baseline {g['baseline']})")
                out.append(f"    <failure message={quoteattr(msg)} type=\"regression\"/>")
        elif r["status"] == "no baseline":
            out.append('    <failure message="no baseline for this cell (--update-baselines writes one)" '
                       'type="no-baseline"/>')
        elif r["status"] == "error":
            out.append(f'    <error message={quoteattr(r["error"])}/>')
        out.append("  </testcase>")
    out.append("</testsuite>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def table(rows: list) -> str:
    w = max([len(r["cell"]) for r in rows] + [4])
    head = f"{'cell':<{w}} {'status':<12} {'wall s':>7} {'servo.dur.max':>13} {'main.lat.max':>12} {'blocks off':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        f = r.get("figures", {})
        off = r.get("outcome", {}).get("blocks_off_max_mm")
        lines.append(f"{r['cell']:<{w}} {r['status']:<12} {r.get('wall_s', 0):7.1f} "
                     f"{f.get('servo.duration.max', '-'):>13} {f.get('main.latency.max', '-'):>12} "
                     f"{'-' if off is None else f'{off:.2f}':>10}")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scara86 sweep", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 2)[2])
    ap.add_argument("matrix", help="the matrix file (TOML: tools/sweep_matrix.py, docs/sweep.md)")
    ap.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1,
                    help="cells at a time, one process each (default: the cores, %(default)s)")
    ap.add_argument("--out", help="the folder for results.jsonl, junit.xml and the cells' cache "
                    "(default: MATRIX.out here)")
    ap.add_argument("--only", metavar="PATTERN", help="only the cells whose name matches this regular expression")
    ap.add_argument("--resume", action="store_true", help="run only the cells without a stored result")
    ap.add_argument("--ray", metavar="auto|HOST:PORT",
                    help="run the cells as Ray tasks: auto starts or joins a local Ray instance, HOST:PORT "
                    "joins that cluster (pip install '.[cluster]'; docs/sweep.md)")
    ap.add_argument("--update-baselines", action="store_true",
                    help="write each cell's figures as its baseline (the matrix's baselines folder)")
    a = ap.parse_args(argv)
    try:
        matrix = load(a.matrix)
        cells = matrix.only(a.only)
        if not cells:
            raise MatrixError(f"{a.matrix}: --only {a.only!r} matches no cell")
    except (MatrixError, ValueError) as e:     # (re.error is a ValueError too)
        print(f"scara86 sweep: {e}", file=sys.stderr)
        return 2
    if a.jobs < 1:
        print("scara86 sweep: -j takes 1 or more", file=sys.stderr)
        return 2
    if a.update_baselines and matrix.baselines is None:
        print(f"scara86 sweep: {a.matrix}: --update-baselines needs [sweep] baselines = FOLDER", file=sys.stderr)
        return 2
    import signal
    if threading.current_thread() is threading.main_thread():
        # (Ctrl-C is the sweep's own: it keeps what finished; `scara86`'s
        # start-up handler would end it with nothing written)
        signal.signal(signal.SIGINT, signal.default_int_handler)
    from scara86.tools.servotiming import BaselineError
    try:
        for c in cells:
            _baseline_of(matrix, c)            # (a bad baseline is said before anything runs)
    except BaselineError as e:
        print(f"scara86 sweep: {e}", file=sys.stderr)
        return 2
    out = a.out or os.path.splitext(os.path.basename(a.matrix))[0] + ".out"
    store = os.path.join(out, "cells")
    try:
        os.makedirs(store, exist_ok=True)
    except OSError as e:
        print(f"scara86 sweep: --out {out}: cannot make {store}: {e.strerror}", file=sys.stderr)
        return 2
    ver = version()
    keys = {c.name: result_key(c.params, matrix.seconds, ver) for c in cells}
    results = {}
    statuses = {}                     # cell -> (status, regressions), each worked out once
    if a.resume:
        for c in cells:
            p = os.path.join(store, keys[c.name] + ".json")
            if os.path.exists(p):
                try:
                    with open(p) as f:
                        stored = json.load(f)
                except (OSError, ValueError) as e:
                    print(f"scara86 sweep: {p}: a stored result that cannot be read ({e}): its cell runs again",
                          file=sys.stderr)
                    continue
                if isinstance(stored, dict) and isinstance(stored.get("figures"), dict):
                    results[c.name] = stored
                else:
                    print(f"scara86 sweep: {p}: not a cell's result: its cell runs again", file=sys.stderr)
    todo = [c for c in cells if c.name not in results]
    where = f"on Ray ({a.ray})" if a.ray else f"{min(a.jobs, max(len(todo), 1))} at a time"
    print(f"scara86 sweep: {len(cells)} cells, {len(todo)} to run, {where}"
          + (f" ({len(cells) - len(todo)} stored)" if a.resume else ""), file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    interrupted = False
    if todo:
        try:
            from scara86.tools import sweep_engines
            run = (sweep_engines.ray_engine(todo, matrix.seconds, a.ray) if a.ray else
                   sweep_engines.local(todo, matrix.seconds, a.jobs))
            with _Progress(len(todo)) as progress:
                for n, (c, res) in enumerate(run, 1):
                    results[c.name] = res
                    if "error" not in res:
                        with open(os.path.join(store, keys[c.name] + ".json"), "w") as f:
                            json.dump(res, f)
                    statuses[c.name] = _status(matrix, c, res)
                    progress.done(n, c.name, statuses[c.name][0], res.get("wall_s", 0))
        except KeyboardInterrupt:
            interrupted = True
        except (RuntimeError, ConnectionError) as e:        # (--ray: no Ray, or no cluster at the address)
            print(f"scara86 sweep: {e}", file=sys.stderr)
            return 2
    rows = []
    for c in cells:
        if c.name not in results:
            continue
        res = results[c.name]
        status, bad = statuses.get(c.name) or _status(matrix, c, res)    # (a stored cell: checked now)
        rows.append({"cell": c.name, "values": c.values, "key": keys[c.name],
                     "params": {**{k: v for k, v in c.params.items() if k not in ("main_rom", "servo_rom")},
                                "images": _image_hashes(c.params)},
                     **res, "status": status,
                     "regressions": [{"figure": n, "measured": v, "baseline": b, "tol": tol, "excess": d}
                                     for n, v, b, tol, d in bad]})
    with open(os.path.join(out, "results.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(r, sort_keys=True) + "\n")
    write_junit(os.path.join(out, "junit.xml"), matrix, rows)
    if rows:
        from scara86.tools import sweep_report
        sweep_report.write(os.path.join(out, "report.html"), matrix, rows)
    sys.stdout.write(table(rows))
    _fault_table(rows, out)
    if interrupted:
        left = len(cells) - len(rows)
        print(f"scara86 sweep: interrupted: {len(rows)} of {len(cells)} cells kept in {out}, {left} left "
              "(run again with --resume for them)", file=sys.stderr)
        return 130
    if a.update_baselines:
        _update_baselines(matrix, cells, results, a.matrix)
        names = {matrix.baseline_name(c) for c in cells if c.name in results and "error" not in results[c.name]}
        print(f"scara86 sweep: {len(names)} baselines written into {matrix.baselines}", file=sys.stderr)
        return 0
    bad = [r for r in rows if r["status"] not in ("pass", "ran")]
    for r in bad:
        what = "; ".join(g["figure"] for g in r["regressions"]) or r.get("error") or r["status"]
        print(f"scara86 sweep: {r['cell']}: {r['status']}: {what}", file=sys.stderr)
    print(f"scara86 sweep: {len(rows) - len(bad)} of {len(rows)} cells passed in "
          f"{time.perf_counter() - t0:.1f} s; {out}/results.jsonl, {out}/junit.xml", file=sys.stderr)
    return 1 if bad else 0


def _fault_table(rows: list, out: str) -> None:
    """The fault cells (a matrix with a fault axis) as their own table:
    printed after the cells' one, and as Markdown in OUT/faults.md."""
    from scara86.tools import faulttable
    found = faulttable.rows_of(rows)
    if not found:
        return
    sys.stdout.write("\n" + faulttable.text(found) + faulttable.summary(found))
    with open(os.path.join(out, "faults.md"), "w") as f:
        f.write(faulttable.markdown(found) + "\n" + faulttable.summary(found))


def _update_baselines(matrix, cells, results, matrix_path) -> None:
    from scara86.tools.servotiming import baseline_text, load_baseline, make_baseline
    os.makedirs(matrix.baselines, exist_ok=True)
    written = set()
    for c in cells:
        res = results.get(c.name)
        if res is None or "error" in res:
            continue
        path = os.path.join(matrix.baselines, matrix.baseline_name(c) + ".json")
        if path in written:
            continue                       # (a cell of the same baseline came first: the matrix's order)
        written.add(path)
        old = load_baseline(path) if os.path.exists(path) else None
        run = {"matrix": os.path.basename(matrix_path), "cell": c.name, "seconds": matrix.seconds}
        with open(path, "w") as f:
            f.write(baseline_text(make_baseline(_nested(res["figures"]), run, old)))


if __name__ == "__main__":
    sys.exit(main())
