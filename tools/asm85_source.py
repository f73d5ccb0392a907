"""asm85's source reader: lines into labels, operations and operands, with
macros (MACRO / LOCAL / & / <...>), REPT, IRP, IRPC and INCLUDE expanded
where they stand.  Everything here happens before pass 1: the assembler
(tools/asm85.py) sees plain lines."""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from scara86.tools.asm85_expr import evaluate

# What ASM80 / M80 sources carry for their listings and their linker, and a
# flat image does not need: taken and ignored.
LISTING_ONLY = {"TITLE", "SUBTTL", "PAGE", "EJECT", "ASEG", ".8080", ".8085", "NAME"}
_NAME = re.compile(r"[A-Za-z_?@][A-Za-z0-9_?@]*")


@dataclass
class Line:
    file: str
    number: int
    text: str
    label: str | None = None
    op: str | None = None
    operands: list = field(default_factory=list)
    addr: int = 0
    size: int = 0
    code: bytes = b""
    opcode: object = None


# --- source lines ---------------------------------------------------------------
def _split_operands(s: str, groups: bool = False) -> list:
    """Operands at their commas, except in quotes; with `groups` (a macro
    call's arguments) also except inside `<...>` (ASM80 / M80 argument
    groups, their outer brackets taken off)."""
    out, cur, quote, angle = [], "", False, 0
    for ch in s:
        if ch == "'" and not angle:
            quote = not quote
        elif groups and not quote and ch == "<":
            angle += 1
            if angle == 1:
                continue
        elif groups and not quote and ch == ">" and angle:
            angle -= 1
            if not angle:
                continue
        if ch == "," and not quote and not angle:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip() or out:
        out.append(cur.strip())
    return out


def _strip_comment(s: str) -> str:
    quote = False
    for i, ch in enumerate(s):
        if ch == "'":
            quote = not quote
        elif ch == ";" and not quote:
            return s[:i]
    return s


def parse_line(file, number, text) -> Line:
    ln = Line(file, number, text.rstrip("\n"))
    s = _strip_comment(ln.text).strip()
    if not s:
        return ln
    m = re.match(r"^([A-Za-z_?@][A-Za-z0-9_?@]*)\s*:\s*(.*)$", s)
    if m:
        ln.label, s = m.group(1).upper(), m.group(2)
    parts = s.split(None, 1)
    if not parts:
        return ln
    # `name EQU expr` / `name SET expr` (DEFL: M80's SET): the name has no
    # colon; nor need a label before DB, DW or DS (`WELCOM DB 'HI'`), as in
    # ASM80 and M80 sources.
    if len(parts) == 2 and ln.label is None:
        sub = parts[1].split(None, 1)
        word = sub[0].upper() if sub else ""
        if word in ("EQU", "SET", "DEFL"):
            ln.label = parts[0].upper()
            ln.op = "SET" if word == "DEFL" else word
            ln.operands = [sub[1].strip()] if len(sub) > 1 else []
            return ln
        if word in ("DB", "DW", "DS") and _NAME.fullmatch(parts[0]):
            ln.label, parts = parts[0].upper(), sub
    ln.op = parts[0].upper()
    ln.operands = _split_operands(parts[1]) if len(parts) > 1 else []
    if ln.op in LISTING_ONLY:
        ln.op, ln.operands = None, []
    return ln


class _Macros:
    def __init__(self):
        self.defs = {}          # name -> (params, locals, [(file, line number, text)])
        self.count = 0          # expansions so far (@@)
        self.locals = 0         # LOCAL names made so far (??0001, ...)
        self.consts = {}        # EQU values known as the source is read (REPT counts)


OPENERS = ("MACRO", "REPT", "IRP", "IRPC")


def _opener(text: str):
    """MACRO, REPT, IRP, IRPC or ENDM if the line opens or closes a body."""
    words = _strip_comment(text).split(None, 2)
    if words and words[0].endswith(":"):
        words = words[1:]
    if not words:
        return None
    first = words[0].upper()
    if first in ("REPT", "IRP", "IRPC", "ENDM", "MACRO"):
        return first
    if len(words) > 1 and words[1].upper() == "MACRO":
        return "MACRO"
    return None


