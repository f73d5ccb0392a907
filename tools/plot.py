"""scara86 plot: each joint's setpoint against its measured position over
time, the following error and the DAC volts, from a --vcd or a --trace.

    scara86 plot FILE.vcd|FILE.jsonl [-o OUT.png] [--axes J1,J2] [--from S] [--to S]

From the VCD (tools/vcd.py): the servo.Jn signals dac, position and
setpoint.  From the trace (tools/trace.py): the same three rebuilt from
its records -- the 8085's writes of AX_ACTUAL (four bytes) and AX_SETPT
(two) into the dual-port RAM, and of the DAC's two bytes into the servo
I/O block -- so a trace filtered down to other devices has nothing to plot
(the error says so).  Position and setpoint are in encoder counts, as the
servo loop sees them, with degrees (mm for Z) on the right at the drive's
counts per unit; the error is setpoint - position.  A window (--from,
--to) with no samples in it is an error that says where the file runs.
"""
from __future__ import annotations

import argparse
import json
import sys
import zlib

from scara86.emulator import board as B
from scara86.emulator.chips import servo_io as SIO
from scara86.tools.trace import open_text

SIGNALS = ("position", "setpoint", "dac")


class PlotError(ValueError):
    pass


def from_vcd(path: str) -> dict:
    """{(axis, signal): ([t_s], [value])} of the servo.Jn signals."""
    ids, scope, out, t = {}, [], {}, 0.0
    with open(path, encoding="latin-1") as f:
        for number, line in enumerate(f, 1):
            w = line.split()
            if not w:
                continue
            if w[0] == "$scope":
                scope.append(w[2])
            elif w[0] == "$upscope":
                scope.pop()
            elif w[0] == "$var":
                if len(scope) == 2 and scope[0] == "servo" and w[4] in SIGNALS:
                    ids[w[3]] = (scope[1], w[4])
            elif w[0].startswith("#"):
                t = int(w[0][1:]) / 1e9
            elif w[0][0] in "rb" and len(w) == 2 and w[1] in ids:
                try:
                    v = float(w[0][1:]) if w[0][0] == "r" else _signed(w[0][1:], ids[w[1]][1])
                except ValueError:
                    raise PlotError(f"{path}:{number}: not a VCD value: {line.strip()!r}") from None
                ts, vs = out.setdefault(ids[w[1]], ([], []))
                ts.append(t)
                vs.append(v)
    if not ids:
        raise PlotError(f"{path}: no servo.J1-J4 dac/position/setpoint signals (a scara86 --vcd file?)")
    return out


def _signed(bits: str, signal: str) -> int:
    width = 32 if signal == "position" else 16
    v = int(bits, 2)
    return v - (1 << width) if v >> (width - 1) & 1 and len(bits) >= width else v


def from_trace(path: str) -> dict:
    """The same series, rebuilt from a --trace file's records."""
    out, fields, dac_low = {}, {}, {}
    fmt = {"AX_ACTUAL": ("position", 4), "AX_SETPT": ("setpoint", 2)}
    with open_text(path) as f:
        for number, line in enumerate(f, 1):
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                raise PlotError(f"{path}:{number}: not a JSON record (a scara86 --trace file?)") from None
            if rec.get("kind") != "mem" or rec.get("cpu") != "i8085" or rec.get("dir") != "w":
                continue
            t, reg, dev = rec["t_ns"] / 1e9, rec.get("reg", ""), rec.get("dev", "")
            if dev == "dual-port RAM":
                axis, _, field = reg.partition(" ")
                name, _, k = field.partition("+")
                if axis in B.AXIS_NAMES and name in fmt:
                    signal, size = fmt[name]
                    buf = fields.setdefault((axis, signal), [0] * size)
                    buf[int(k or 0)] = rec["value"]
                    if int(k or 0) == size - 1:          # (the last byte: the value is whole)
                        v = int.from_bytes(bytes(buf), "little", signed=True)
                        _add(out, (axis, signal), t, v)
            elif dev.startswith("servo I/O "):
                slot = SIO.AXES.index(dev[len("servo I/O "):])
                if slot >= len(B.AXIS_NAMES):
                    continue
                if reg == SIO.SLOT_REGS[SIO.DAC_LO]:
                    dac_low[slot] = rec["value"]
                elif reg == SIO.SLOT_REGS[SIO.DAC_HI]:
                    volts = SIO.code_volts(SIO.dac_code(dac_low.get(slot, 0), rec["value"]))
                    _add(out, (B.AXIS_NAMES[slot], "dac"), t, volts)
    if not out:
        raise PlotError(f"{path}: no servo positions, setpoints or DAC writes in it (a trace filtered "
                        "to other devices? trace the 8085's dual-port RAM and DAC, or give a --vcd)")
    return out


def _add(out, key, t, v) -> None:
    ts, vs = out.setdefault(key, ([], []))
    ts.append(t)
    vs.append(v)


def load(path: str) -> dict:
    with open_text(path) as f:
        head = f.read(64).lstrip()
    return from_trace(path) if head.startswith("{") else from_vcd(path)


def tracking(series: dict, axis: str) -> tuple:
    """(times, setpoint, error) at every change of the setpoint or the
    position (both held between).  The error as the servo loop takes it:
    the 16-bit setpoint against the position's low 16 bits, the difference
    signed (right across a wrap); the setpoint drawn in the position's
    32-bit counts, position + error."""
    changes = sorted([(t, 0, v) for t, v in zip(*series.get((axis, "setpoint"), ([], [])))]
                     + [(t, 1, v) for t, v in zip(*series.get((axis, "position"), ([], [])))])
    now, ts, sps, errs = [None, None], [], [], []
    for t, which, v in changes:
        now[which] = v
        if None not in now:
            e = ((now[0] - now[1] + 0x8000) & 0xFFFF) - 0x8000
            ts.append(t)
            sps.append(now[1] + e)
            errs.append(e)
    return ts, sps, errs


