"""Check the layers' contracts (pyproject.toml, [tool.importlinter]) on
the real import graph, function-level imports included.

import-linter finds a package's modules by walking its folder, and
scara86's subpackages live beside it in a checkout (scara86/__init__.py
extends its search path to them).  So the check runs on a scratch tree
that holds them where a wheel would: scara86/ with links to emulator/,
sim/ and tools/.  `--root DIR` checks another tree of the same shape (the
test of the check itself does, with a violation written in).

    python dev/check_layers.py [--root DIR]
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("emulator", "sim", "tools")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=HERE, help="the checkout to check (default: this one)")
    a = ap.parse_args(argv)
    root = os.path.abspath(a.root)
    with tempfile.TemporaryDirectory() as tmp:
        pkg = os.path.join(tmp, "scara86")
        os.mkdir(pkg)
        shutil.copy(os.path.join(root, "scara86", "__init__.py"), pkg)
        for name in os.listdir(os.path.join(root, "scara86")):
            if name.endswith(".py") and name != "__init__.py":
                shutil.copy(os.path.join(root, "scara86", name), pkg)
        for name in PACKAGES:
            os.symlink(os.path.join(root, name), os.path.join(pkg, name))
        lint = os.path.join(os.path.dirname(sys.executable), "lint-imports")
        env = {**os.environ, "PYTHONPATH": tmp, "PYTHONDONTWRITEBYTECODE": "1"}
        r = subprocess.run([lint, "--no-cache", os.path.join(root, "pyproject.toml")], cwd=tmp, env=env)
        return r.returncode


if __name__ == "__main__":
    sys.exit(main())
