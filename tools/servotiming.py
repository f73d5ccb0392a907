"""Servo timing: the interrupt figures of both boards, and a regression check.

    scara86 servo-timing [--script FILE] [--seconds S] [--servo-rom F] [--json]
                         [--baseline B.json] [--update-baseline] [--plot OUT.png]

Measured from the probe's records (`emulator/probe.py`), so on any pair of
images, with or without symbol maps:

    servo.latency    the 8155's timer edge on RST 7.5 to the tick handler's
                     first instruction (after the 12-T-state restart)
    servo.duration   the acknowledge to the return that restores the PC and
                     SP the acknowledge saved (found by the stack)
    servo.period     between consecutive handler starts
    main.latency / main.duration / main.period    the same for the 8086's
                     10 ms tick (IRQ0; the return is its IRET)
    doorbell.seen    T-states the 8085 had run past an OUT C0h when its
                     RST 6.5 rose (0 to one instruction: the ring is exact)
    doorbell.round_trip   OUT C0h to the next IRQ3 at the 8259A
    irq3.seen        8086 clocks it had run past an IRQ3 pulse when the pulse
                     arrived (the skew between the boards, docs/dpram.md)
    irq3.latency     the IRQ3 pulse to the 8086's handler's first instruction
    ring.stands      times the 8085 found the setpoint ring empty (DP_RDRY)
    ring.underruns   moves the 8086's planner counted as starved (seg_starved,
                     where the main ROM's symbol map names it)

Each timing figure: count, min, mean, p99, max (in the CPU's clocks: 8085
T-states, 8086 clocks; and in us) and a histogram.

A baseline is a JSON file (`--update-baseline` writes one):

    {"format": "scara86-servo-timing-baseline/1",
     "run": {"script": "...", "seconds": 12.0},
     "figures": {"servo.duration.max": {"value": 4762, "tol": 48, "worse": "higher"}, ...}}

A figure regresses when it is worse than `value` by more than `tol`
("higher": larger is worse; "either": any change beyond tol).  Exit 0 when
every figure holds, 1 naming each that regressed and by how much, 2 on bad
input (an unreadable baseline, a script, a ROM).
"""
from __future__ import annotations

import json
import math
import os
import sys

from scara86.emulator import board as B
from scara86.resources import BASELINES, EXAMPLES, shipped

BASELINE_FORMAT = "scara86-servo-timing-baseline/1"
ACK_RESTART_T = 12                     # 8085A: the RST x.5 / TRAP restart (i8085.ACK_RESTART)
HIST_BINS = 16

# Figures whose physics allows a spread: their default tolerance is that
# bound, not 1 %.  The doorbell is seen within one 8085 instruction (a CALL,
# 18 T-states); an IRQ3 that answers it and finds the 8086 running waits for
# the end of the answer's short quantum (docs/dpram.md), so a firmware
# change that moves the 8086's work around moves these by up to that much.
def _quantum_clocks() -> int:
    from scara86.emulator.machine import ANSWER_QUANTUM
    return ANSWER_QUANTUM // B.CPU8086.ticks


BOUNDS = {"doorbell.seen": lambda: 18, "irq3.seen": _quantum_clocks, "irq3.latency": _quantum_clocks,
          "doorbell.round_trip": _quantum_clocks}

# figure -> (CPU whose clocks it counts, which way is worse)
METRICS = {
    "servo.latency": ("i8085", "higher"),
    "servo.duration": ("i8085", "higher"),
    "servo.period": ("i8085", "either"),
    "main.latency": ("i8086", "higher"),
    "main.duration": ("i8086", "higher"),
    "main.period": ("i8086", "either"),
    "doorbell.seen": ("i8085", "higher"),
    "doorbell.round_trip": ("i8086", "higher"),
    "irq3.seen": ("i8086", "higher"),
    "irq3.latency": ("i8086", "higher"),
}
COUNTS = ("ring.stands", "ring.underruns")


