"""The servo interrupt's duration, in 8085 T-states, against its period.

All four axes under closed-loop control with the arm in MuJoCo, moving
on setpoints interpolated from the dual-port RAM ring until it runs dry:
prints the shortest, mean and longest tick, and the longest as a share of
the 6144-T-state (2 ms) period; then the 8085's whole load (tick and
foreground) over the same run.

    python benchmarks/servo_isr.py
"""
from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from scara86.emulator import board as B  # noqa: E402
from tests.firmware.test_servo_loop import every_axis_moving  # noqa: E402
from scara86.tools.servotiming import isr_durations  # noqa: E402


def main() -> int:
    r = every_axis_moving()
    d = isr_durations(r.m, 115)
    worst = max(d)
    print(f"servo tick ISR, 4 axes closed loop, {len(d)} ticks (7 ring segments, then dry): "
          f"min {min(d)}, mean {sum(d) / len(d):.0f}, "
          f"max {worst} T-states")
    print(f"  worst case {100 * worst / B.SERVO_TICK_COUNT:.0f} % of the {B.SERVO_TICK_COUNT}-T-state period"
          f" ({worst / 3.072:.0f} us of 2000)")
    c = r.m.servo.cpu
    print(f"  the 8085 busy {100 * c.busy_cycles / c.cycles:.0f} % of the time since reset (tick + foreground)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
