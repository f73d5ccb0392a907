"""Where numba keeps the compiled native paths, so that a first run is as
fast as the second.

numba's own `cache=True` writes beside the source (`__pycache__/`) and
trusts a file's modification time: every fresh clone and every `pip
install` compiles the 8085 loop, the physics stepper and the divide clocks
again (about 20 s of nothing before the first prompt), and an edit to a
module the compiled code only takes constants from goes unseen.

Here the cache lives in the user's cache directory (platformdirs; or
SCARA86_CACHE_DIR), and a compiled function is found again by what it was
compiled from: the text of its module and of every project module that
module imports, numba's and Python's versions (numba adds the machine's
CPU and the function's bytecode to each entry's key).  Two clones of the
same commit share one compilation; any edit to what the code is built from
compiles anew.  `scara86 warm` compiles everything ahead of time (make's
install step runs it); a run that still has to compile says so first.

numba chooses a locator per function when it is decorated, from a list it
keeps (numba.core.caching.CacheImpl._locator_classes); `install` puts this
one first.  The list is numba's internals: where it is not there, numba's
own locators stand and nothing else changes (NUMBA_CACHE_LOCATOR_CLASSES,
a user's own choice, replaces the list and so wins too).
"""
from __future__ import annotations

import ast
import functools
import hashlib
import os
import sys

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))   # emulator/, sim/ ... stand here
_PACKAGES = ("emulator", "sim", "tools")
_installed = False


def cache_dir() -> str:
    """The folder compiled code goes into (SCARA86_CACHE_DIR wins)."""
    env = os.environ.get("SCARA86_CACHE_DIR")
    if env:
        return os.path.abspath(env)
    try:
        import platformdirs
        return os.path.join(platformdirs.user_cache_dir("scara86", appauthor=False), "numba")
    except ImportError:      # pragma: no cover - platformdirs is a dependency
        return os.path.join(os.path.expanduser("~"), ".cache", "scara86", "numba")


def _module_file(dotted: str) -> str | None:
    """A project module's source file from its dotted name (scara86.x.y,
    or x.y as the checkout's folders), or None when it is not ours."""
    parts = dotted.split(".")
    if parts[0] == "scara86":
        parts = parts[1:]
    if not parts or parts[0] not in _PACKAGES:
        return None
    base = os.path.join(_ROOT, *parts)
    for candidate in (base + ".py", os.path.join(base, "__init__.py")):
        if os.path.isfile(candidate):
            return candidate
    return None


def _package_of(path: str) -> str:
    return ".".join(os.path.relpath(os.path.dirname(path), _ROOT).split(os.sep))   # (an __init__.py's too)


@functools.lru_cache(maxsize=None)
def _imports(path: str) -> tuple:
    """The project files that `path` imports (anywhere in it: functions'
    imports count too, they can feed compiled code as much as the top)."""
    with open(path, "rb") as f:
        tree = ast.parse(f.read(), filename=path)
    package = _package_of(path)
    found = []
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            names = [stem] + [stem + "." + a.name for a in node.names]
        for name in names:
            f = _module_file(name)
            if f is not None:
                found.append(f)
    return tuple(found)


@functools.lru_cache(maxsize=None)
def source_digest(path: str) -> str:
    """What a compiled function in `path` was built from: its module and
    every project module reachable through imports, by content."""
    path = os.path.abspath(path)
    seen, todo = set(), [path]
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        todo.extend(_imports(p))
    h = hashlib.sha256()
    import numba
    h.update(("numba %s python %s\n" % (numba.__version__, sys.version)).encode())
    for p in sorted(seen):
        h.update(os.path.relpath(p, _ROOT).encode() + b"\0")
        with open(p, "rb") as f:
            h.update(hashlib.sha256(f.read()).digest())
    return h.hexdigest()


_touched: set = set()


def _touch(folder: str) -> None:
    """A folder's time set to now, once a process: when it was last used
    (numba only reads a cache it hits; prune() goes by this)."""
    if folder not in _touched:
        _touched.add(folder)
        os.utime(folder)


def prune(days: float = 30.0) -> list:
    """Remove the compiled code of versions no run has used for `days`
    (each version of the code leaves a folder of a few MB; two checkouts at
    different commits keep theirs while they are used).  Returns the
    folders removed."""
    import re
    import shutil
    import time
    root = cache_dir()
    try:
        names = os.listdir(root)
    except OSError:
        return []
    current = {os.path.basename(folder_of(rel)) for rel in NATIVE_MODULES}
    old = time.time() - days * 86400
    gone = []
    for name in names:
        path = os.path.join(root, name)
        if name in current or not re.fullmatch(r"[a-z0-9_]+-[0-9a-f]{20}", name) or not os.path.isdir(path):
            continue
        try:
            if os.path.getmtime(path) < old:
                shutil.rmtree(path)
                gone.append(path)
        except OSError:
            pass
    return gone


def _ours(py_file: str) -> bool:
    try:
        rel = os.path.relpath(os.path.abspath(py_file), _ROOT)
    except ValueError:           # another drive (Windows)
        return False
    return not rel.startswith("..") and rel.split(os.sep)[0] in _PACKAGES


def _make_locator():
    from numba.core.caching import _CacheLocator

    class ContentLocator(_CacheLocator):
        """A project function's cache: in the user's cache directory, one
        folder per content digest, found again by content (not mtime)."""

        def __init__(self, py_func, py_file):
            self._digest = source_digest(os.path.abspath(py_file))
            self._path = folder_of(os.path.abspath(py_file))
            self._lineno = py_func.__code__.co_firstlineno

        def get_cache_path(self):
            return self._path

        def get_source_stamp(self):
            return self._digest

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            if not _ours(py_file) or not os.path.isfile(py_file):
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
                _touch(self._path)
            except OSError:      # no writable cache directory: numba's own locators
                return None
            return self

    return ContentLocator


def install() -> None:
    """Put the content locator first in numba's list (once; before the
    project's compiled functions are decorated)."""
    global _installed
    if _installed:
        return
    _installed = True
    from numba.core import caching
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)   # (0.60 on; before)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):          # pragma: no cover - another numba: its own caching stands
        return
    classes.insert(0, _make_locator())


# The modules whose compiled code a run with the native paths needs
# (each one's cache folder is its digest's: missing() tells whether the
# next run compiles).
NATIVE_MODULES = ("emulator/cpu/i8085_native.py", "emulator/cpu/fasthook.py", "emulator/cpu/fasthook_mmio.py",
                  "sim/stepper.py", "emulator/cpu/muldiv8086.py")


def folder_of(path: str) -> str:
    """The cache folder of the compiled functions in project file `path`."""
    path = os.path.join(_ROOT, path) if not os.path.isabs(path) else path
    name = os.path.splitext(os.path.basename(path))[0]
    return os.path.join(cache_dir(), "%s-%s" % (name, source_digest(path)[:20]))


def missing() -> list[str]:
    """The native modules with nothing compiled for this code in the cache
    yet: the next run compiles them (tens of seconds, once)."""
    out = []
    for rel in NATIVE_MODULES:
        try:
            held = any(n.endswith(".nbi") for n in os.listdir(folder_of(rel)))
        except OSError:
            held = False
        if not held:
            out.append(rel)
    return out


def notice() -> str | None:
    """What to tell a user before a run that has to compile, or None."""
    todo = missing()
    if not todo:
        return None
    names = ", ".join(os.path.splitext(os.path.basename(p))[0] for p in todo)
    return (f"compiling the native code for this machine ({names}): once for this version, "
            f"about 20 s; kept in {cache_dir()} (`scara86 warm` does it ahead)")
