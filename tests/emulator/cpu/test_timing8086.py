"""The 8086 cycle model against real silicon (SingleStepTests/8086 vectors).

Every vector runs through `timing8086`; each opcode is held to the
tolerance below (clocks, either way), and the model's exact share overall.
"""
from scara86.emulator.cpu import biu8086, eu8086
from scara86.emulator.cpu import timing8086 as T

# Every opcode, one tolerance: what is left is INT n at an odd IP, LOOPZ /
# LOOPNZ taken (3 clocks) and single clocks of the queue's interplay.
TOLERANCE = 5

# The vectors are scored on the whole model and per class
# (benchmarks/sst8086_spread.py prints them): it must stay this close.
MIN_EXACT_SHARE = 0.99
MIN_WITHIN_2 = 0.998
CLASSES = [
    ("ALU / MOV / XCHG / LEA", lambda m: m in T.ALU or m in ("mov", "xchg", "lea", "test", "lds", "les", "nop",
                                                             "cbw", "cwd", "sahf", "lahf", "xlat", "salc")),
    ("INC / DEC / NEG / NOT", lambda m: m in ("inc", "dec", "neg", "not", "fe-alias")),
    ("stack (PUSH / POP)", lambda m: m in ("push", "pop", "pushf", "popf")),
    ("jumps and loops", lambda m: m in ("jcc", "jmp", "loop", "loopz", "loopnz", "jcxz")),
    ("CALL / RET / INT / IRET", lambda m: m in ("call", "ret", "retf", "int", "int3", "into", "iret")),
    ("shifts and rotates", lambda m: m in ("rol", "ror", "rcl", "rcr", "shl", "shr", "sal", "sar")),
    ("MUL / DIV", lambda m: m in ("mul", "imul", "div", "idiv", "aam", "aad")),
    ("string (incl. REP)", lambda m: m in ("movs", "cmps", "stos", "lods", "scas")),
    ("BCD adjust", lambda m: m in ("daa", "das", "aaa", "aas")),
    ("I/O", lambda m: m in ("in", "out")),
    ("flags, HLT, WAIT, ESC, LOCK", lambda m: True),
]
# The exact share each class holds today -- every one above the issue's
# 95 %.
CLASS_FLOOR = {"MUL / DIV": 0.99, "BCD adjust": 1.0, "CALL / RET / INT / IRET": 0.955,
               "string (incl. REP)": 1.0, "I/O": 1.0, "ALU / MOV / XCHG / LEA": 0.99,
               "INC / DEC / NEG / NOT": 0.995, "stack (PUSH / POP)": 0.995, "jumps and loops": 0.985,
               "shifts and rotates": 0.995, "flags, HLT, WAIT, ESC, LOCK": 0.995}


def class_of(test) -> str:
    mnem = T.decode(bytes(test["bytes"])).mnemonic
    return next(name for name, pred in CLASSES if pred(mnem))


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


def memory_operand(test, t):
    """The word or byte at the vector's effective address (its initial RAM)."""
    code = bytes(test["bytes"])
    ri = test["initial"]["regs"]
    ram = dict(map(tuple, test["initial"]["ram"]))
    seg = "ss" if "bp" in t.ea_regs else "ds"
    for b in code:
        if b not in T.SEG_PREFIX and b not in T.REP_PREFIX and b != 0xF0:
            break
        seg = T.SEG_PREFIX.get(b, seg)
    off = (t.ea_disp + sum(ri[r] for r in t.ea_regs)) & 0xFFFF
    base = ri[seg] << 4
    v = ram.get((base + off) & 0xFFFFF, 0)
    if t.word:
        v |= ram.get((base + ((off + 1) & 0xFFFF)) & 0xFFFFF, 0) << 8
    return v


