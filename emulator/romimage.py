"""EPROM images: loading, checking and sealing.

The main board's EPROM is 64 KB at F0000-FFFFF (bank 1); the board's
revision B adds a second 64 KB part at D0000-DFFFF (bank 2).  An image is
a raw binary or Intel HEX: 64 KB is bank 1 alone (bank 2's socket then
reads FFh, an erased part: every image of the one-bank board still boots);
128 KB is both banks in address order, bank 2 (D0000h) first, bank 1
(F0000h) second; a HEX file's addresses are the CPU's (or offsets in that
128 KB).  Bank 1 must carry a far JMP at the reset address FFFF:0000
(offset FFF0h in it) that lands in an EPROM, and each bank must add up to
zero modulo 256 (its last byte is the checksum, as in the PC BIOS ROMs of
the day).  Each failure names what is wrong and where.
"""
from __future__ import annotations

import io
import os

from . import board as _B

ROM_SIZE = 0x10000
ROM_BASE = 0xF0000
ROM2_BASE = _B.region("rom2").base      # revision B's bank 2
BANKS_SIZE = 2 * ROM_SIZE   # an image of both banks: bank 2 first, by address
SERVO_ROM_SIZE = 0x2000
RESET_OFFSET = 0xFFF0


class ROMError(ValueError):
    pass


def checksum_fix(image: bytearray) -> None:
    """Set the last byte so that all bytes add up to 0 modulo 256."""
    image[-1] = 0
    image[-1] = (-sum(image)) & 0xFF


def _from_hex(path: str, text: str, size: int = ROM_SIZE, base: int = ROM_BASE) -> bytearray:
    from intelhex import IntelHex, IntelHexError
    ih = IntelHex()
    try:
        ih.loadhex(io.StringIO(text))
    except IntelHexError as e:
        raise ROMError(f"{path}: not valid Intel HEX: {e}") from None
    except Exception as e:          # intelhex raises plain errors on some malformed lines
        raise ROMError(f"{path}: not valid Intel HEX: {e}") from None
    lo, hi = ih.minaddr(), ih.maxaddr()
    if lo is None:
        raise ROMError(f"{path}: the Intel HEX file holds no data")
    if size == ROM_SIZE and base == ROM_BASE and (ROM2_BASE <= lo < ROM2_BASE + ROM_SIZE
                                                  or (lo < BANKS_SIZE and hi >= ROM_SIZE and hi < ROM2_BASE)):
        return _banks_from_hex(path, ih, lo)
    # Addresses may be EPROM offsets or CPU addresses (F0000-FFFFF on the main board).
    base = base if base and lo >= base else 0
    if hi - base >= size:
        raise ROMError(f"{path}: data at {hi:05X}h lies outside the {size // 1024} KB EPROM")
    img = bytearray(b"\xff" * size)
    for a in ih.addresses():
        img[a - base] = ih[a]
    covered = len(ih.addresses())
    if covered < size:
        raise ROMError(f"{path}: the HEX file covers {covered} of the EPROM's {size} bytes "
                       f"(truncated? the last record ends at {hi - base:04X}h)")
    return img


def _banks_from_hex(path: str, ih, lo: int) -> bytearray:
    """Both main-board banks from a HEX file: CPU addresses (D0000-DFFFF,
    F0000-FFFFF) or offsets into the 128 KB image."""
    img = bytearray(b"\xff" * BANKS_SIZE)
    cpu = lo >= ROM2_BASE
    for a in ih.addresses():
        if cpu and ROM2_BASE <= a < ROM2_BASE + ROM_SIZE:
            at = a - ROM2_BASE
        elif cpu and ROM_BASE <= a < ROM_BASE + ROM_SIZE:
            at = ROM_SIZE + a - ROM_BASE
        elif not cpu and a < BANKS_SIZE:
            at = a
        else:
            raise ROMError(f"{path}: data at {a:05X}h lies outside both EPROMs (D0000-DFFFF, F0000-FFFFF)")
        img[at] = ih[a]
    covered = len(ih.addresses())
    if covered < BANKS_SIZE:
        raise ROMError(f"{path}: the HEX file covers {covered} of the two EPROMs' {BANKS_SIZE} bytes "
                       "(truncated? both banks are written whole)")
    return img


