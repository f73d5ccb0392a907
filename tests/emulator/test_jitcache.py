"""Compiled code kept in the user's cache and found again by content
(emulator/jitcache.py): two clones of the same code share it, an edit to
what the code is built from compiles anew, a cache that cannot be written
leaves numba's own caching, `scara86 warm` fills it ahead of a run."""
import json
import os
import shutil
import subprocess
import sys

from tests.conftest import ROOT

DIGEST = """
import json, sys
from scara86.emulator import jitcache
print(json.dumps({m: jitcache.source_digest(jitcache._ROOT + '/' + m) for m in sys.argv[1:]}))
"""

COMPILE = """
import json, sys
from scara86.emulator.cpu import muldiv8086 as M
M.muldiv_clocks(M.MUL, 16, 0, 1234, 77, False)
d = M.muldiv_clocks
print(json.dumps({"path": d._cache.cache_path, "hits": sum(d.stats.cache_hits.values()),
                  "misses": sum(d.stats.cache_misses.values())}))
"""


def tree(where):
    """A copy of the code (no caches), as a clone would have it."""
    for d in ("scara86", "emulator", "sim", "tools"):
        shutil.copytree(ROOT / d, where / d, ignore=shutil.ignore_patterns("__pycache__"))
    return where


def py(checkout, code, *args, cache=None):
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    env.pop("SCARA86_REFERENCE", None)
    if cache is not None:
        env["SCARA86_CACHE_DIR"] = str(cache)
    r = subprocess.run([sys.executable, "-c", code, *args], cwd=checkout, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


def test_the_key_is_the_code_read_through_its_imports_not_where_it_lies(tmp_path):
    mods = ["emulator/cpu/i8085_native.py", "sim/stepper.py"]
    a = tree(tmp_path / "a")
    b = tree(tmp_path / "b")
    first = py(a, DIGEST, *mods)
    assert py(b, DIGEST, *mods) == first                       # another folder, the same code
    with open(b / "tools" / "demo.py", "a") as f:              # not imported by either: no change
        f.write("\n# an edit\n")
    assert py(b, DIGEST, *mods) == first
    with open(b / "emulator" / "cpu" / "i8085_native_state.py", "a") as f:   # imported by the 8085's loop only
        f.write("\n# an edit\n")
    after = py(b, DIGEST, *mods)
    assert after[mods[0]] != first[mods[0]] and after[mods[1]] == first[mods[1]]
    with open(b / "emulator" / "board.py", "a") as f:          # the board description: both read it
        f.write("\n# an edit\n")
    again = py(b, DIGEST, *mods)
    assert again[mods[0]] not in (first[mods[0]], after[mods[0]]) and again[mods[1]] != first[mods[1]]


def test_a_second_clone_loads_what_the_first_compiled(tmp_path):
    cache = tmp_path / "cache"
    a = tree(tmp_path / "a")
    b = tree(tmp_path / "b")
    one = py(a, COMPILE, cache=cache)
    assert one["misses"] == 1 and one["hits"] == 0 and one["path"].startswith(str(cache))
    two = py(b, COMPILE, cache=cache)
    assert two["hits"] == 1 and two["misses"] == 0 and two["path"] == one["path"]
    with open(b / "emulator" / "cpu" / "muldiv8086.py", "a") as f:
        f.write("\n# an edit\n")
    three = py(b, COMPILE, cache=cache)
    assert three["misses"] == 1 and three["path"] != one["path"]


def test_a_cache_that_cannot_be_written_leaves_numbas_own(tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the cache folder would be")
    a = tree(tmp_path / "a")
    got = py(a, COMPILE, cache=blocker / "cache")
    assert not got["path"].startswith(str(blocker)) and got["misses"] == 1
    assert blocker.read_text() == "a file where the cache folder would be"


def test_warm_fills_the_cache_and_a_run_after_it_compiles_nothing(tmp_path):
    cache = tmp_path / "cache"
    env = {**os.environ, "SCARA86_CACHE_DIR": str(cache)}
    env.pop("SCARA86_REFERENCE", None)
    state = ("from scara86.emulator import jitcache; import json; "
             "print(json.dumps([jitcache.missing(), jitcache.notice()]))")
    before, said = py(ROOT, state, cache=cache)
    assert len(before) == 5 and said and "once for this version" in said and str(cache) in said
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "warm"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "compiled 5 modules" in r.stderr, r.stderr
    assert py(ROOT, state, cache=cache) == [[], None]
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "warm"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "already compiled" in r.stderr, r.stderr
    kept = sorted(p.relative_to(cache) for p in cache.rglob("*"))
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--seconds", "0.6", "--nvram", "none",
                        "--json"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    rep = json.loads(r.stdout)
    assert rep["emulated_s"] > 0.3 and "Servo board: 8085 answered PING" in rep["console"], r.stderr
    assert sorted(p.relative_to(cache) for p in cache.rglob("*")) == kept      # nothing compiled: nothing new
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "boot", "--seconds", "0", "--nvram", "none",
                        "--json"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    rep = json.loads(r.stdout)
    assert r.returncode == 0 and rep["emulated_s"] == 0 and "before the first instruction" in rep["stopped"]


def test_warm_removes_the_code_of_versions_unused_for_a_month_and_keeps_the_rest(tmp_path):
    cache = tmp_path / "cache"
    stale, recent, other = cache / ("i8085_native-" + "a" * 20), cache / ("stepper-" + "b" * 20), cache / "notes"
    for d in (stale, recent, other):
        d.mkdir(parents=True)
        (d / "x.nbi").write_text("")
    month = 31 * 86400
    import time
    for d in (stale, other):
        os.utime(d, (time.time() - month, time.time() - month))
    env = {**os.environ, "SCARA86_CACHE_DIR": str(cache)}
    env.pop("SCARA86_REFERENCE", None)
    r = subprocess.run([sys.executable, "-m", "scara86.tools.cli", "warm"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "1 folders of versions unused for 30 days removed" in r.stderr, r.stderr
    assert not stale.exists() and recent.exists() and other.exists()
    state = "from scara86.emulator import jitcache; import json; print(json.dumps(jitcache.missing()))"
    assert py(ROOT, state, cache=cache) == []                  # (the current version's kept, used just now)
