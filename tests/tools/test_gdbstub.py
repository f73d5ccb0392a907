"""--gdb PORT: a real `gdb -batch` attaches over the remote protocol, stops
at an address from the symbol map, and reads what the emulator holds."""
import re
import shutil
import subprocess
import sys

from scara86.emulator.console import ConsoleSession
from scara86.emulator.debugger import Debugger
from scara86.emulator.symbols import SymbolMap
from tests.conftest import MAIN_ROM, ROOT
from tests.emulator.test_probe import machine

SCRIPT = "LSET A = 400, 100, 50, 0\n"


def emulator_at_mlib_ik():
    """The same run under the Python debugger: registers and kin_pose's first
    word at mlib_ik's entry."""
    m = machine()
    dbg = Debugger(m)
    dbg.break_at("mlib_ik")
    stop = dbg.cont(until_s=10, poll=ConsoleSession(m).script(SCRIPT.splitlines()).poll)
    assert stop.kind == "breakpoint"
    return dbg.regs(), dbg.linear_ip(), dbg.word(dbg.address("_kin_pose"))


def _gdb_batch(tmp_path, commands: list, before: list = ()) -> str:
    gdb = shutil.which("gdb-multiarch") or shutil.which("gdb")
    assert gdb, "gdb is installed by the test set-up (make toolchain)"
    script = tmp_path / "s.txt"
    script.write_text(SCRIPT)
    emu = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none", "--gdb", "0",
                            "--script", str(script), "--seconds", "3"], cwd=ROOT, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)", emu.stderr.readline()).group(1))
        args = [gdb, "-batch", "-nx"]
        for c in [*before, "set architecture i8086", f"target remote 127.0.0.1:{port}", *commands, "detach"]:
            args += ["-ex", c]
        out = subprocess.run(args, capture_output=True, text=True, timeout=120).stdout
        assert emu.wait(timeout=120) == 0
    finally:
        emu.kill()
    return out


def test_gdb_batch_breaks_at_a_mapped_address_and_reads_registers_and_memory(tmp_path):
    syms = SymbolMap.beside(str(MAIN_ROM))
    entry, pose = syms.linear("_mlib_ik"), syms.linear("_kin_pose")
    out = _gdb_batch(tmp_path, [f"break *{entry:#x}", "continue", "info registers eax esp ebp esi edi eip cs ss ds",
                                f"x/1xh {pose:#x}"])
    regs, pc, word = emulator_at_mlib_ik()
    got = {name: int(v, 16) for name, v in re.findall(r"^(\w+)\s+0x([0-9a-f]+)", out, re.M)}
    assert f"Breakpoint 1, {entry:#010x}" in out, out
    assert got["eip"] == pc == entry
    for gname, ename in (("eax", "ax"), ("esp", "sp"), ("ebp", "bp"), ("esi", "si"), ("edi", "di"),
                         ("cs", "cs"), ("ss", "ss"), ("ds", "ds")):
        assert got[gname] == regs[ename], gname
    assert re.search(rf"{pose:#x}:\s+0x([0-9a-f]{{4}})", out).group(1) == f"{word:04x}"


def test_gdb_stepi_runs_one_instruction_as_the_debugger_steps(tmp_path):
    """gdb's stepi is the debugger's step: the same 20 addresses from
    mlib_ik's entry, each the next instruction or a call's, a jump's or a
    return's target (tests/emulator/test_debugger.py checks those)."""
    entry = SymbolMap.beside(str(MAIN_ROM)).linear("_mlib_ik")
    m = machine()
    dbg = Debugger(m)
    dbg.break_at("mlib_ik")
    dbg.cont(until_s=10, poll=ConsoleSession(m).script(SCRIPT.splitlines()).poll)
    dbg.delete("mlib_ik")
    want = []
    for _ in range(20):
        dbg.step()
        want.append(dbg.linear_ip())
    out = _gdb_batch(tmp_path, [f"break *{entry:#x}", "continue", "delete"] + ["stepi", "p/x $pc"] * 20)
    got = [int(v, 16) for v in re.findall(r"^\$\d+ = (0x[0-9a-f]+)", out, re.M)]
    assert got == want, out[-600:]
    assert want[0] == entry + 1


def test_gdb_with_the_symbol_file_breaks_by_name_and_names_the_callers(tmp_path):
    """firmware/images/main.elf (tools/elfsyms.py): `break mlib_ik` by its C
    name -- gdb puts it past the prologue, inside a block --, `bt` through
    bcc's frames to main, `info symbol`, `finish` to the caller."""
    elf = MAIN_ROM.with_suffix(".elf")
    out = _gdb_batch(tmp_path, ["break mlib_ik", "continue", "bt", "info symbol $pc", "finish"],
                     before=["set osabi none", f"file {elf}"])
    syms = SymbolMap.beside(str(MAIN_ROM))
    entry = syms.linear("_mlib_ik")
    at = re.search(r"Breakpoint 1, (0x[0-9a-f]+) in mlib_ik \(\)", out)
    assert at, out
    assert entry < int(at.group(1), 16) <= entry + 8                 # (past push bp; mov bp, sp ...)
    frames = re.findall(r"^#(\d+)\s+0x([0-9a-f]+) in (\w+) \(\)", out, re.M)
    names = [n for _, _, n in frames]
    assert names[:2] == ["mlib_ik", "mcom_lset"] and "main" in names, out
    lset = syms.linear("_mcom_lset")
    ret = int(frames[1][1], 16)
    assert lset < ret < lset + syms.size("_mcom_lset")
    assert f"mlib_ik + {int(at.group(1), 16) - entry} in section .text" in out
    assert re.search(rf"^0x0*{ret:x} in mcom_lset \(\)", out.split("in section .text")[1], re.M), out   # (finish)