def banks(img: bytes) -> tuple:
    """(bank 1, bank 2 or None) of a main-board image of one or two banks."""
    if len(img) == BANKS_SIZE:
        return bytes(img[ROM_SIZE:]), bytes(img[:ROM_SIZE])
    return bytes(img), None


def load_bank2(path: str, verify_checksum: bool = True) -> bytearray:
    """Bank 2's EPROM from a file of its own (64 KB, raw or Intel HEX at
    D0000h or from 0): no reset vector in it, its own checksum."""
    return load(path, verify_checksum, size=ROM_SIZE, base=ROM2_BASE, board="main board's bank 2")


def load_servo(path: str, verify_checksum: bool = True) -> bytearray:
    """The servo board's 8 KB EPROM (reset at 0000h): raw or Intel HEX."""
    return load(path, verify_checksum, size=SERVO_ROM_SIZE, base=0, board="servo board's")


def load(path: str, verify_checksum: bool = True, size: int = ROM_SIZE, base: int = ROM_BASE,
         board: str = "main board's") -> bytearray:
    """Read and check an EPROM image; raise ROMError with a plain message."""
    if not os.path.exists(path):
        raise ROMError(f"{path}: no such ROM image")
    if os.path.isdir(path):
        raise ROMError(f"{path}: a directory, not a ROM image")
    try:
        blob = open(path, "rb").read()
    except OSError as e:
        raise ROMError(f"{path}: cannot be read ({e.strerror})") from None
    if blob[:1] == b":" or path.lower().endswith((".hex", ".ihx")):
        try:
            text = blob.decode("ascii")
        except UnicodeDecodeError:
            raise ROMError(f"{path}: looks like Intel HEX but holds non-ASCII bytes") from None
        img = _from_hex(path, text, size, base)
    else:
        two = size == ROM_SIZE and base == ROM_BASE and len(blob) == BANKS_SIZE
        if len(blob) != size and not two:
            what = "truncated" if len(blob) < size else "too long"
            also = (f", or {BANKS_SIZE} for both banks (D0000h then F0000h)"
                    if size == ROM_SIZE and base == ROM_BASE else "")
            raise ROMError(f"{path}: {len(blob)} bytes, {what}: the {board} EPROM holds "
                           f"exactly {size} bytes ({size // 1024} KB at {base:05X}h){also}")
        img = bytearray(blob)
    if len(img) == BANKS_SIZE:
        check(img[ROM_SIZE:], path, verify_checksum)
        if verify_checksum:
            _checksum(img[:ROM_SIZE], f"{path} (bank 2, D0000h)")
    elif size == ROM_SIZE and base == ROM_BASE:
        check(img, path, verify_checksum)
    elif verify_checksum:
        _checksum(img, path)
    return img


def _checksum(img, path):
    s = sum(img) & 0xFF
    if s:
        raise ROMError(f"{path}: checksum error: the bytes add up to {s:02X}h, not 00h "
                       "(a corrupt image; rebuild it, or boot with --no-checksum)")


def check(img: bytes, path: str = "image", verify_checksum: bool = True) -> None:
    if len(img) != ROM_SIZE:
        raise ROMError(f"{path}: {len(img)} bytes; the EPROM holds {ROM_SIZE}")
    if img[RESET_OFFSET] != 0xEA:
        raise ROMError(f"{path}: no far JMP at the reset address FFFF:0000 (image offset "
                       f"{RESET_OFFSET:04X}h holds {img[RESET_OFFSET]:02X}h, expected EAh)")
    ip = img[RESET_OFFSET + 1] | img[RESET_OFFSET + 2] << 8
    cs = img[RESET_OFFSET + 3] | img[RESET_OFFSET + 4] << 8
    target = (cs << 4) + ip
    if not (ROM_BASE <= target < ROM_BASE + ROM_SIZE or ROM2_BASE <= target < ROM2_BASE + ROM_SIZE):
        raise ROMError(f"{path}: the reset JMP goes to {cs:04X}:{ip:04X} ({target:05X}h), "
                       "outside the EPROM")
    if verify_checksum:
        _checksum(img, path)
