"""What the native paths share, declared once, below the CPUs, the chips
and the physics: whether the native paths run at all, numba's pointer
intrinsic, and the layout of the state arrays more than one of them reads
and writes in place.

- The 8085's native loop (cpu/i8085_native.py) carries out the servo I/O
  block's register accesses itself, and the physics' native stepper
  (sim/stepper.py) puts encoder counts and switches into it and takes the
  DAC codes out: both work on `ServoIO.regs` (chips/servo_io.py), whose
  rows and offsets are these.
- `pointer_to` turns an address into a typed pointer inside numba code
  (the 8086's shared table, MuJoCo's arrays); `external` names a C
  function by its address, so that compiled code calling it can be cached.

The board hands the arrays to the cores and the bridge when it wires them
(emulator/servoboard.py); this module holds only their shape.
"""
from __future__ import annotations

import contextlib
import os

from . import jitcache

try:
    import numba
    from numba.core import types
    jitcache.install()       # before any project function is decorated with cache=True
except ImportError:          # pragma: no cover - numba is a dependency; the reference paths stand alone
    import importlib.util
    if importlib.util.find_spec("numba") is not None:
        # Installed, but its import failed: a stop signal that landed inside
        # its extension's start-up comes out as this ImportError.  Raised,
        # never taken for "no numba" (the run would go on, slower, silently).
        raise
    numba = None

from . import board as B


# --- which path runs ---------------------------------------------------------
def enabled() -> bool:
    return numba is not None and os.environ.get("SCARA86_REFERENCE", "") in ("", "0")


@contextlib.contextmanager
def path(reference: bool):
    """CPUs made inside take the reference (Python) path, or the native one."""
    old = os.environ.get("SCARA86_REFERENCE")
    os.environ["SCARA86_REFERENCE"] = "1" if reference else "0"
    try:
        yield
    finally:
        if old is None:
            del os.environ["SCARA86_REFERENCE"]
        else:
            os.environ["SCARA86_REFERENCE"] = old


# --- numba ----------------------------------------------------------------------
def pointer_to(item):
    """The typer of a numba intrinsic: an int64 address as a pointer to
    `item` (a numba type), for carray over memory known by its address
    (here the shared array; sim/stepper.py's MuJoCo arrays)."""
    def typer(typingctx, src):
        sig = types.CPointer(item)(src)

        def codegen(cgctx, builder, sig, args):
            return builder.inttoptr(args[0], cgctx.get_value_type(sig.return_type))
        return sig, codegen
    return typer


def external(name: str, sig, fn):
    """A C function known only by its address in this process (a Unicorn
    entry point, a ctypes callback into Python: `fn`, a ctypes function),
    callable from compiled code by `name`.  A ctypes function used in compiled code is its address frozen
    into the code, which numba will not cache; a name is bound when cached
    code is loaded, so bound here first (at import, before any function
    calling it is compiled or loaded), every process its own address."""
    import ctypes

    import llvmlite.binding as llvm
    llvm.add_symbol(name, ctypes.cast(fn, ctypes.c_void_p).value)
    return types.ExternalFunction(name, sig)


# --- the servo I/O block's registers (ServoIO.regs) ------------------------------
# The block's layout is the board description's (board.SERVO_IO_REGS ...).
AXES = B.AXIS_NAMES + ("GRIP",)
assert AXES.index("GRIP") == B.GRIP_SLOT
SLOT = B.SIO_SLOT
SLOT_REGS = tuple(what for _, what in B.SERVO_IO_REGS)      # the names the I/O trace shows
ENC_LO, ENC_HI, DAC_LO, DAC_HI, SWITCHES, AMP, CLEAR = range(len(SLOT_REGS))
DOORBELL_LATCH = B.SIO_DOORBELL_OFF
IRQ_TO_MAIN = B.SIO_IRQ_MAIN_OFF
CONTROL_REGS = {DOORBELL_LATCH: "doorbell latch", IRQ_TO_MAIN: "IRQ3 to the main board"}
DAC_ZERO = B.DAC_ZERO
VOLTS_PER_LSB = B.DAC_VOLTS_PER_STEP
AMP_BITS = B.AMP_ON | B.AMP_BRAKE_OFF

# The block's state is one array (`ServoIO.regs`), a row per kind and a
# column per axis slot, so that the 8085's native loop
# (cpu/i8085_native.py) and the physics' stepper (sim/stepper.py) reads and writes the registers it may touch in
# place: the encoder counters and their latches, the DAC bytes, switches,
# amplifier bytes; the doorbell latch in row ROW_DOORBELL, column 0; the
# amplifiers' supply (1: on, the E-stop chain closed) in row ROW_POWER.
ROW_COUNT, ROW_LATCH, ROW_DAC_LOW, ROW_DAC, ROW_SWITCHES, ROW_AMP, ROW_DOORBELL, ROW_POWER = range(8)


def dac_code(low: int, high: int) -> int:
    """The 12-bit code the converter latches from its two bytes (high: bits 8-11)."""
    return (high & 0x0F) << 8 | low


def code_volts(code: int) -> float:
    """What the converter puts out for a 12-bit code (offset binary)."""
    return (code - DAC_ZERO) * VOLTS_PER_LSB
