"""The 8086's multiply and divide clocks: the microcode's loops, whose
length depends on the operands (timing8086.py charges them; fasthook's
native hook calls them too).
"""
from __future__ import annotations

from .. import native as _native   # noqa: F401  (numba's cache located first: emulator/jitcache.py)

# MUL, IMUL, DIV, IDIV, AAM and AAD run loops in the 8086's microcode whose
# length depends on the operands: CORX (multiply: shift and add, one pass a
# bit, the add only for a 1 bit), CORD (divide: shift and subtract, one pass
# a quotient bit, its path by the carries), NEGATE and the signed pre- and
# post-steps.  One clock per microinstruction and one more per jump taken;
# the line structure and counts are those of MartyPC's microcode-level
# model (github.com/dbalsom/martypc, core/src/cpu_808x/muldiv.rs and bcd.rs,
# MIT), and every register-form vector of testdata/sst8086 bears them out
# (silicon - this = 3, the decode and the RNI, for all of them).
MUL, IMUL, DIV, IDIV, AAM, AAD = 4, 5, 6, 7, 8, 9
MULDIV_FIXED = 3      # decode and RNI around the loop (register form)
MULDIV_MEM = 5        # a memory operand: its read, beyond the EA
DIVIDE_TRAP = 48      # a divide error's INT 0 sequence (SP even)
_REG16 = ("ax", "cx", "dx", "bx", "sp", "bp", "si", "di")

try:                        # compiled where numba is (fasthook's native hook calls them too)
    from numba import njit as _njit
except ImportError:         # pragma: no cover - numba is a dependency
    def _njit(**_):
        return lambda f: f


@_njit(cache=True)
def _negate_pair(hi, lo, m):
    """NEGATE's first lines: hi:lo negated as one number (5 clocks)."""
    hi = (~hi) & m if lo != 0 else (-hi) & m
    return hi, (-lo) & m


@_njit(cache=True)
def _negate_b(b, top, m):
    """NEGATE from its line 7: the operand made positive -- (it, whether
    the sign flag flips, the clocks)."""
    if (b >> top) & 1:
        return (-b) & m, True, 5
    return b, False, 6


@_njit(cache=True)
def muldiv_clocks(kind, bits, hi, lo, src, rep):
    """The microcode clocks of one multiply or divide, and whether it ends in
    a divide error (then: the clocks up to the error).  `kind`: MUL..AAD;
    `bits`: 8 or 16; MUL/IMUL: lo = AL/AX; DIV/IDIV: hi:lo = AH:AL/DX:AX;
    AAM: lo = AL; AAD: hi = AH; `src`: the operand (AAM/AAD: the immediate);
    `rep`: a REP prefix (the microcode's F1 flag: it negates the result).
    Plain integer code: fasthook's native hook calls this same function."""
    m = (1 << bits) - 1
    top = bits - 1
    c = 0
    neg = rep
    if kind == MUL or kind == IMUL or kind == AAD:
        if kind == AAD:
            c = 3
            tmpb = hi & m
            tmpc = src & m
            carry = 0
        else:
            c = 2
            tmpc = lo & m
            carry = (tmpc >> top) & 1
            tmpb = src & m
            if kind == IMUL:
                # PREIMUL: both operands made positive, F1 flipped per sign
                c += 3
                if carry:
                    tmpc = (-tmpc) & m
                    neg = not neg
                    c += 3
                else:
                    c += 1
                carry = (tmpb >> top) & 1
                tmpb, flip, k = _negate_b(tmpb, top, m)
                neg = neg != flip
                c += k
            c += 2
        # CORX
        c += 2
        nxt = tmpc & 1
        tmpc = ((tmpc >> 1) | (carry << top)) & m
        carry = nxt
        tmpa = 0
        for k in range(bits):
            c += 1
            if carry:
                s = tmpa + tmpb
                carry = s >> bits
                tmpa = s & m
                c += 2
            else:
                c += 1
            nxt = tmpa & 1
            tmpa = ((tmpa >> 1) | (carry << top)) & m
            carry = nxt
            nxt = tmpc & 1
            tmpc = ((tmpc >> 1) | (carry << top)) & m
            carry = nxt
            c += 3
            if k < top:
                c += 1
        c += 2
        if kind == AAD:
            return c + 2, False
        c += 1
        if neg:
            # NEGATE the product
            tmpa, tmpc = _negate_pair(tmpa, tmpc, m)
            c += 1 + 5 + _negate_b(tmpb, top, m)[2]
        c += 1
        if kind == IMUL:
            # IMULCOF: is the high half the low half's sign?
            s = (tmpa + ((tmpc >> top) & 1)) & m
            c += 1 + 3 + (4 if s == 0 else 3) + 2
        else:
            c += 6 + (4 if tmpa == 0 else 3)
        return c, False
    # DIV, IDIV, AAM
    if kind == AAM:
        c = 3
        tmpa, tmpb, tmpc = 0, src & m, lo & m
    else:
        c = 3
        tmpa, tmpb, tmpc = hi & m, src & m, lo & m
        if kind == IDIV:
            # PREIDIV: the dividend's and the divisor's magnitudes
            c += 3
            if (tmpa >> top) & 1:
                tmpa, tmpc = _negate_pair(tmpa, tmpc, m)
                neg = not neg
                c += 5
            else:
                c += 1
            tmpb, flip, k = _negate_b(tmpb, top, m)
            neg = neg != flip
            c += k
        c += 2
    # CORD
    c += 3
    if tmpa >= tmpb:                    # no borrow: the quotient would not fit
        return c + 1, True
    carry = 1
    for k in range(bits, 0, -1):
        s = (tmpc << 1) | carry
        carry = s >> bits
        tmpc = s & m
        s = (tmpa << 1) | carry
        carry = s >> bits
        tmpa = s & m
        borrow = 1 if tmpa < tmpb else 0
        sigma = (tmpa - tmpb) & m
        c += 4
        if carry:
            c += 3
            carry = 0
            tmpa = sigma
            c += 1 if k > 1 else 2
        else:
            carry = borrow
            c += 2
            if not carry:
                tmpa = sigma
                c += 2
                c += 1 if k > 1 else 2
            else:
                c += 1
                if k > 1:
                    c += 1
    tmpc = ((tmpc << 1) | carry) & m
    c += 4
    if kind == AAM:
        return c + 1, False
    c += 2
    if kind == IDIV:
        # POSTIDIV: a quotient magnitude of 2^(bits-1) or more is an error
        c += 2
        if not (tmpc >> top) & 1:
            return c + 1, True
        c += 3 + 1 + 2 + 1 + 2
    return c, False
