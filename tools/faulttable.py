"""The fault table: a sweep's fault cells (results.jsonl rows whose cell
broke a part: tools/faultwatch.py's outcome) as one table, written from
that data alone -- for the terminal, and as Markdown (docs/faults.md's).

    python -m scara86.tools.faulttable OUT/results.jsonl [--markdown]

Per cell: the fault and when, whether the controller found it, the
latency to then and to the amplifiers off (ms), how far the tool moved
after (mm; "-" for a warning, which leaves the arm working), what the
console said, whether the fault log holds it.
"""
from __future__ import annotations

import argparse
import json
import sys

COLUMNS = ("fault", "at s", "found", "found ms", "amps off ms", "moved mm", "logged", "what the controller said")


def rows_of(results: list) -> list:
    """The fault cells' rows, in the sweep's order: a tuple of COLUMNS' values."""
    out = []
    for r in results:
        f = r.get("outcome", {}).get("fault")
        if f is None:
            continue
        spec = r.get("params", {}).get("fault") or r["cell"]
        at = r.get("params", {}).get("fault_at")
        said = f.get("message") or ""
        if f.get("next_power_on"):
            said = (f["next_power_on"].get("message") or "").split("; format")[0] + " (at the next power-on)"
        stopped = f.get("stops", True)                 # (a warning leaves the arm working: nothing to measure)
        logged = "yes" if f.get("logged") else ("at the next" if f.get("next_power_on", {}).get("logged") else "no")
        out.append((spec, "-" if at is None else f"{at:g}", "yes" if f.get("detected") else "NO",
                    _num(f.get("detect_ms")), _num(f.get("amps_off_ms")),
                    _num(f.get("moved_mm")) if stopped else "-", logged,
                    said.replace("|", "/")))
    return out


def _num(v) -> str:
    return "-" if v is None else f"{v:g}"


def text(rows: list) -> str:
    widths = [max([len(c)] + [len(r[i]) for r in rows]) for i, c in enumerate(COLUMNS)]
    widths[-1] = min(widths[-1], 70)
    line = lambda vals: "  ".join(f"{v[:widths[i]]:<{widths[i]}}" for i, v in enumerate(vals)).rstrip()  # noqa: E731
    return "\n".join([line(COLUMNS), line(["-" * w for w in widths])] + [line(r) for r in rows]) + "\n"


def markdown(rows: list) -> str:
    out = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    out += ["| " + " | ".join(f"`{v}`" if i == 0 else v for i, v in enumerate(r)) + " |" for r in rows]
    return "\n".join(out) + "\n"


def summary(rows: list) -> str:
    found = sum(r[2] == "yes" for r in rows)
    moving = [r for r in rows if r[3] != "-" and r[2] == "yes"]
    worst = max((float(r[3]) for r in moving), default=None)
    return (f"{found} of {len(rows)} faults found"
            + (f"; the slowest found after {worst:g} ms" if worst is not None else "") + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="faulttable", description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="a sweep's results.jsonl")
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args(argv)
    try:
        with open(a.results) as f:
            results = [json.loads(line) for line in f if line.strip()]
    except (OSError, ValueError) as e:
        print(f"faulttable: {a.results}: {e}", file=sys.stderr)
        return 2
    rows = rows_of(results)
    sys.stdout.write((markdown if a.markdown else text)(rows) + summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