def _body(src, i, errors, what):
    """The lines of the body opened at src[i], to its own ENDM (nested
    bodies included), and the index after that ENDM; None if it has none."""
    depth, j = 1, i + 1
    while j < len(src):
        kind = _opener(src[j][2])
        if kind in OPENERS:
            depth += 1
        elif kind == "ENDM":
            depth -= 1
            if not depth:
                return src[i + 1:j], j + 1
        j += 1
    file, number, _ = src[i]
    errors.append(f"{file}:{number}: error: {what} has no ENDM")
    return None


def _rest(text: str) -> str:
    """The operand text after the line's label and operation word."""
    s = _strip_comment(text).strip()
    m = re.match(r"^[A-Za-z_?@][A-Za-z0-9_?@]*\s*:\s*", s)
    if m:
        s = s[m.end():]
    parts = s.split(None, 1)
    return parts[1].strip() if len(parts) > 1 else ""


def _substitute(body, names, values, note):
    """The body with each name (a whole word, any case) replaced by its
    value in one pass, `&` (concatenation) taken out, and `note` added to
    each line's comment for the listing."""
    out = []
    alt = "|".join(re.escape(n) for n in names)
    word = re.compile(rf"\b({alt})\b", re.I) if names else None
    # In a 'string' only a name joined by & is a parameter (ASM80, M80).
    joined = re.compile(rf"&({alt})\b|\b({alt})&", re.I) if names else None
    lookup = {n.upper(): v for n, v in zip(names, values)}

    def value(m):
        return lookup[next(g for g in m.groups() if g).upper()]
    for file, number, text in body:
        code = _strip_comment(text)
        comment = text[len(code):]
        if names:
            parts = re.split(r"('(?:[^']|'')*')", code)
            code = "".join(joined.sub(value, p) if p.startswith("'") else word.sub(value, p) for p in parts)
        code = code.replace("&", "")
        out.append((file, number, f"{code}{comment}" + (f"    ; {note}" if note and ";" not in comment else "")))
    return out


def _expand(mac, ln, text, errors, depth):
    """A macro call: the body with its parameters, LOCAL names and @@ made
    this expansion's own."""
    params, local, body = mac.defs[ln.op]
    args = _split_operands(_rest(text), groups=True)
    if len(args) > len(params):
        errors.append(f"{ln.file}:{ln.number}: error: {ln.op} takes {len(params)} argument(s), "
                      f"got {len(args)}")
        return []
    args += [""] * (len(params) - len(args))          # (missing arguments are empty, as in M80)
    mac.count += 1
    made = []
    for _ in local:
        mac.locals += 1
        made.append(f"??{mac.locals:04d}")
    lines = _substitute(body, list(params) + list(local), args + made, f"from {ln.op} at line {ln.number}")
    return [(f, n, t.replace("@@", str(mac.count))) for f, n, t in lines]


def _read_lines(text, file, errors, include=(), depth=0, mac=None):
    src = [(file, i + 1, t) for i, t in enumerate(text.splitlines())]
    return _process(src, errors, tuple(include), depth, mac if mac is not None else _Macros())


