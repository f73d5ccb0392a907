"""EPROM image loading and checks."""
import pytest

from scara86.emulator.romimage import ROMError, check, load
from tests.conftest import MAIN_ROM, make_rom


def test_committed_image_passes():
    img = load(str(MAIN_ROM))               # both banks (revision B): bank 2 (D0000h) first
    assert len(img) == 0x20000 and sum(img[:0x10000]) % 256 == 0 and sum(img[0x10000:]) % 256 == 0


def test_reset_jump_outside_the_eprom_is_refused():
    img = bytearray(make_rom(b"\xf4"))
    img[0xFFF3:0xFFF5] = b"\x00\x10"          # JMP 1000:0000
    with pytest.raises(ROMError, match="outside the EPROM"):
        check(img, verify_checksum=False)


def test_checksum_can_be_waived(tmp_path):
    img = bytearray(make_rom(b"\xf4"))
    img[5] ^= 1
    p = tmp_path / "x.rom"
    p.write_bytes(img)
    with pytest.raises(ROMError, match="checksum"):
        load(str(p))
    assert load(str(p), verify_checksum=False) == img


def test_oversize_and_missing(tmp_path):
    p = tmp_path / "big.rom"
    p.write_bytes(bytes(0x10001))
    with pytest.raises(ROMError, match="too long"):
        load(str(p))
    with pytest.raises(ROMError, match="no such ROM image"):
        load(str(tmp_path / "nope.rom"))


def test_partial_hex_is_truncated(tmp_path):
    from intelhex import IntelHex
    ih = IntelHex()
    ih.frombytes(make_rom(b"\xf4")[:0x8000], offset=0)
    p = tmp_path / "half.hex"
    ih.write_hex_file(str(p))
    with pytest.raises(ROMError, match="covers 32768"):
        load(str(p))
