"""tools/elfsyms.py: GDB's symbol file from an EPROM image and its map
(gdb itself reads it in tests/tools/test_gdbstub.py)."""
import json
import struct

import pytest

from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM
from scara86.tools import elfsyms


def _sections(elf: bytes) -> dict:
    shoff, = struct.unpack_from("<I", elf, 32)
    n, names = struct.unpack_from("<HH", elf, 48)
    heads = [struct.unpack_from("<10I", elf, shoff + 40 * k) for k in range(n)]
    shstr = heads[names]
    def name(h):
        at = shstr[4] + h[0]
        return elf[at:elf.index(b"\0", at)].decode()
    return {name(h): h for h in heads[1:]}


def test_every_map_symbol_is_in_it_by_its_c_name_at_its_linear_address():
    elf = elfsyms.build(MAIN_ROM.read_bytes(), json.loads(MAIN_ROM.with_suffix(".map.json").read_text()))
    assert elf[:4] == b"\x7fELF" and struct.unpack_from("<H", elf, 18)[0] == elfsyms.EM_386
    sec = _sections(elf)
    text = sec[".text"]
    img = MAIN_ROM.read_bytes()                 # both banks: one span from D0000h, the 64 KB between them zeros
    assert text[3] == 0xD0000 and elf[text[4]:text[4] + text[5]] == img[:0x10000] + bytes(0x10000) + img[0x10000:]
    symtab, strtab = sec[".symtab"], sec[".strtab"]
    got = {}
    for k in range(1, symtab[5] // 16):
        st_name, value, size, info, _, shndx = struct.unpack_from("<IIIBBH", elf, symtab[4] + 16 * k)
        at = strtab[4] + st_name
        got[elf[at:elf.index(b"\0", at)].decode()] = (value, size, info & 15)
    syms = SymbolMap.beside(str(MAIN_ROM))
    assert len(got) == len(syms.entries)
    assert got["mlib_ik"] == (syms.linear("_mlib_ik"), syms.size("_mlib_ik"), elfsyms.STT_FUNC)
    assert got["kin_pose"][0] == syms.linear("_kin_pose") and got["kin_pose"][2] == elfsyms.STT_OBJECT
    assert got["lcmpul"][2] == elfsyms.STT_FUNC                    # (an assembly label keeps its name)
    # One FDE per function, bcc's statics (after a RET, push bp; mov bp, sp) apart.
    frame = sec[".debug_frame"]
    blob, fdes, at = elf[frame[4]:frame[4] + frame[5]], 0, 0
    while at < len(blob):
        length, cie = struct.unpack_from("<II", blob, at)
        fdes += cie != 0xFFFFFFFF
        at += 4 + length
    assert fdes > sum(1 for v in got.values() if v[2] == elfsyms.STT_FUNC and v[1]) // 2


def test_the_committed_symbol_file_is_the_committed_images(tmp_path):
    out = elfsyms.write(str(MAIN_ROM), str(tmp_path / "m.elf"))
    assert open(out, "rb").read() == MAIN_ROM.with_suffix(".elf").read_bytes()


@pytest.mark.parametrize("content, says", [("{", "not a symbol map"), ("[]", "not a symbol map"),
                                            ('{"symbols": {}}', "no rom_base")])
def test_a_broken_map_is_one_line(tmp_path, content, says):
    bad = tmp_path / "bad.map.json"
    bad.write_text(content)
    with pytest.raises(SystemExit) as e:
        elfsyms.write(str(MAIN_ROM), str(tmp_path / "x.elf"), str(bad))
    assert says in str(e.value) and str(bad) in str(e.value) and not (tmp_path / "x.elf").exists()