def _process(src, errors, include, depth, mac):
    """Source lines -> Lines, with macros, REPT / IRP / IRPC expanded and
    INCLUDE files read in."""
    out = []
    i = 0
    while i < len(src):
        file, number, t = src[i]
        kind = _opener(t)
        if kind == "ENDM":
            errors.append(f"{file}:{number}: error: ENDM without MACRO, REPT, IRP or IRPC")
            i += 1
            continue
        if kind in OPENERS:
            got = _body(src, i, errors, kind if kind != "MACRO" else f"MACRO {t.split()[0].rstrip(':')}")
            if got is None:
                return out
            body, after = got
            # A label on the opening line is defined at the block's first
            # address, as M80 defines it (REPT, IRP, IRPC; a MACRO line's
            # first word is the macro's name, not a label).
            head = re.match(r"^\s*([A-Za-z_?@][A-Za-z0-9_?@]*)\s*:", _strip_comment(t))
            label = head.group(1).upper() if head and kind != "MACRO" else None
            out.append(Line(file, number, t, label=label))
            out.extend(_repeat(kind, src[i], body, mac, errors, include, depth))
            i = after
            continue
        ln = parse_line(file, number, t)
        i += 1
        if ln.op in mac.defs:
            if depth > 16:
                errors.append(f"{file}:{number}: error: macros nested too deep")
                continue
            if ln.label:
                out.append(Line(file, number, t, label=ln.label))
            out.extend(_process(_expand(mac, ln, t, errors, depth), errors, include, depth + 1, mac))
            continue
        if ln.op == "LOCAL":
            errors.append(f"{file}:{number}: error: LOCAL outside a macro")
            continue
        if ln.op == "EQU" and ln.operands:
            try:
                mac.consts[ln.label] = evaluate(ln.operands[0], mac.consts)
            except ValueError:
                pass                            # (known in pass 1 only)
        if ln.op == "INCLUDE":
            name = ln.operands[0].strip("'\"") if ln.operands else ""
            path = os.path.join(os.path.dirname(file), name)
            for d in include:
                if not os.path.exists(path):
                    path = os.path.join(d, name)
            if depth > 8:
                errors.append(f"{file}:{number}: error: INCLUDE nested too deep")
                continue
            try:
                inner = open(path, encoding="latin-1").read()
            except OSError as e:
                errors.append(f"{file}:{number}: error: cannot include {name!r}: {e.strerror}")
                continue
            out.append(Line(file, number, ln.text))
            out.extend(_read_lines(inner, path, errors, include, depth + 1, mac))
            continue
        out.append(ln)
    return out


def _repeat(kind, head, body, mac, errors, include, depth):
    """A MACRO definition (stored; nothing emitted), or a REPT / IRP / IRPC
    block expanded where it stands."""
    file, number, text = head

    def fail(msg):
        errors.append(f"{file}:{number}: error: {msg}")
        return []
    if kind == "MACRO":
        words = _strip_comment(text).split(None, 2)
        name = words[0].rstrip(":").upper()
        params = [p.strip().upper() for p in (words[2].split(",") if len(words) > 2 else []) if p.strip()]
        local, kept = [], []
        for entry in body:
            if parse_line(*entry).op == "LOCAL":
                local += [n.strip().upper() for n in _rest(entry[2]).split(",") if n.strip()]
            else:
                kept.append(entry)
        for n in params + local:
            if not _NAME.fullmatch(n):
                return fail(f"MACRO {name}: {n!r} is not a name")
        mac.defs[name] = (params, local, kept)
        return []
    if depth > 16:
        return fail(f"{kind} nested too deep")
    operands = _rest(text)
    if kind == "REPT":
        try:
            n = evaluate(operands, mac.consts)
        except ValueError as e:
            return fail(f"REPT {operands}: {e} (a count known where it stands: numbers, "
                        "names given by EQU above)")
        if not 0 <= n <= 0xFFFF:
            return fail(f"REPT {operands}: count {n} out of range")
        rounds = [([], [])] * n
    else:
        param, _, items = operands.partition(",")
        param = param.strip().upper()
        if not _NAME.fullmatch(param):
            return fail(f"{kind} needs a parameter name and a list: {kind} X, <a, b>")
        items = items.strip()
        if kind == "IRP":
            if not (items.startswith("<") and items.endswith(">")):
                return fail(f"IRP {param}: the list goes in <...>")
            values = _split_operands(items[1:-1], groups=True) if items[1:-1].strip() else []
        else:
            values = list(items[1:-1] if items[:1] == "<" and items[-1:] == ">" else items)
        rounds = [([param], [v]) for v in values]
    out = []
    for names, values in rounds:
        lines = _substitute(body, names, values, f"from {kind} at line {number}")
        out.extend(_process(lines, errors, include, depth + 1, mac))
    return out
