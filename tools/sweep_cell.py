"""One cell of a sweep (tools/sweep.py): a machine built from the cell's
images, its gains typed in as a program, its script run for the matrix's
emulated seconds; what comes out of it:

- `figures`: servo-timing's (tools/servotiming.py), the same names;
- the arm carries the cell's payload (kg, on the wrist), its joints'
  friction scaled by the cell's factor, MuJoCo stepped at its physics_dt;
- `outcome`: where each block ended against its pallet cell (mm, as the
  demo reports it), the peak following error per joint (counts, the servo
  board's AX_FERR sampled as each servo tick ends), the faults, whether
  the script finished;
- with a `fault` (and `fault_at`), `outcome.fault`: whether and when the
  controller found it, when the amplifiers went off, how far the tool
  moved after, what the console said, whether the log holds it
  (tools/faultwatch.py);
- `signature`: both CPUs' clocks and instructions and the SHA-256 of the
  timing records (the interrupt and doorbell events servo-timing reads):
  the same cell gives the same signature, byte for byte;
- `wall_s`: the host's seconds (the only field that differs between two
  runs of a cell).

A cell is data in and data out (plain dicts), so that a worker process
or a Ray task can run it.
"""
from __future__ import annotations

import hashlib
import json
import time

from scara86.resources import image


FILE_AXES = ("script", "main_rom", "servo_rom")


def cell_files(params: dict) -> dict:
    """The files a cell reads, by axis: its script (if any) and its two
    images, the committed ones where the cell names none."""
    out = {"main_rom": params.get("main_rom") or image("main.rom"),
           "servo_rom": params.get("servo_rom") or image("servo.rom")}
    if params.get("script"):
        out["script"] = params["script"]
    return out


def script_lines(params: dict) -> list:
    """What the cell types: its gains as a program run first (GAIN is a
    program command), then its script."""
    from scara86.emulator.script import script_lines as parse_text
    lines = []
    if params.get("gains"):
        lines += ["EDIT GSET"] + [f"GAIN {a}, {kp}, {ki}, {kd}" for a, kp, ki, kd in params["gains"]]
        lines += ["STOP", "E", "RUN GSET"]
    if params.get("script"):
        with open(params["script"], encoding="latin-1") as f:
            lines += parse_text(f.read())
    return lines


class FollowingErrors:
    """The probe's sink that samples each axis' following error (the
    dual-port RAM's AX_FERR) as each servo tick's handler returns."""

    needs = {"ret"}

    def __init__(self, machine):
        from scara86.emulator import board as B
        self.dpram = machine.servo.dpram
        self.offsets = [B.DPRAM_LAYOUT["DP_AXIS"] + n * B.DPRAM_AXIS["AX_SIZE"] + B.DPRAM_AXIS["AX_FERR"]
                        for n in range(len(B.AXIS_NAMES))]
        self.names = B.AXIS_NAMES
        self.peak = [0] * len(self.offsets)

    def may_keep(self, rec: dict) -> bool:
        return rec.get("cpu", "i8085") == "i8085" and rec.get("line", "RST7.5") == "RST7.5"

    def record(self, rec: dict) -> None:
        if rec["kind"] == "ret" and rec["cpu"] == "i8085" and rec["line"] == "RST7.5":
            dp = self.dpram
            for n, off in enumerate(self.offsets):
                v = abs(int.from_bytes(dp[off:off + 2], "little", signed=True))
                if v > self.peak[n]:
                    self.peak[n] = v

    def close(self) -> None:
        pass


class RecordHash:
    """The probe's sink that hashes the records it is handed (as the trace
    writes them): the timing part of a run's signature."""

    needs = {"irq", "ack", "ret", "doorbell"}

    def __init__(self):
        self.h = hashlib.sha256()
        self.count = 0

    def record(self, rec: dict) -> None:
        from scara86.tools.trace import as_json
        self.h.update(as_json(rec).encode("ascii"))
        self.count += 1

    def close(self) -> None:
        pass


def arm_args(params: dict) -> dict:
    """The arm's parameters a cell sets (the others: sim/params.py's)."""
    out = {}
    if params.get("payload") is not None:
        out["payload_kg"] = float(params["payload"])
    if params.get("friction") is not None:
        out["friction"] = float(params["friction"])
    if params.get("physics_dt") is not None:
        out["physics_dt"] = float(params["physics_dt"])
    return out


def fault_spec(params: dict) -> str:
    """The cell's fault, in --fault's words ("" none)."""
    spec = params.get("fault") or ""
    if spec and params.get("fault_at") is not None:
        spec += f" at {float(params['fault_at']):g}"
    return spec


def run_cell(params: dict, seconds: float) -> dict:
    """Run one cell (its parameters as the matrix resolves them)."""
    from scara86.emulator.clock import MASTER_HZ
    from scara86.emulator.machine import Machine
    from scara86.emulator.romimage import load, load_servo
    from scara86.emulator.symbols import SymbolMap
    from scara86.sim.arm import POWER_ON_POSE, Arm
    from scara86.tools import servotiming
    from scara86.tools.demo import pallet_targets
    t0 = time.perf_counter()
    files = cell_files(params)
    main_rom, servo_rom = files["main_rom"], files["servo_rom"]
    m = Machine(load(main_rom), symbols=SymbolMap.beside(main_rom), servo_rom=load_servo(servo_rom),
                arm=Arm(initial=POWER_ON_POSE, **arm_args(params)))
    ferr, hashed = FollowingErrors(m), RecordHash()
    watch = None
    if fault_spec(params):
        from scara86.tools.faultwatch import FaultWatch
        m.inputs.fault(fault_spec(params), "the cell's fault")
        watch = FaultWatch(m)
    _, figs, session, finished = servotiming.measure(m, script_lines(params), int(seconds * MASTER_HZ),
                                                     m.main.symbols, extra=[ferr, hashed],
                                                     on_session=watch.attach if watch else None)
    blocks = m.bridge.arm.blocks_mm()
    off = [round(((x - tx) ** 2 + (y - ty) ** 2) ** 0.5, 3) for (x, y, _), (tx, ty) in zip(blocks, pallet_targets())]
    outcome = {"finished": bool(finished), "blocks_off_mm": off,
               "blocks_off_max_mm": max(off) if off else None,
               "following_error_peak": dict(zip(ferr.names, ferr.peak)),
               "faults": [str(f) for f in m.faults]}
    if watch is not None:
        outcome["fault"] = watch.result()
    cpu, core = m.main.cpu, m.servo.cpu
    signature = {"i8086": [cpu.cycles, cpu.busy_cycles, cpu.instructions],
                 "i8085": [core.cycles, core.instructions],
                 "timing_records": hashed.count, "timing_hash": hashed.h.hexdigest()}
    m.power_off()
    return {"figures": servotiming.flat(figs), "outcome": outcome, "signature": signature,
            "wall_s": round(time.perf_counter() - t0, 3)}


def result_key(params: dict, seconds: float, version: str) -> str:
    """The hash a cell's result is stored under: its images' contents, its
    parameters and seconds, the emulator's version -- a changed image runs
    its cells again, nothing else does."""
    h = hashlib.sha256()
    files = cell_files(params)
    for axis in ("main_rom", "servo_rom", "script"):
        if axis in files:
            with open(files[axis], "rb") as f:
                h.update(axis.encode() + b"\0" + hashlib.sha256(f.read()).digest())
    h.update(json.dumps({"gains": params.get("gains") or [], "arm": arm_args(params), "fault": fault_spec(params),
                         "seconds": seconds, "version": version},
                        sort_keys=True).encode())
    return h.hexdigest()[:24]
