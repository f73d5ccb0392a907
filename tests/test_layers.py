"""The layers' contracts (pyproject.toml, dev/check_layers.py) hold, and
the check sees a violation, even one inside a function."""
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT

CHECK = [sys.executable, str(ROOT / "dev" / "check_layers.py")]


def test_the_tree_keeps_its_layers():
    r = subprocess.run(CHECK, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr
    assert "BROKEN" not in r.stdout and "KEPT" in r.stdout


@pytest.mark.parametrize("where,line,pair", [
    # a chip reaching for a CPU (at the top of the file)
    ("emulator/chips/i8255.py", "from ..cpu import i8085\n",
     "scara86.emulator.chips.i8255 -> scara86.emulator.cpu.i8085"),
    # the physics reaching for a tool, inside a function
    ("sim/cell.py", "\ndef _sneak():\n    from scara86.tools import trace\n    return trace\n",
     "scara86.sim.cell -> scara86.tools.trace"),
])
def test_a_violation_is_found_and_named(tmp_path, where, line, pair):
    for name in ("emulator", "sim", "tools", "scara86"):
        shutil.copytree(ROOT / name, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    with open(tmp_path / where, "a") as f:
        f.write(line)
    r = subprocess.run(CHECK + ["--root", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode != 0 and "BROKEN" in r.stdout
    assert pair in r.stdout, r.stdout[-3000:]
