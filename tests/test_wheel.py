"""What `pip install .` gives a user: a wheel whose scara86 boots from any
directory (the ROMs, maps, examples and baselines are package data), and
whose code installs under the scara86 name alone (no top-level emulator,
tools or sim to collide with another package's)."""
import os
import subprocess
import sys
import venv
import zipfile

import pytest

from tests.conftest import ROOT


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                        "-w", str(out), str(ROOT)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (path,) = out.glob("scara86-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """A fresh venv with the wheel installed.  Its dependencies are this
    venv's (a .pth names our site-packages: no download), but scara86 is
    the wheel's, and nothing of the checkout is on its path."""
    env_dir = tmp_path_factory.mktemp("venv")
    venv.create(env_dir, with_pip=False)
    py = env_dir / "bin" / "python"
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          capture_output=True, text=True, check=True).stdout.strip()
    ours = [p for p in sys.path if p.endswith("site-packages")]
    with zipfile.ZipFile(wheel) as z:
        z.extractall(site)                  # (what pip does with a pure wheel, less the RECORD bookkeeping)
    with open(os.path.join(site, "deps.pth"), "w") as f:
        f.write("\n".join(ours) + "\n")
    scripts = env_dir / "bin" / "scara86"
    scripts.write_text(f"#!{py}\nimport sys\nfrom scara86.tools.cli import main\nsys.exit(main())\n")
    scripts.chmod(0o755)
    return env_dir


def test_the_wheel_installs_under_its_own_name_with_its_data(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.startswith("scara86-")}
    assert tops == {"scara86"}, tops
    for needed in ("scara86/firmware/images/main.rom", "scara86/firmware/images/servo.rom",
                   "scara86/firmware/images/main.map.json", "scara86/firmware/images/main.elf",
                   "scara86/firmware/main/tokens.h", "scara86/examples/palletize.txt",
                   "scara86/baselines/motion.json", "scara86/emulator/cpu/i8086.py"):
        assert needed in names, needed


def _run(installed, tmp_path, *args, timeout=300):
    empty = tmp_path / "elsewhere"
    empty.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    return subprocess.run([str(installed / "bin" / "scara86"), *args], cwd=empty, capture_output=True,
                          text=True, timeout=timeout, env=env)


def test_it_is_the_wheels_code_that_runs(installed, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}     # (as _run: the wheel's own path)
    r = subprocess.run([str(installed / "bin" / "python"), "-c", "import scara86.resources as r; print(r.ROOT)"],
                       cwd=tmp_path, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().startswith(str(installed)) and r.stdout.strip() != str(ROOT)


def test_the_demo_runs_from_an_empty_directory(installed, tmp_path):
    r = _run(installed, tmp_path, "demo", "--seconds", "3")
    assert "cannot read" not in r.stderr and "no such ROM image" not in r.stderr, r.stderr
    assert "real time" in r.stdout, r.stdout[-2000:] + r.stderr
    assert not any((tmp_path / "elsewhere").iterdir())        # nothing written where it ran (--nvram none)


def test_boot_with_a_script_runs_from_an_empty_directory(installed, tmp_path):
    script = tmp_path / "s.txt"
    script.write_text("LDIR\n")
    r = _run(installed, tmp_path, "boot", "--nvram", "none", "--script", str(script), "--seconds", "3", "--json")
    assert r.returncode == 0, r.stderr
    assert '"emulated_s"' in r.stdout
    # a shipped example by its repository path, and a shipped baseline by name
    r = _run(installed, tmp_path, "servo-timing", "--script", "examples/palletize.txt", "--seconds", "1",
             "--baseline", "idle")
    assert "cannot read" not in r.stderr and "Traceback" not in r.stderr, r.stderr
