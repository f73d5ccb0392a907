"""The 8086's native MMIO callbacks for the dual-port RAM's page (a part of
the native block hook, fasthook.py): reads and writes over the buffer in
native code, and, with the servo board as its peer, the writes put on the
8085's pending list and the reads that run the 8085 up to them.
"""
from __future__ import annotations

import ctypes

import numpy as np

from ..native import enabled, path, pointer_to  # noqa: F401  (the native paths' switch: emulator/native.py)
from .fasthook import BIOOFF, BSTART, _CPUS, CUR, IADDR, ICOUNT, IOFF, ISTART, LASTPY, LENGTH, LOOPSUM, SCRATCH
from .i8085_native_state import P_END, P_HEAD

try:
    import numba
    from numba import carray, types
except ImportError:          # pragma: no cover - numba is a dependency; the reference path stands alone
    numba = None


# The dual-port RAM's page on the 8086 (I8086._map_small): MMIO callbacks
# in native code over the buffer, bytes lo..hi of the page; an access
# outside them (the rest of the page: a hole of the map) goes to Python,
# which reports it.
_PY_MMIO = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint32, ctypes.c_uint64,
                            ctypes.c_int)


def _mmio_to_python(uch, offset, size, value, write):
    cpu = _CPUS.get(uch)
    if cpu is not None:
        cpu._mmio_hole(offset, size, value, bool(write))


_MMIO_TRAMPOLINE = _PY_MMIO(_mmio_to_python)
_mmio = {}


def native_mmio(lo: int, hi: int) -> tuple:
    """(read, write) cfuncs for a buffer at bytes lo..hi of a page (each
    (lo, hi) its own compiled pair, cached by numba as a closure's values)."""
    if (lo, hi) not in _mmio:
        n = hi - lo

        @numba.cfunc(types.uint64(types.voidptr, types.uint64, types.uint32, types.CPointer(types.uint8)),
                     nopython=True, cache=True)
        def read(uch, offset, size, user):
            if offset < lo or offset + size > hi:
                mmio_to_python(uch, offset, size, 0, 0)
                return (1 << (8 * size)) - 1
            buf = carray(user, (n,))
            v = 0
            for k in range(size):
                v |= np.uint64(buf[offset - lo + k]) << np.uint64(8 * k)
            return v

        @numba.cfunc(types.void(types.voidptr, types.uint64, types.uint32, types.uint64, types.CPointer(types.uint8)),
                     nopython=True, cache=True)
        def write(uch, offset, size, value, user):
            if offset < lo or offset + size > hi:
                mmio_to_python(uch, offset, size, value, 1)
                return
            buf = carray(user, (n,))
            for k in range(size):
                buf[offset - lo + k] = (value >> np.uint64(8 * k)) & np.uint64(0xFF)
        _mmio[lo, hi] = (read, write)
    return _mmio[lo, hi]


# The dual-port RAM's page with the other board behind it (I8086.dpram_peer):
# a read goes to Python (the 8085 is run up to the read's time first); a
# write inside a native block, while writes are pending already, is put on
# the servo board's pending list here, stamped with the clock Python's
# now_cycles would give it (the block's start, the instruction's offset in
# it); every other write goes to Python (which marks the pages when the
# list was empty).  The callbacks' user data: [the shared array's address,
# the pending list's, its capacity in entries, lo, hi].
_PY_PEER_READ = ctypes.CFUNCTYPE(ctypes.c_uint64, ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint32)
_PY_PEER_WRITE = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint32, ctypes.c_uint64)


def _peer_read_to_python(uch, offset, size):
    cpu = _CPUS.get(uch)
    return cpu._small[3](None, offset, size, None) if cpu is not None else 0xFFFF


def _peer_write_to_python(uch, offset, size, value):
    cpu = _CPUS.get(uch)
    if cpu is not None:
        cpu._small[4](None, offset, size, value, None)


_PEER_READ_TRAMPOLINE = _PY_PEER_READ(_peer_read_to_python)
_PEER_WRITE_TRAMPOLINE = _PY_PEER_WRITE(_peer_write_to_python)
_peer_mmio = None

# the callbacks' user data: addresses of the shared array and the list, its
# capacity, lo, hi, ticks per clock
PEER_CTX = 6

if numba is not None:
    # The C functions the compiled callbacks call, by name (native.external:
    # so that they are cached, not compiled in every process).
    from numba.extending import intrinsic as _intrinsic
    from unicorn import x86_const as _U

    from ..native import external as _external
    from .fasthook import reg_read

    mmio_to_python = _external("scara86_mmio_to_python",
                               types.void(types.voidptr, types.uint64, types.uint32, types.uint64, types.int32),
                               _MMIO_TRAMPOLINE)
    peer_read_to_python = _external("scara86_peer_read_to_python",
                                    types.uint64(types.voidptr, types.uint64, types.uint32),
                                    _PEER_READ_TRAMPOLINE)
    peer_write_to_python = _external("scara86_peer_write_to_python",
                                     types.void(types.voidptr, types.uint64, types.uint32, types.uint64),
                                     _PEER_WRITE_TRAMPOLINE)
    address = _intrinsic(pointer_to(types.int64))
    R_IP, R_CS = _U.UC_X86_REG_IP, _U.UC_X86_REG_CS


def peer_mmio() -> tuple:
    """(read, write) cfuncs for the dual-port RAM's page with a peer."""
    global _peer_mmio
    if _peer_mmio is None:
        @numba.cfunc(types.uint64(types.voidptr, types.uint64, types.uint32, types.CPointer(types.int64)),
                     nopython=True, cache=True)
        def read(uch, offset, size, user):
            return peer_read_to_python(uch, offset, size)

        @numba.cfunc(types.void(types.voidptr, types.uint64, types.uint32, types.uint64, types.CPointer(types.int64)),
                     nopython=True, cache=True)
        def write(uch, offset, size, value, user):
            ctx = carray(user, (PEER_CTX,))
            ap = address(ctx[0])
            a = carray(ap, (LENGTH,))
            pend = carray(address(ctx[1]), (P_HEAD + 3 * ctx[2],))
            end = pend[P_END]
            i = a[CUR]
            if (offset < ctx[3] or offset + size > ctx[4] or end == 0 or a[LASTPY] != 0 or i < 0
                    or end + size > ctx[2]):
                peer_write_to_python(uch, offset, size, value)
                return
            off = a[BIOOFF + i]
            if off < 0:
                a[SCRATCH] = 0
                reg_read(uch, R_CS, ap)
                cs = a[SCRATCH] & 0xFFFF
                a[SCRATCH] = 0
                reg_read(uch, R_IP, ap)
                lin = (cs << 4) + (a[SCRATCH] & 0xFFFF)
                k0 = a[ISTART + i]
                for k in range(k0, k0 + a[ICOUNT + i]):
                    if a[IADDR + k] == lin:
                        off = a[IOFF + k]
                        break
                if off < 0:
                    peer_write_to_python(uch, offset, size, value)
                    return
            tick = (a[BSTART] + off + a[LOOPSUM]) * ctx[5]
            lo = ctx[3]
            for k in range(size):
                at = P_HEAD + 3 * (end + k)
                pend[at] = tick
                pend[at + 1] = offset - lo + k
                pend[at + 2] = (value >> (8 * k)) & 0xFF
            pend[P_END] = end + size

        _peer_mmio = (read, write)
    return _peer_mmio
