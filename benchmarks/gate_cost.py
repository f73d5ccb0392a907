"""What a call through an EPROM bank's gate costs (tools/banks.py), in 8086
clocks as the emulator counts them (timing exact to the silicon vectors):
the same function called through its gate's stub and directly in its own
bank, the difference being the gate's -- the stub, the gate stack, the far
jump, the table's jump, the return shim and its far return -- in each
direction.  And how many times the demo crosses, and what that costs it.

    python benchmarks/gate_cost.py
"""
from __future__ import annotations

import collections
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from benchmarks.realtime_factor import machine  # noqa: E402
from scara86.emulator.clock import MASTER_HZ  # noqa: E402
from scara86.emulator.console import ConsoleSession  # noqa: E402
from scara86.emulator.machine import Machine  # noqa: E402
from scara86.emulator.romimage import load  # noqa: E402
from scara86.emulator.symbols import SymbolMap  # noqa: E402
from scara86.resources import image  # noqa: E402
from scara86.tools.fwcall import FirmwareCall  # noqa: E402

# (function, its gate's stub, arguments): pure ones, so that both calls do
# the same work: a character test bank 2 calls in bank 1, the pose bank 1
# asks of bank 2's MCOM-30 (from the encoders: the same each time, at rest).
PAIRS = (("_is_digit", "_is_digit@gate2", (ord("7"),)),
         ("_arm_pose", "_arm_pose@gate1", ()))


def cost() -> list:
    m = Machine(load(image("main.rom")), symbols=SymbolMap.beside(image("main.rom")))
    assert ConsoleSession(m).run_script([], 5 * MASTER_HZ)          # up, at the prompt
    fw = FirmwareCall(m)
    out = []
    for real, stub, args in PAIRS:
        runs = {real: [], stub: []}
        for name in (real, stub) * 6:
            fw(name, *args)
            runs[name].append(fw.cycles)
        # (the least of six: a call the 10 ms tick's interrupt landed in counts the handler too)
        out.append((real, stub, min(runs[real]), min(runs[stub])))
    return out


def crossings() -> tuple:
    m = machine()
    syms = m.main.symbols
    stubs = {syms.linear(n): n for n in syms.entries if "@gate" in n}
    count = collections.Counter()
    from unicorn import UC_HOOK_CODE

    def hook(uc, addr, size, _):
        count[stubs[addr]] += 1
    for a in stubs:
        m.main.cpu.uc.hook_add(UC_HOOK_CODE, hook, begin=a, end=a)
    m.main.cpu.uc.ctl_remove_cache(0, 0x100000)
    with open(os.path.join(ROOT, "examples", "palletize.txt")) as f:
        ConsoleSession(m).run_script(f.read().splitlines(), int(70 * MASTER_HZ))
    return count, m.clock.now / MASTER_HZ, m.main.cpu.busy_cycles


def main() -> int:
    print("a call through a gate, 8086 clocks (the function's own work the same on both sides):")
    per = {}
    for real, stub, direct, gated in cost():
        per[stub[-1]] = gated - direct
        print(f"  {stub:<22} {gated:6d}   {real} in its bank {direct:6d}   the gate: {gated - direct} clocks "
              f"({(gated - direct) / 5:.1f} us at 5 MHz)")
    count, seconds, busy = crossings()
    total = sum(n * per[stub[-1]] for stub, n in count.items())
    print(f"the demo ({seconds:.2f} emulated s): {sum(count.values())} crossings, ~{total} clocks of gates, "
          f"{100 * total / busy:.1f} % of the 8086's {busy} busy clocks")
    for stub, n in count.most_common(8):
        print(f"  {n:7d}  {stub}")
    print(json.dumps({"gate_clocks": per, "demo_crossings": sum(count.values()), "demo_gate_clocks": total}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
