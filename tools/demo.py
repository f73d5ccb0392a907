"""The demonstration: `scara86 demo` (the README's first command).

The palletizing program of examples/palletize.txt, typed at the console
(homing, two taught locations, the program, RUN), and then where each
block ended up against its pallet cell, measured in MuJoCo.
"""
from __future__ import annotations

import math

from scara86.resources import example

DEMO_PROGRAM = example("palletize.txt")


def pallet_targets() -> list:
    """Where each feeder block belongs on the pallet (mm): block k comes from
    feeder row k // 3, column k % 3 and goes to the same cell of the pallet."""
    from scara86.sim import params as P
    px, py = P.PALLET
    return [(1000 * (px + (k % 3) * P.PALLET_PITCH), 1000 * (py + (k // 3) * P.PALLET_PITCH)) for k in range(9)]


def block_report(robot: dict) -> str:
    lines = ["", "block  ended at x, y, z (mm)          pallet cell (mm)   off by"]
    for k, ((x, y, z), (tx, ty)) in enumerate(zip(robot["blocks_mm"], pallet_targets())):
        off = math.hypot(x - tx, y - ty)
        lines.append(f"  {k}    {x:8.2f} {y:8.2f} {z:6.2f}      {tx:6.1f} {ty:6.1f}      {off:5.2f} mm")
    return "\n".join(lines) + "\n"


def demo_summary(rep: dict) -> str:
    """After the demo's transcript: where the blocks went, and how fast."""
    text = block_report(rep["robot"]) if "robot" in rep else ""
    return text + (f"\n{rep['emulated_s']:.1f} s of the controller's time in {rep['wall_s']:.1f} s "
                   f"(x{rep['emulated_s'] / max(rep['wall_s'], 1e-9):.2f} real time)\n")


def run_demo(args) -> int:
    from scara86.emulator.romimage import ROMError
    from scara86.tools.boot import run_script
    from scara86.tools.session import _fail
    args.script = None
    try:
        with open(DEMO_PROGRAM) as f:
            from scara86.emulator.script import script_lines
            lines = script_lines(f.read())
    except OSError as e:
        return _fail(f"demo: cannot read its program: {e}")
    try:
        return run_script(args, lines, summary=demo_summary)
    except ROMError as e:
        return _fail(str(e))
