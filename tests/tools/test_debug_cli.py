"""scara86 boot --debug: the debugger's command line, driven through a pipe."""
import re

from scara86.emulator.symbols import SymbolMap, load_asm85_map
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
    tick = load_asm85_map(str(MAIN_ROM.with_name("servo.map.json")))[0]["TICK"]    # (the servo ROM's map)
    assert f"8085 breakpoint at {tick:04X}h TICK" in out and f"[breakpoint85: TICK] 8085 at {tick:04X}" in out
    assert f"[step85: TICK+1h] 8085 at {tick + 1:04X}" in out and f"{tick:04X}  TICK: PUSH PSW" in out
    assert "? unknown command 'bogus'" in out


def test_every_address_form_a_command_prints_is_taken_by_every_command(tmp_path):
    """bt and b print FBC52h, dis FBC52, the stop line F000:BC52, bt
    _mcom_lset+12Bh: each goes back into b, x, dis and w; what is beyond the
    1 MB or unmapped is one line, and the session goes on."""
    syms = SymbolMap.beside(str(MAIN_ROM))
    entry = syms.linear("_mlib_ik")
    script = tmp_path / "s.txt"
    script.write_text("LSET A = 400, 100, 50, 0\n")
    forms = [f"{entry:05X}h", f"0x{entry:X}", f"{entry:05X}", f"F000:{entry & 0xFFFF:04X}", "mlib_ik+0h"]
    cmds = [f"b {forms[0]}", "c", "s", "s", "bt"] + [f"x {f} 2" for f in forms] + [f"dis {f} 1" for f in forms]
    cmds += ["w 0x12345678", "x 100000 2", "x 20000h 2", "b", "last 3", "until 15", "cycles 100", "q"]
    r = scara86("boot", "--nvram", "none", "--debug", "--script", str(script), "--seconds", "20",
                stdin="\n".join(cmds) + "\n")
    out = r.stdout
    assert r.returncode == 0, r.stderr
    assert f"[breakpoint: _mlib_ik] F000:{entry & 0xFFFF:04X}" in out
    steps = re.findall(r"\[step: (\d+) clocks\] F000:([0-9A-F]{4}) _mlib_ik\+(\w+)", out)
    assert [(int(c) > 0, int(off, 16)) for c, off, _ in steps] == [(True, (entry + 1) & 0xFFFF),
                                                                   (True, (entry + 3) & 0xFFFF)]
    assert out.count("  55 89") == len(forms)                      # push bp; mov bp, sp -- each form, one place
    assert re.findall(r"\(dbg\) dis \S+ 1\n  (.*)\n", out) == [f"{entry:05X}  _mlib_ik: push bp"] * len(forms)
    assert "'0x12345678': 12345678h is beyond the 8086's 1 MB" in out
    assert "'100000': 100000h is beyond the 8086's 1 MB" in out
    assert "20000h..20001h: nothing is there" in out
    assert "? b: an argument is missing" in out
    last = out.split("(dbg) last 3\n")[1].split("(dbg)")[0].splitlines()
    assert len(last) == 3 and last[-1].startswith(f"  {entry + 1:05X}  mov bp, sp")
    assert "will stop at 15.000000 s" in out and "will stop after 100 more 8086 clocks" in out
