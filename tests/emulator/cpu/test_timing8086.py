"""The 8086 cycle model against real silicon (SingleStepTests/8086 vectors).

Every vector runs through `timing8086`; each opcode is held to the
tolerance below (clocks, either way).  Where a tolerance is wider than the
default, the comment says why the data sheet and silicon part there.
"""
from emulator.cpu import timing8086 as T

DEFAULT_TOLERANCE = 5
TOLERANCE = {
    # Returns: the data-sheet figures leave out the prefetch-queue refill
    # that silicon pays after the stack pops (measured 8 to 11 more).
    **{k: 12 for k in ("C0", "C1", "C2", "C3", "C8", "C9", "CA", "CB", "CF")},
    "CE": 12,        # INTO taken: the data sheet's 53 vs the INT sequence on silicon
    "D4": 6, "D5": 6,  # AAM / AAD: microcode loop, data dependent
    # MUL / IMUL / DIV / IDIV: the model charges the middle of the data
    # sheet's range; silicon depends on the operands, and a divide error
    # (quotient overflow) ends early, where the data sheet gives no figure.
    "F6.4": 8, "F6.5": 10, "F7.4": 10, "F7.5": 15,
    "F6.6": 30, "F6.7": 60, "F7.6": 100, "F7.7": 110,
}

# The vectors are scored on the whole model: it must stay this close.
MIN_EXACT_SHARE = 0.65


def _taken(t, regs):
    """Did a conditional transfer go?  From the flags, not from IP: a jump
    whose target is the next instruction lands where not jumping would."""
    f, cx = regs["flags"], regs["cx"]
    cf, pf, zf, sf, of = (f >> 0) & 1, (f >> 2) & 1, (f >> 6) & 1, (f >> 7) & 1, (f >> 11) & 1
    op = t.opcode
    if 0x60 <= op <= 0x7F:
        cond = [of, cf, zf, cf | zf, sf, pf, sf ^ of, (sf ^ of) | zf][(op & 0xF) >> 1]
        return bool(cond) != bool(op & 1)
    if op == 0xE3:
        return cx == 0
    if op in (0xE0, 0xE1, 0xE2):
        more = (cx - 1) & 0xFFFF != 0
        return more and (op == 0xE2 or (op == 0xE1 and zf) or (op == 0xE0 and not zf))
    if op == 0xCE:
        return bool(of)
    return False


def model_clocks(test):
    t = T.decode(bytes(test["bytes"]))
    ri = test["initial"]["regs"]
    rf = dict(ri, **test["final"]["regs"])
    reps = (ri["cx"] - rf["cx"]) & 0xFFFF if t.rep else None
    return T.clocks(t, ri, taken=_taken(t, ri), reps=reps)


def test_every_vector_within_its_opcode_tolerance(sst_vectors):
    failures = []
    for key, tests in sst_vectors.items():
        tol = TOLERANCE.get(key, DEFAULT_TOLERANCE)
        for test in tests:
            diff = model_clocks(test) - test["cycles"]
            if abs(diff) > tol:
                failures.append(f"{key} {test['name']}: model {diff:+d} clocks (tolerance {tol})")
    assert not failures, "\n".join(failures[:40])


def test_model_is_mostly_exact(sst_vectors):
    n = exact = 0
    for tests in sst_vectors.values():
        for test in tests:
            n += 1
            exact += model_clocks(test) == test["cycles"]
    assert n == 16050
    assert exact / n >= MIN_EXACT_SHARE, f"only {exact} of {n} vectors exact"


def test_static_decode_lengths_match_the_vectors(sst_vectors):
    """The decoder must know every instruction's length (8086 semantics,
    aliases included) or its EA and immediate costs are wrong."""
    bad = []
    for key, tests in sst_vectors.items():
        for test in tests:
            ri, rf = test["initial"]["regs"], dict(test["initial"]["regs"], **test["final"]["regs"])
            t = T.decode(bytes(test["bytes"]))
            assert t.known, key
            if len(test["bytes"]) != t.length:
                bad.append(f"{key} {test['name']}: decoded {t.length}, real {len(test['bytes'])}")
    assert not bad, "\n".join(bad[:20])


def test_components_of_the_model():
    # MOV AX,[BX+SI+disp8]: 8 + EA 11; odd address adds 4 per word transfer.
    t = T.decode(bytes([0x8B, 0x40, 0x01]))
    assert t.static == 19
    assert T.clocks(t, {"bx": 2, "si": 2, "sp": 0}) == 23      # 2+2+1 = odd
    assert T.clocks(t, {"bx": 2, "si": 1, "sp": 0}) == 19
    # Segment override +2.
    assert T.decode(bytes([0x26, 0x8B, 0x07])).static == 8 + 5 + 2
    # JNZ: 4 not taken, 16 taken.
    j = T.decode(bytes([0x75, 0x10]))
    assert (T.clocks(j, {}, taken=False), T.clocks(j, {}, taken=True)) == (4, 16)
    # REP STOSW: 9 + 10 per iteration, +4 per odd DI word.
    r = T.decode(bytes([0xF3, 0xAB]))
    assert T.clocks(r, {"si": 0, "di": 0, "cx": 0}, reps=5) == 9 + 50
    assert T.clocks(r, {"si": 0, "di": 1, "cx": 0}, reps=5) == 9 + 70
    # SHL AX,CL: 8 + 4 per bit.
    s = T.decode(bytes([0xD3, 0xE0]))
    assert T.clocks(s, {"cx": 3}) == 20
    # PUSH AX with an odd SP.
    p = T.decode(bytes([0x50]))
    assert (T.clocks(p, {"sp": 0x100}), T.clocks(p, {"sp": 0x101})) == (11, 15)
    # DIV r16: the middle of 144-162.
    assert T.decode(bytes([0xF7, 0xF3])).static == 153
