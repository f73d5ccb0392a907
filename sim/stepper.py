"""A physics step's arithmetic, and the whole step as native code.

Per axis, every step (sim/bridge.py's ServoBridge: the data path from the
I/O block's DAC and amplifier rows to the joints and back):
- `before_step`: the brakes, then each joint's effort from the DAC's volts;
- MuJoCo's mj_step;
- `after_step`: the encoder counts and the home and limit switches.
Both read the fault table `f` (one row per axis, the F_ columns below):
the parts broken on purpose (emulator/inject.py sets the table) act here,
where the parts are -- an encoder's counter, a converter's output, an
amplifier's output stage and its fault line, the Z brake, the switches, a
bearing's drag -- never in either board's firmware or memory.
The two kernels are compiled by numba (or run as plain Python without it:
the same operations in the same order either way, so the same floats).

`advance` runs whole steps without Python: the kernels and mj_step itself,
reached through its C address, on the arrays MuJoCo and the bridge own,
named by their addresses in the step's context array `ph` (its slots
below).  It stops, and leaves the step to the bridge's Python, where
Python must see it: the gripper's valve switched (the arm's actuators are
set from Python), or the part sensor's beam changed (the work cell's
observer runs at that step's time).  The 8085's native loop calls it
through `STEP` (a C function pointer in the servo board's pending array:
i8085_native.P_STEP_FN) when a step falls due at an access of the I/O
block, so the arm keeps pace with the servo loop without a return to
Python.  Nothing here imports MuJoCo: the bridge gives the addresses.
"""
from __future__ import annotations

import math


from scara86.emulator import board as B
from scara86.emulator import native as shared

from . import params as P

try:
    import numba
    from numba import carray, types
    from numba.extending import intrinsic
except ImportError:          # pragma: no cover - numba is a dependency; the kernels run as Python without it
    numba = None

BRAKE_DAMPING = 1.0e5     # N s/m, integrated implicitly by MuJoCo
BRAKE_STIFFNESS = 1.0e6   # N/m about where the brake caught: 0.03 mm under the quill's weight

# Per-axis constants in DRIVE columns (ServoBridge._drive_table); a caught
# quill position is NaN while free.
(K_SLIDE, K_KT, K_AMP_GAIN, K_GEAR, K_VISCOUS, K_DYN_BRAKE, K_COUNTS, K_HOME, K_LOWEST, K_HIGHEST, K_QADR,
 K_VADR, K_ACT, K_Q0, NK) = range(15)
_AMP_ON, _AMP_BRAKE_OFF = B.AMP_ON, B.AMP_BRAKE_OFF
_SW_HOME, _SW_LOWER, _SW_UPPER = B.SW_HOME, B.SW_LOWER, B.SW_UPPER
_ROW_COUNT, _ROW_SWITCHES, _ROW_DAC, _ROW_AMP = shared.ROW_COUNT, shared.ROW_SWITCHES, shared.ROW_DAC, shared.ROW_AMP
_ROW_POWER = shared.ROW_POWER
_DAC_ZERO, _VOLTS_PER_LSB = shared.DAC_ZERO, shared.VOLTS_PER_LSB
_SW_AMP_FAULT = B.SW_AMP_FAULT
_GRIP_SLOT = B.GRIP_SLOT

# The fault table's columns (int64, one row per axis; all 0: nothing broken).
#   F_ENC     the encoder: ENC_OK, ENC_DEAD (no counts: the counter holds;
#             when it counts again it goes on from there, the counts moved
#             meanwhile lost), ENC_STUCK (the counter's output reads F_ARG),
#             ENC_NOISY (each reading off by a random -F_ARG..+F_ARG)
#   F_OFFS    counts the counter is off the joint by (a jump, dead time)
#   F_DAC     1: the converter's output stuck at code F_DAC_CODE
#   F_AMP     1: the amplifier tripped (no output; its fault line made)
#   F_BRAKE   1: the Z brake does not release
#   F_SW_ON, F_SW_OFF   switch bits stuck made / stuck open
#   F_DRAG    extra viscous drag at the joint, in 1e-6 N m s/rad (N s/m for Z)
#   F_RNG     the noise's generator state (31 bits)
(F_ENC, F_ARG, F_OFFS, F_DAC, F_DAC_CODE, F_AMP, F_BRAKE, F_SW_ON, F_SW_OFF, F_DRAG, F_RNG, NF) = range(12)
ENC_OK, ENC_DEAD, ENC_STUCK, ENC_NOISY = range(4)
DRAG_UNIT = 1e-6
_EYE_RANGE = P.PART_EYE_RANGE
_jit = numba.njit(cache=True) if numba is not None else (lambda f: f)


