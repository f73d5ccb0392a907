"""A sweep's report.html: one page, nothing fetched -- the results' table
and, for each checked figure, its value against each swept axis (a point
per cell, the regressed ones marked), drawn with matplotlib into the page
as PNG data.
"""
from __future__ import annotations

import base64
import html
import io

# (the figures drawn when the matrix checks none: what a servo regression moves)
DEFAULT_FIGURES = ("servo.duration.max", "servo.duration.mean", "servo.latency.max", "main.latency.max")


def _plot(rows: list, axis: str, values: list, figure: str) -> str:
    """A PNG (base64) of `figure` against `axis`'s values, a point a cell."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(4.2, 2.8), dpi=90)
    for x, name in enumerate(values):
        for r in rows:
            if r["values"].get(axis) != name or figure not in r.get("figures", {}):
                continue
            bad = any(g["figure"] == figure for g in r["regressions"])
            ax.plot(x, r["figures"][figure], "x" if bad else "o", color="#c0392b" if bad else "#2c3e50",
                    markersize=7 if bad else 5, alpha=0.8)
    ax.set_xticks(range(len(values)), values, rotation=20, fontsize=8)
    ax.set_xlim(-0.5, len(values) - 0.5)
    ax.set_xlabel(axis, fontsize=8)
    ax.set_title(figure, fontsize=9)
    ax.tick_params(labelsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def write(path: str, matrix, rows: list) -> None:
    figures = list(matrix.check or DEFAULT_FIGURES)
    # (the axes these cells vary on, with the values they have: --only may leave some out)
    present = {a: [v for v in matrix.axes[a] if any(r["values"].get(a) == v for r in rows)] for a in matrix.axes}
    swept = [a for a, vals in present.items() if len(vals) > 1]
    e = html.escape
    out = ["<!doctype html><html><head><meta charset='utf-8'>",
           f"<title>sweep {e(matrix.path)}</title>",
           "<style>body{font:13px sans-serif;margin:1.5em}table{border-collapse:collapse}"
           "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}td:first-child{text-align:left}"
           ".regressed,.error,.nobaseline{background:#fadbd8}.pass{background:#d5f5e3}"
           "img{margin:4px;border:1px solid #eee}</style></head><body>",
           f"<h1>sweep: {e(matrix.path)}</h1>",
           f"<p>{len(rows)} cells of {matrix.seconds:g} emulated s; "
           f"{sum(1 for r in rows if r['status'] == 'pass')} passed, "
           f"{sum(1 for r in rows if r['status'] not in ('pass', 'ran'))} not.  A cross marks a regressed figure.</p>",
           "<table><tr><th>cell</th><th>status</th><th>wall s</th>"
           + "".join(f"<th>{e(f)}</th>" for f in figures) + "<th>regressed</th></tr>"]
    for r in rows:
        cls = r["status"].replace(" ", "")
        cells = "".join(f"<td>{e(str(r.get('figures', {}).get(f, '-')))}</td>" for f in figures)
        regressed = ", ".join(g["figure"] for g in r["regressions"]) or r.get("error", "")
        out.append(f"<tr class='{cls}'><td>{e(r['cell'])}</td><td>{e(r['status'])}</td>"
                   f"<td>{r.get('wall_s', 0):.1f}</td>{cells}<td>{e(regressed)}</td></tr>")
    out.append("</table>")
    for axis in swept:
        out.append(f"<h2>against {e(axis)}</h2><div>")
        for f in figures:
            out.append(f"<img alt='{e(f)} against {e(axis)}' "
                       f"src='data:image/png;base64,{_plot(rows, axis, present[axis], f)}'>")
        out.append("</div>")
    out.append("</body></html>")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(out) + "\n")