class TimingSink:
    """The probe's sink that turns records into the figures' samples."""

    needs = {"irq", "ack", "ret", "doorbell"}

    def __init__(self, machine):
        from scara86.emulator.cpu.i8086_defs import INTR_CLOCKS
        self.machine = machine
        self.intr_clocks = INTR_CLOCKS
        self.tpc = {"i8086": machine.main.cpu.tpc}
        if machine.servo is not None:
            self.tpc["i8085"] = machine.servo.cpu.tpc
        self.samples = {k: [] for k in METRICS}
        self.ticks = []                        # per servo tick: (start tick, duration T, latency T)
        self._edge = {}                        # line -> tick of its last rise
        self._ack = {}                         # (cpu, line) -> tick of the open acknowledge
        self._last_start = {}
        self._bells = []                       # OUT C0h ticks awaiting an IRQ3
        self._irq3 = []                        # IRQ3 pulses awaiting the 8086's acknowledge
        self.stands = 0
        self._rdry = None

    def _clocks(self, cpu, ticks):
        return ticks // self.tpc[cpu]

    def record(self, rec: dict) -> None:
        k, cpu = rec["kind"], rec["cpu"]
        t = rec["tick"]
        if k == "irq":
            line = rec["line"]
            if rec["level"]:
                self._edge[line] = t
                if line == "RST6.5" and self._bells and cpu == "i8085":
                    seen = rec["cycle"] * self.tpc["i8085"] - self._bells[-1]
                    self.samples["doorbell.seen"].append(max(seen, 0) // self.tpc["i8085"])
                if line == "IRQ3":
                    for bell in self._bells:
                        self.samples["doorbell.round_trip"].append(self._clocks("i8086", t - bell))
                    self._bells.clear()
                    self._irq3.append(t)
                    self.samples["irq3.seen"].append(max(rec["cycle"] * self.tpc["i8086"] - t, 0) // self.tpc["i8086"])
        elif k == "io":
            if rec["dev"] == "doorbell" and rec["dir"] == "w":
                self._bells.append(t)
        elif k == "ack":
            line = rec["line"]
            self._ack[(cpu, line)] = t
            if cpu == "i8085" and line == "RST7.5":
                first = t + ACK_RESTART_T * self.tpc[cpu]
                self._span("servo", cpu, line, first)
            elif cpu == "i8086" and line == "IRQ0":
                self._span("main", cpu, line, t + self.intr_clocks * self.tpc[cpu])
            elif cpu == "i8086" and line == "IRQ3":
                first = t + self.intr_clocks * self.tpc[cpu]
                for pulse in self._irq3:
                    self.samples["irq3.latency"].append(self._clocks(cpu, first - pulse))
                self._irq3.clear()
        elif k == "ret":
            start = self._ack.pop((cpu, rec["line"]), None)
            if start is None:
                return
            if cpu == "i8085" and rec["line"] == "RST7.5":
                d = self._clocks(cpu, t - start)
                self.samples["servo.duration"].append(d)
                self.ticks[-1][1] = d
                self._count_stands()
            elif cpu == "i8086" and rec["line"] == "IRQ0":
                self.samples["main.duration"].append(self._clocks(cpu, t - start))

    def _span(self, name, cpu, line, first):
        edge = self._edge.get(line)
        if edge is not None and edge <= first:
            self.samples[f"{name}.latency"].append(self._clocks(cpu, first - edge))
        last = self._last_start.get(name)
        if last is not None:
            self.samples[f"{name}.period"].append(self._clocks(cpu, first - last))
        self._last_start[name] = first
        if name == "servo":
            lat = self.samples["servo.latency"][-1] if edge is not None and edge <= first else None
            self.ticks.append([first, None, lat])

    def _count_stands(self):
        v = self.machine.servo.dpram[B.DPRAM_LAYOUT["DP_RDRY"]]
        if self._rdry is not None:
            self.stands += (v - self._rdry) & 0xFF
        self._rdry = v

    def close(self) -> None:
        pass


# --- figures ----------------------------------------------------------------
def _stats(values: list) -> dict:
    if not values:
        return {"count": 0}
    s = sorted(values)
    p99 = s[min(len(s) - 1, math.ceil(0.99 * len(s)) - 1)]
    lo, hi = s[0], s[-1]
    width = max(1, math.ceil((hi - lo + 1) / HIST_BINS))
    nbins = math.ceil((hi - lo + 1) / width)
    edges = [lo + k * width for k in range(nbins + 1)]
    counts = [0] * nbins
    for v in s:
        counts[(v - lo) // width] += 1
    return {"count": len(s), "min": lo, "mean": round(sum(s) / len(s), 2), "p99": p99, "max": hi,
            "histogram": {"edges": edges, "counts": counts}}


def figures(sink: TimingSink, underruns: int | None) -> dict:
    out = {}
    for name, (cpu, _) in METRICS.items():
        st = _stats(sink.samples[name])
        st["unit"] = "T-states" if cpu == "i8085" else "8086 clocks"
        hz = (B.CPU8085 if cpu == "i8085" else B.CPU8086).hz
        st["us"] = {k: round(st[k] * 1e6 / hz, 3) for k in ("min", "mean", "p99", "max") if k in st}
        out[name] = st
    out["ring.stands"] = {"count": sink.stands}
    out["ring.underruns"] = {"count": underruns} if underruns is not None else {"count": None}
    return out


def flat(figs: dict) -> dict:
    """The scalar figures a baseline holds: 'servo.duration.max' -> 4762."""
    out = {}
    for name in METRICS:
        f = figs[name]
        for k in ("count", "min", "mean", "p99", "max"):
            if k in f:
                out[f"{name}.{k}"] = f[k]
    for name in COUNTS:
        if figs[name]["count"] is not None:
            out[name] = figs[name]["count"]
    return out


def _worse(name: str) -> str:
    if name in COUNTS:
        return "higher"
    if name.endswith(".count"):
        return "either"
    return METRICS[name.rsplit(".", 1)[0]][1]


def make_baseline(figs: dict, run: dict, old: dict | None = None) -> dict:
    """A baseline of these figures.  Tolerances and directions come from the
    `old` baseline where it has the figure (an engineer's edits survive an
    update), else the defaults: 1 % (at least one clock) for timings, the
    physical bound for the figures of BOUNDS, one for the number of samples
    (the run's end may cut a handler), none for the ring's counts."""
    kept = (old or {}).get("figures", {})
    out = {}
    for name, v in flat(figs).items():
        if name in kept:
            out[name] = {"value": v, "tol": kept[name]["tol"], "worse": kept[name].get("worse", "higher")}
            continue
        base = name.rsplit(".", 1)[0]
        if name in COUNTS:
            tol = 0
        elif name.endswith(".count"):
            tol = 1
        elif base in BOUNDS:
            tol = BOUNDS[base]()
        else:
            tol = max(1, math.ceil(abs(v) * 0.01))
        out[name] = {"value": v, "tol": tol, "worse": _worse(name)}
    return {"format": BASELINE_FORMAT, "run": run, "figures": out}


def baseline_text(doc: dict) -> str:
    """A baseline as JSON with one line per figure, for reading and diffs."""
    rows = [f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in doc["figures"].items()]
    return ("{\n" f' "format": {json.dumps(doc["format"])},\n' f' "run": {json.dumps(doc["run"])},\n'
            ' "figures": {\n' + ",\n".join(rows) + "\n }\n}\n")


class BaselineError(ValueError):
    pass


def load_baseline(path: str) -> dict:
    try:
        with open(path) as f:
            doc = json.load(f)
    except OSError as e:
        raise BaselineError(f"cannot read baseline {path}: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise BaselineError(f"baseline {path}: not JSON (line {e.lineno}: {e.msg})") from None
    if not isinstance(doc, dict) or doc.get("format") != BASELINE_FORMAT or not isinstance(doc.get("figures"), dict):
        raise BaselineError(f"baseline {path}: not a servo-timing baseline (format {BASELINE_FORMAT!r} "
                            "with a 'figures' object)")
    for name, f in doc["figures"].items():
        if not (isinstance(f, dict) and isinstance(f.get("value"), (int, float)) and isinstance(f.get("tol"), (int,
                                                                                                               float))
                and f.get("worse", "higher") in ("higher", "either")):
            raise BaselineError(f"baseline {path}: figure {name!r} needs a numeric value and tol, "
                                "and worse 'higher' or 'either'")
    return doc


def check(figs: dict, baseline: dict) -> list:
    """The figures that regressed: (name, measured, baseline value, tolerance, excess)."""
    now = flat(figs)
    bad = []
    for name, f in baseline["figures"].items():
        v = now.get(name)
        if v is None:
            bad.append((name, None, f["value"], f["tol"], None))
            continue
        d = v - f["value"]
        if (f.get("worse",
                  "higher") == "higher" and d > f["tol"]) or (f.get("worse") == "either" and abs(d) > f["tol"]):
            bad.append((name, v, f["value"], f["tol"], d))
    return bad


def text_report(figs: dict) -> str:
    lines = [f"{'figure':22} {'unit':12} {'count':>7} {'min':>9} {'mean':>10} {'p99':>9} {'max':>9}"
             f"   {'min us':>9} {'max us':>9}"]
    for name in METRICS:
        f = figs[name]
        if not f["count"]:
            lines.append(f"{name:22} {f['unit']:12} {0:7}")
            continue
        lines.append(f"{name:22} {f['unit']:12} {f['count']:7} {f['min']:9} {f['mean']:10} {f['p99']:9} {f['max']:9}"
                     f"   {f['us']['min']:9} {f['us']['max']:9}")
    for name in COUNTS:
        c = figs[name]["count"]
        lines.append(f"{name:22} {'':12} {'n/a' if c is None else c:>7}")
    lines.append("")
    for name in ("servo.duration", "main.duration"):
        f = figs[name]
        if not f["count"]:
            continue
        lines.append(f"{name} histogram ({f['unit']}):")
        h = f["histogram"]
        peak = max(h["counts"])
        for k, n in enumerate(h["counts"]):
            bar = "#" * (0 if not n else max(1, round(40 * n / peak)))
            lines.append(f"  {h['edges'][k]:>7} - {h['edges'][k + 1] - 1:<7} {n:7}  {bar}")
        lines.append("")
    return "\n".join(lines)


def plot(sink: TimingSink, figs: dict, path: str) -> None:
    """Histograms of the four interrupt figures and the servo ticks' timeline."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(12, 10))
    grid = fig.add_gridspec(3, 4)
    for k, name in enumerate(("servo.duration", "servo.latency", "main.duration", "main.latency")):
        ax = fig.add_subplot(grid[0, k])
        data = sink.samples[name]
        if data:
            ax.hist(data, bins=min(40, max(1, len(set(data)))), color="tab:blue" if "servo" in name else "tab:orange")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel(figs[name]["unit"])
        ax.set_ylabel("count")
    from scara86.emulator.clock import MASTER_HZ
    ticks = [tk for tk in sink.ticks if tk[1] is not None]
    ax = fig.add_subplot(grid[1, :])
    ax.plot([tk[0] / MASTER_HZ for tk in ticks], [tk[1] for tk in ticks], ".", ms=2, label="handler duration")
    ax.axhline(B.SERVO_TICK_COUNT, color="red", lw=0.8, label=f"the period ({B.SERVO_TICK_COUNT} T)")
    ax.set_ylim(0, B.SERVO_TICK_COUNT * 1.1)
    ax.set_ylabel("8085 T-states")
    ax.set_title("every servo tick (RST 7.5): the handler's duration")
    ax.legend(loc="lower right", fontsize=8)
    ax = fig.add_subplot(grid[2, :], sharex=ax)
    lat = [tk for tk in ticks if tk[2] is not None]
    ax.plot([tk[0] / MASTER_HZ for tk in lat], [tk[2] for tk in lat], ".", ms=2, color="tab:green")
    ax.set_ylabel("8085 T-states")
    ax.set_xlabel("emulated time (s)")
    ax.set_title("its latency: timer edge to the handler's first instruction")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- running ----------------------------------------------------------------
def measure(machine, lines, limit_ticks: int, symbols=None, extra=(), on_session=None):
    """Run `machine` through the script `lines` (typed at its prompts) for at
    most `limit_ticks`, the probe handing its records to `extra` sinks too
    (a sweep's), `on_session(session)` called before it starts; return
    (sink, figures, session, whether the script finished)."""
    from scara86.emulator.console import ConsoleSession
    from scara86.emulator.probe import Probe
    sink = TimingSink(machine)
    probe = Probe(machine, [sink, *extra])
    session = ConsoleSession(machine)
    if on_session is not None:
        on_session(session)
    done = session.run_script(lines, limit_ticks) if lines else True
    if machine.clock.now < limit_ticks:
        machine.run(limit_ticks)
    probe.close()
    underruns = None
    if symbols is not None and "_seg_starved" in symbols:
        underruns = int.from_bytes(machine.main.read_symbol("_seg_starved", 2), "little")
    return sink, figures(sink, underruns), session, done


def isr_durations(machine, ticks: int) -> list:
    """Run `machine` until `ticks` more servo interrupts have completed;
    return each one's T-states, acknowledge to return."""
    from scara86.emulator.probe import Probe
    sink = TimingSink(machine)
    probe = Probe(machine, [sink])
    try:
        while len(sink.samples["servo.duration"]) < ticks:
            machine.run(machine.clock.now + machine.quantum)     # (Machine.run flushes the probe)
    finally:
        probe.close()
    return sink.samples["servo.duration"][:ticks]


def main(args) -> int:
    """`scara86 servo-timing` (its arguments parsed by tools/cli.py)."""
    from scara86.emulator.clock import MASTER_HZ
    from scara86.emulator.romimage import ROMError
    from scara86.tools.session import _fail, _machine
    from scara86.emulator.script import ScriptError, parse
    lines = []
    if args.script:
        try:
            from scara86.emulator.script import script_lines
            lines = script_lines(open(shipped(args.script, EXAMPLES), encoding="latin-1").read())
        except OSError as e:
            return _fail(f"servo-timing: cannot read script {args.script}: {e.strerror}")
        try:
            parse(lines, args.script)
        except ScriptError as e:
            return _fail(f"servo-timing: {e}")
    baseline = old = None
    if args.baseline and not args.update_baseline:
        try:
            baseline = load_baseline(shipped(args.baseline, BASELINES))
        except BaselineError as e:
            return _fail(f"servo-timing: {e}")
    elif args.update_baseline and args.baseline and os.path.exists(args.baseline):
        try:
            old = load_baseline(args.baseline)
        except BaselineError as e:
            return _fail(f"servo-timing: --update-baseline: {e} (remove it to start afresh)")
    if args.update_baseline and not args.baseline:
        return _fail("servo-timing: --update-baseline needs --baseline FILE to write")
    try:
        machine = _machine(args)
    except ROMError as e:
        return _fail(str(e))
    if machine.servo is None:
        return _fail("servo-timing: needs the servo board (--servo-rom none leaves it out)")
    sink, figs, _, _ = measure(machine, lines, int(args.seconds * MASTER_HZ), machine.main.symbols)
    machine.power_off()
    if args.plot:
        plot(sink, figs, args.plot)
    run = {"script": args.script, "seconds": args.seconds}
    status = 0
    bad = []
    if args.update_baseline:
        text = baseline_text(make_baseline(figs, run, old))
        try:
            with open(args.baseline, "w") as f:
                f.write(text)
        except OSError as e:
            return _fail(f"servo-timing: cannot write {args.baseline}: {e.strerror}")
    elif baseline is not None:
        bad = check(figs, baseline)
        status = 1 if bad else 0
    if args.json:
        out = {"run": run, "figures": figs}
        if baseline is not None:
            out["regressions"] = [{"figure": n, "measured": v, "baseline": b, "tol": tol, "excess": d}
                                  for n, v, b, tol, d in bad]
        print(json.dumps(out, indent=1))
    else:
        sys.stdout.write(text_report(figs))
        if args.update_baseline:
            print(f"baseline written: {args.baseline}")
        elif baseline is not None:
            if bad:
                for n, v, b, tol, d in bad:
                    if v is None:
                        print(f"REGRESSED {n}: not measured in this run (baseline {b})")
                    else:
                        print(f"REGRESSED {n}: {v:g} against the baseline's {b:g}: {d:+g} "
                              f"(tolerance {tol:g})")
            else:
                print(f"all {len(baseline['figures'])} figures within {args.baseline}")
    for f in machine.faults:
        print(f"scara86: {f}", file=sys.stderr)
    return status