@_jit
def before_step(k, f, regs, qpos, ctrl, damping, caught, dyn):
    """The brakes (Z's grip, the arm joints' dynamic brake), then every
    joint's effort: Drive.joint_effort of the converter's volts while the
    amplifier is on (and has not tripped), less the brake's grip on a
    caught quill."""
    n = k.shape[0]
    for i in range(n):
        amp = regs[_ROW_AMP, i] if regs[_ROW_POWER, i] != 0 else 0     # (no supply: as if all off, brake applied)
        v = int(k[i, K_VADR])
        drag = f[i, F_DRAG] * DRAG_UNIT
        if k[i, K_SLIDE] != 0:
            braked = (amp & _AMP_BRAKE_OFF) == 0 or f[i, F_BRAKE] != 0
            if braked and math.isnan(caught[i]):
                caught[i] = qpos[int(k[i, K_QADR])]
            elif not braked:
                caught[i] = math.nan
            damping[v] = BRAKE_DAMPING if braked else k[i, K_VISCOUS] + drag
        else:
            off = 1 if (amp & _AMP_ON) == 0 or f[i, F_AMP] != 0 else 0
            if off != dyn[i] or drag != 0.0:             # (dyn -1: the drag just ended, write it back)
                dyn[i] = off
                damping[v] = k[i, K_VISCOUS] + (k[i, K_DYN_BRAKE] if off else 0.0) + drag
    for i in range(n):
        e = 0.0
        if regs[_ROW_AMP, i] & _AMP_ON and f[i, F_AMP] == 0 and regs[_ROW_POWER, i] != 0:
            code = f[i, F_DAC_CODE] if f[i, F_DAC] != 0 else regs[_ROW_DAC, i]
            volts = (code - _DAC_ZERO) * _VOLTS_PER_LSB
            motor_torque = k[i, K_KT] * k[i, K_AMP_GAIN] * volts
            if k[i, K_SLIDE] != 0:
                e = motor_torque * 2 * math.pi * k[i, K_GEAR]
            else:
                e = motor_torque * k[i, K_GEAR]
        if k[i, K_SLIDE] != 0 and not math.isnan(caught[i]):
            e -= BRAKE_STIFFNESS * (qpos[int(k[i, K_QADR])] - caught[i])      # the brake's grip
        ctrl[int(k[i, K_ACT])] = e


@_jit
def after_step(k, f, regs, qpos):
    """Encoder counts (16-bit, from where the arm stood at power-on) and
    the home and limit switches, from the joints; then what a broken part
    makes of them."""
    for i in range(k.shape[0]):
        q = qpos[int(k[i, K_QADR])]
        true = round((q - k[i, K_Q0]) * k[i, K_COUNTS])
        mode = f[i, F_ENC]
        if mode == ENC_DEAD:
            f[i, F_OFFS] = regs[_ROW_COUNT, i] - true     # (the counter holds: the offset grows by what it missed)
        elif mode == ENC_STUCK:
            regs[_ROW_COUNT, i] = f[i, F_ARG] & 0xFFFF
        elif mode == ENC_NOISY:
            # One draw a step from ANSI C's example rand() (X3.159-1989, 4.10.2.2):
            # 31 bits, so no product leaves int64 and Python gives the same numbers.
            x = (f[i, F_RNG] * 1103515245 + 12345) & 0x7FFFFFFF
            f[i, F_RNG] = x
            noise = (x >> 16) % (2 * f[i, F_ARG] + 1) - f[i, F_ARG]
            regs[_ROW_COUNT, i] = (true + f[i, F_OFFS] + noise) & 0xFFFF
        else:
            regs[_ROW_COUNT, i] = (true + f[i, F_OFFS]) & 0xFFFF
        home = q <= k[i, K_HOME] if k[i, K_SLIDE] != 0 else q >= k[i, K_HOME]
        sw = ((_SW_HOME if home else 0) | (_SW_LOWER if q < k[i, K_LOWEST] else 0)
              | (_SW_UPPER if q > k[i, K_HIGHEST] else 0) | (_SW_AMP_FAULT if f[i, F_AMP] != 0 else 0))
        regs[_ROW_SWITCHES, i] = (sw | f[i, F_SW_ON]) & ~f[i, F_SW_OFF]