def units(axis: str) -> tuple:
    """(counts per unit, unit) of a joint: its encoder's counts a motor
    turn through the gear or the ball screw (sim/params.py) -- degrees for
    a hinge, mm for the quill."""
    from scara86.sim.params import DEG, DRIVES
    d = next(d for d in DRIVES if d.name == axis)
    return (d.counts_per_unit * DEG, "deg") if d.kind == "hinge" else (d.counts_per_unit / 1000, "mm")


def span(series: dict, axes) -> tuple:
    """The first and last time any of these axes' signals has."""
    ts = [t for (a, _), (times, _) in series.items() if a in axes for t in times[:1] + times[-1:]]
    if not ts:
        raise PlotError(f"no samples of {', '.join(axes)} in it")
    return min(ts), max(ts)


def in_window(series: dict, axes, t0=None, t1=None) -> int:
    """The samples of these axes between t0 and t1 (an error if none: a
    window outside the run draws nothing)."""
    if t0 is not None and t1 is not None and t0 >= t1:
        raise PlotError(f"--from {t0:g} is not before --to {t1:g}")
    n = sum(1 for (a, _), (times, _) in series.items() if a in axes
            for t in times if (t0 is None or t >= t0) and (t1 is None or t <= t1))
    if not n:
        lo, hi = span(series, axes)
        raise PlotError(f"no samples from {'the start' if t0 is None else f'{t0:g} s'} to "
                        f"{'the end' if t1 is None else f'{t1:g} s'}: the file runs from {lo:.3f} s to {hi:.3f} s")
    return n


def draw(series: dict, out: str, axes, t0=None, t1=None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lo, hi = span(series, axes)
    lo, hi = max(lo, t0) if t0 is not None else lo, min(hi, t1) if t1 is not None else hi

    def window(ts, vs):
        # (a signal holds its value between changes: the one before the
        # window starts it, and the last is drawn on to the window's end)
        before = [v for t, v in zip(ts, vs) if t < lo]
        keep = ([(lo, before[-1])] if before else []) + [(t, v) for t, v in zip(ts, vs) if lo <= t <= hi]
        if keep and keep[-1][0] < hi:
            keep.append((hi, keep[-1][1]))
        return [t for t, _ in keep], [v for _, v in keep]
    fig, grid = plt.subplots(len(axes), 3, figsize=(15, 3.2 * len(axes)), squeeze=False, sharex=True)
    for row, axis in zip(grid, axes):
        ts, sps, errs = tracking(series, axis)
        pos, sp = window(*series.get((axis, "position"), ([], []))), window(ts, sps)
        per, unit = units(axis)
        # (the position wide and pale beneath, the setpoint thin and dashed
        # on top: where they agree, both are seen)
        row[0].step(*pos, where="post", label="position", color="tab:blue", linewidth=3.0, alpha=0.45, zorder=2)
        row[0].step(*sp, where="post", label="setpoint", color="tab:orange", linewidth=1.2, linestyle="--",
                    zorder=3)
        row[0].set_ylabel(f"{axis}\ncounts")
        row[0].legend(loc="best", fontsize=8)
        row[1].step(*window(ts, errs), where="post", color="tab:red")
        row[1].set_ylabel("following error, counts")
        for a in row[:2]:
            side = a.secondary_yaxis("right", functions=(lambda c, k=per: c / k, lambda u, k=per: u * k))
            side.set_ylabel(f"{unit} ({per:.5g} counts/{unit})", fontsize=8)
        row[2].step(*window(*series.get((axis, "dac"), ([], []))), where="post", color="tab:green")
        row[2].set_ylabel("DAC, V")
        for a in row:
            a.grid(True, alpha=0.3)
    for a in grid[-1]:
        a.set_xlabel("emulated time, s")
    grid[0][0].set_title("setpoint and position")
    grid[0][1].set_title("following error (setpoint - position)")
    grid[0][2].set_title("DAC output")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scara86 plot", description=__doc__.split("\n\n")[0])
    ap.add_argument("file", help="a --vcd FILE.vcd or a --trace FILE.jsonl")
    ap.add_argument("-o", "--output", default="servo.png", help="the picture (PNG; default servo.png)")
    ap.add_argument("--axes", default=",".join(B.AXIS_NAMES), help="which joints, e.g. J1,J2 (default all)")
    ap.add_argument("--from", dest="t0", type=float, help="from this emulated second")
    ap.add_argument("--to", dest="t1", type=float, help="to this emulated second")
    args = ap.parse_args(argv)
    axes = [a.strip().upper() for a in args.axes.split(",") if a.strip()]
    bad = [a for a in axes if a not in B.AXIS_NAMES]
    if bad:
        print(f"scara86 plot: unknown axis {bad[0]} (the joints: {', '.join(B.AXIS_NAMES)})", file=sys.stderr)
        return 2
    try:
        series = load(args.file)
        n = in_window(series, axes, args.t0, args.t1)
        draw(series, args.output, axes, args.t0, args.t1)
    except (EOFError, zlib.error):
        print(f"scara86 plot: {args.file}: the compressed trace ends short (the run was stopped before "
              "it closed the file)", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"scara86 plot: {e.filename or args.file}: {e.strerror or e}", file=sys.stderr)
        return 2
    except PlotError as e:
        print(f"scara86 plot: {e}", file=sys.stderr)
        return 2
    print(f"scara86 plot: {args.output}: {', '.join(axes)} from {args.file} ({n} samples"
          f"{'' if args.t0 is None and args.t1 is None else ' in the window'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
