"""scara86 boot --debug: the debugger's command line, driven through a pipe."""
import re

from emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM
from tests.tools.test_cli import scara86

COMMANDS = """b mlib_ik
c
r
bt
f
r
w _kin_joint 4
d mlib_ik
c
last
dis _mlib_ik 2
x ss:sp 4
r85
b85 TICK
c
s85
dis85 TICK 2
bogus
q
"""


def test_a_session_breaks_steps_out_watches_and_reads(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("LSET A = 400, 100, 50, 0\n")
    r = scara86("boot", "--nvram", "none", "--debug", "--script", str(script), "--seconds", "20",
                stdin=COMMANDS)
    out = r.stdout
    assert r.returncode == 0, r.stderr
    assert "stopped at power-on, FFFF:0000" in out
    syms = SymbolMap.beside(str(MAIN_ROM))
    entry, size = syms.linear("_mlib_ik"), syms.size("_mlib_ik")
    assert f"breakpoint at {entry:05X}h _mlib_ik" in out
    assert f"[breakpoint: _mlib_ik] F000:{entry - 0xF0000:04X} _mlib_ik" in out and "> LSET A = 400, 100, 50, 0" in out
    assert "#1 " in out and "_mcom_lset+" in out                 # who called it, by the BP chain
    assert "[finish: _mcom_lset+" in out and "AX=0000" in out     # stepped out: in reach
    writer = int(re.search(r"\[watch: write of .* by ([0-9A-F]{5})h", out).group(1), 16)
    assert entry <= writer < entry + size                         # the store of kin_joint, in mlib_ik
    assert "_mlib_ik: push bp" in out and "PC=" in out
    assert "8085 breakpoint at 0437h TICK" in out and "[breakpoint85: TICK] 8085 at 0437" in out
    assert "[step85: TICK+1h] 8085 at 0438" in out and "0437  TICK: PUSH PSW" in out
    assert "? unknown command 'bogus'" in out
