"""`scara86 warm`: compile the native paths into the user's cache ahead of
the first run (make's install step runs it), so that the first demo is as
fast as the second (emulator/jitcache.py says where and by what key)."""
from __future__ import annotations

import sys
import time

# Emulated time the warm-up runs: past the boot's handshake with the servo
# board (~0.45 s), so that every compiled path has been called -- the 8085's
# loop, its physics steps and their after-step, the 8086's block, IN and
# multiply hooks, the dual-port RAM's callbacks.  (0.05 s left two of them
# to the first run; after 1 s the demo compiles nothing: tests/emulator/
# test_jitcache.py checks a boot past the handshake.)
WARM_SECONDS = 1.0
PRUNE_DAYS = 30               # a version's compiled code no run has used this long goes (jitcache.prune)


def cmd_warm(args) -> int:
    from scara86.emulator import jitcache, native
    if not native.enabled():
        print("scara86 warm: the native paths are off (SCARA86_REFERENCE or no numba): nothing to compile",
              file=sys.stderr)
        return 0
    todo = jitcache.missing()
    t0 = time.perf_counter()
    from scara86.emulator.machine import Machine
    from scara86.emulator.romimage import load, load_servo
    from scara86.emulator.symbols import SymbolMap
    from scara86.resources import image
    from scara86.sim.arm import Arm, POWER_ON_POSE
    m = Machine(load(image("main.rom")), symbols=SymbolMap.beside(image("main.rom")),
                servo_rom=load_servo(image("servo.rom")), arm=Arm(initial=POWER_ON_POSE))
    m.run_seconds(WARM_SECONDS)
    m.power_off()
    left = jitcache.missing()
    if left:
        print(f"scara86 warm: could not keep compiled code for {', '.join(left)} in {jitcache.cache_dir()} "
              "(not writable?): each run compiles it", file=sys.stderr)
        return 1
    what = f"compiled {len(todo)} modules" if todo else "already compiled"
    gone = jitcache.prune(PRUNE_DAYS)
    pruned = f"; {len(gone)} folders of versions unused for {PRUNE_DAYS} days removed" if gone else ""
    print(f"scara86 warm: {what} in {time.perf_counter() - t0:.1f} s; kept in {jitcache.cache_dir()}{pruned}",
          file=sys.stderr)
    return 0