def beam_seen(distance: float) -> bool:
    """The part sensor's output for the rangefinder's reading (m; -1: nothing)."""
    return 0.0 <= distance < _EYE_RANGE


# The step's context `ph` (int64): the schedule, what the kernels work on
# (addresses, with the sizes that shape them), and the flags Python keeps.
(NEXT, TICK, STEPS, FAST, GRIPPED, PART, EYE, STOPPED, AT,
 FN, MODEL, DATA, KTAB, NAXES, REGS, NROWS, NCOLS, QPOS, NQ, CTRL, NU, DAMP, NV, CAUGHT, DYN,
 SENSOR, NSENSOR, FTAB, NPH) = range(29)
# STOPPED: why `advance` left the last step to Python.
GO_ON, GRIP_SWITCHED, BEAM_CHANGED = 0, 1, 2
NOT_YET = -1         # `advance`'s answer when it stopped (else: the next step's tick)


if numba is not None:
    from scara86.emulator.native import pointer_to
    _f64p = intrinsic(pointer_to(types.float64))      # (an address as a float64 / int64 pointer)
    _i64p = intrinsic(pointer_to(types.int64))

    @intrinsic
    def _call_mj_step(typingctx, fn, model, data):
        """void fn(const mjModel*, mjData*), all three given as addresses."""
        sig = types.void(fn, model, data)

        def codegen(cgctx, builder, sig, args):
            from llvmlite import ir
            voidp = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [voidp, voidp])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(f, [builder.inttoptr(args[1], voidp), builder.inttoptr(args[2], voidp)])
            return cgctx.get_dummy_value()
        return sig, codegen

    @numba.njit(cache=True)
    def advance(ph, upto):
        """Every step due at or before master tick `upto`, each whole: the
        next step's tick, or NOT_YET where Python must take over (ph[STOPPED]
        says why: the valve switched -- nothing of that step done; the beam
        changed -- that step done, at ph[AT], its observer still to run)."""
        if ph[FAST] == 0:
            ph[STOPPED] = GRIP_SWITCHED           # (nothing done: Python's own steps)
            return NOT_YET
        k = carray(_f64p(ph[KTAB]), (ph[NAXES], NK))
        f = carray(_i64p(ph[FTAB]), (ph[NAXES], NF))
        regs = carray(_i64p(ph[REGS]), (ph[NROWS], ph[NCOLS]))
        qpos = carray(_f64p(ph[QPOS]), (ph[NQ],))
        ctrl = carray(_f64p(ph[CTRL]), (ph[NU],))
        damping = carray(_f64p(ph[DAMP]), (ph[NV],))
        caught = carray(_f64p(ph[CAUGHT]), (ph[NAXES],))
        dyn = carray(_i64p(ph[DYN]), (ph[NAXES],))
        sensor = carray(_f64p(ph[SENSOR]), (ph[NSENSOR],))
        eye = ph[EYE]
        while ph[NEXT] <= upto:
            closed = 1 if regs[_ROW_AMP, _GRIP_SLOT] & _AMP_ON else 0
            if closed != ph[GRIPPED]:
                ph[STOPPED] = GRIP_SWITCHED
                return NOT_YET
            before_step(k, f, regs, qpos, ctrl, damping, caught, dyn)
            _call_mj_step(ph[FN], ph[MODEL], ph[DATA])
            after_step(k, f, regs, qpos)
            ph[STEPS] += 1
            at = ph[NEXT]
            ph[NEXT] = at + ph[TICK]
            if eye >= 0:
                d = sensor[eye]
                seen = 1 if 0.0 <= d < _EYE_RANGE else 0
                if seen != ph[PART]:
                    ph[STOPPED] = BEAM_CHANGED
                    ph[AT] = at
                    return NOT_YET
        ph[STOPPED] = GO_ON
        return ph[NEXT]

    @numba.cfunc(types.int64(types.CPointer(types.int64), types.int64), cache=True)
    def _step_cfunc(ctx, upto):
        return advance(carray(ctx, (NPH,)), upto)

    STEP = _step_cfunc.address           # int64 f(int64 *ph, int64 upto): advance, for the 8085's loop
else:                        # pragma: no cover
    advance = None
    STEP = 0


def mj_step_address() -> int:
    """mj_step's C address, in the MuJoCo library the `mujoco` module runs."""
    import ctypes
    import glob
    import os

    import mujoco
    lib = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not lib:
        raise RuntimeError("the MuJoCo library beside the mujoco module was not found")
    return ctypes.cast(ctypes.CDLL(lib[0]).mj_step, ctypes.c_void_p).value