def model_clocks(test):
    """The model's clocks for one vector: the timing model's figure run
    through the bus interface unit from the vector's full queue, for the
    families that have an EU program (eu8086), else the figure itself."""
    code = bytes(test["bytes"])
    t = T.decode(code)
    total = timing_clocks(test)
    ri = test["initial"]["regs"]
    rf = dict(ri, **test["final"]["regs"])
    odd_word = bool(t.word and t.memory and (t.ea_disp + sum(ri[r] for r in t.ea_regs)) & 1)
    if t.string and t.word and not t.rep:
        odd_word = bool(ri["si" if code[t.prefixes] in (0xAC, 0xAD) else "di"] & 1)
    port = ri["dx"] if t.port_dx else t.port_imm
    prog = eu8086.program(code, t, total, taken=_taken(t, ri), target_odd=bool(rf["ip"] & 1),
                          sp_odd=bool(ri["sp"] & 1), odd_word=odd_word,
                          odd_port=bool(t.word and port is not None and port & 1))
    if prog is None:
        return total
    return biu8086.BIU.full(bool(ri["ip"] & 1)).execute(prog)


def timing_clocks(test):
    """The timing model's clocks for one vector (timing8086: the data
    sheet's and silicon's constants, the operands' loops, odd words)."""
    t = T.decode(bytes(test["bytes"]))
    ri = test["initial"]["regs"]
    rf = dict(ri, **test["final"]["regs"])
    reps = (ri["cx"] - rf["cx"]) & 0xFFFF if t.rep else None
    operand = None
    if t.muldiv is not None and t.muldiv[2] is None and t.muldiv[5] is None:
        operand = memory_operand(test, t)
    c = T.clocks(t, ri, taken=_taken(t, ri), reps=reps, operand=operand,
                 flag_stop=bool(t.rep and reps and rf["cx"]))
    if t.muldiv is not None:
        kind, bits, _, _, rep, _ = t.muldiv
        hi, lo, src = T.muldiv_operands(t, ri, operand)
        if T.muldiv_clocks(kind, bits, hi, lo, src, rep)[1]:
            c += T.divide_error_clocks(ri["sp"])
    return c


def test_every_vector_within_the_tolerance(sst_vectors):
    failures = []
    for key, tests in sst_vectors.items():
        for test in tests:
            diff = model_clocks(test) - test["cycles"]
            if abs(diff) > TOLERANCE:
                failures.append(f"{key} {test['name']}: model {diff:+d} clocks (tolerance {TOLERANCE})")
    assert not failures, "\n".join(failures[:40])


def test_each_class_keeps_its_exact_share(sst_vectors):
    n, exact = {}, {}
    for tests in sst_vectors.values():
        for test in tests:
            c = class_of(test)
            n[c] = n.get(c, 0) + 1
            exact[c] = exact.get(c, 0) + (model_clocks(test) == test["cycles"])
    low = {c: f"{exact[c] / n[c]:.3f}" for c, floor in CLASS_FLOOR.items() if exact[c] / n[c] < floor}
    assert not low, low


def test_model_is_mostly_exact(sst_vectors):
    n = exact = near = 0
    for tests in sst_vectors.values():
        for test in tests:
            n += 1
            d = abs(model_clocks(test) - test["cycles"])
            exact += d == 0
            near += d <= 2
    assert n == 16050
    assert exact / n >= MIN_EXACT_SHARE, f"only {exact} of {n} vectors exact"
    assert near / n >= MIN_WITHIN_2, f"only {near} of {n} vectors within 2 clocks"


def test_static_decode_lengths_match_the_vectors(sst_vectors):
    """The decoder must know every instruction's length (8086 semantics,
    aliases included) or its EA and immediate costs are wrong."""
    bad = []
    for key, tests in sst_vectors.items():
        for test in tests:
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
    # REP STOSW: 9 + 10 per iteration, +4 per odd DI word, and the end.
    r = T.decode(bytes([0xF3, 0xAB]))
    assert T.clocks(r, {"si": 0, "di": 0, "cx": 0}, reps=5) == 9 + 50 + T.REP_END
    assert T.clocks(r, {"si": 0, "di": 1, "cx": 0}, reps=5) == 9 + 70 + T.REP_END
    # SHL AX,CL: 8 + 4 per bit.
    s = T.decode(bytes([0xD3, 0xE0]))
    assert T.clocks(s, {"cx": 3}) == 20
    # PUSH AX with an odd SP.
    p = T.decode(bytes([0x50]))
    assert (T.clocks(p, {"sp": 0x100}), T.clocks(p, {"sp": 0x101})) == (11, 15)
    # DIV r16: the middle of 144-162.
    assert T.decode(bytes([0xF7, 0xF3])).static == 153
