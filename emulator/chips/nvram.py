"""Battery-backed CMOS RAM, kept in a host file between runs.

The memory itself is a bytearray that the CPU maps directly; this module
loads it from its file at power-on and writes it back atomically (a
temporary file, then a rename).  A file of the wrong size is refused with
a clear error rather than truncated or padded, so nothing stored is lost.

So that no save is lost to a killed emulator, the host writes the file
whenever the firmware is back at its prompt with the store changed
(`checkpoint`, called by the console session when the firmware waits for
input: a command has completed, so the store is whole), and on every exit
path.  At power-on the path is checked (not a directory, writable) and an
exclusive lock taken on `path + ".lock"` (never renamed, unlike the file),
so a second emulator on the same file is refused at once instead of one
of them silently losing its saves.

A name that is a symbolic link stands for the file it points to: the lock
and the atomic replace are taken on that file (a rename onto the link's
name would replace the link, and the store would never see the save).

A write that fails (a full disk, a quota, a read-only remount) leaves the
old file as it was and no temporary file behind; the failure is said
through `on_error` (the console says it) and kept in `failure`, and the
next checkpoint tries again.

The battery (revision B, docs/board.md): a comparator on it drives
`battery_good` (the 8255's PC5, 1 = good).  A low battery still keeps the
store; a dead one does not: what the file holds after power-off is what
the RAM powers up with then -- a pattern of its own, the same every time
(`lost_contents`) -- and the firmware's checksums find it.  Both are
faults a test breaks on purpose (emulator/inject.py), never the normal
state.
"""
from __future__ import annotations

import fcntl
import os

from ..wiring import Lines

BATTERY_STATES = ("good", "low", "dead")


def lost_contents(size: int) -> bytes:
    """What a static RAM without its battery holds at the next power-on:
    bits that settle as each cell's imbalance has them -- here the same
    pseudo-random bytes every time (ANSI C's example rand(), X3.159-1989
    4.10.2.2), so that a run with a dead battery repeats byte for byte."""
    out = bytearray(size)
    x = 0x5CA8
    for i in range(size):
        x = (x * 1103515245 + 12345) & 0x7FFFFFFF
        out[i] = (x >> 16) & 0xFF
    return bytes(out)


def _process(pid: str) -> str:
    """"pid N: its command line" where the system says (Linux's /proc)."""
    try:
        with open(f"/proc/{int(pid)}/cmdline", "rb") as f:
            cmd = f.read(300).replace(b"\0", b" ").decode("utf-8", "replace").strip()
    except (OSError, ValueError):
        return f"pid {pid}"
    return f"pid {pid}: {cmd}" if cmd else f"pid {pid}"


class NVRAMError(ValueError):
    pass


def _write_file(path: str, blob: bytes) -> None:
    """`blob` into a new file at `path`, on the disk before it returns."""
    with open(path, "wb") as f:
        f.write(blob)
        f.flush()
        os.fsync(f.fileno())


class NVRAM(Lines):
    PART = "CMOS RAM"
    OUTPUTS = {"battery_good": "on_battery_good"}
    # The host file it is bound to is the run's, not the machine's.
    SNAPSHOT_SKIP = ("path", "name", "_lock", "_saved", "read_only", "size", "failure", "on_error")

    def __init__(self, size: int, path: str | None = None, fill: int = 0x00, read_only: bool = False):
        """`read_only`: load the file and never write it back (a host tool
        reading a store another emulator may have open)."""
        self.size = size
        self.name = path                      # (as the user gave it, for messages)
        if path:
            path = os.path.realpath(path)     # (a link: the file it points to)
        self.path = path
        self.failure = None                   # why the last write failed, the host's words (None: it did not)
        self.on_error = None                  # callback(message): a failed write, or the first good one after
        self.data = bytearray([fill]) * size
        self._lock = None
        self.battery = "good"                 # BATTERY_STATES
        self.on_battery_good = None           # callback(level): the comparator's output
        if path and read_only and not os.path.isfile(path):
            raise NVRAMError(f"no NVRAM file {self.name!r}")
        if path and not read_only:
            self._check_path(self.name, path)
            self._take_lock(path)
        if path and os.path.exists(path):
            try:
                with open(path, "rb") as f:
                    blob = f.read(size + 1)
            except OSError as e:
                self.close()
                raise NVRAMError(f"NVRAM file {self.name!r} cannot be read: {e.strerror}") from None
            if len(blob) != size:
                self.close()
                raise NVRAMError(f"NVRAM file {self.name!r} holds {os.path.getsize(path)} bytes; this board's "
                                 f"battery-backed RAM is {size} bytes. Move it aside to start blank.")
            self.data[:] = blob
        if read_only:
            self.path = None
        self._saved = bytes(self.data)       # what the file holds (or would, blank)
        self.whole = bytes(self.data)        # the store as it was when last whole (at a prompt)

    @staticmethod
    def _check_path(name: str, path: str) -> None:
        """`name` as given, `path` the file it resolves to."""
        shown = name if name == path else f"{name} (-> {path})"
        if os.path.isdir(path):
            raise NVRAMError(f"NVRAM file {shown!r} is a directory; give a file name")
        d = os.path.dirname(path)
        if not os.path.isdir(d):
            raise NVRAMError(f"NVRAM file {shown!r}: the folder {d!r} does not exist")
        if not os.access(d, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
            raise NVRAMError(f"NVRAM file {shown!r} cannot be written here: saves would be lost")

    def _take_lock(self, path: str) -> None:
        lock = path + ".lock"
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise NVRAMError(f"NVRAM file {self.name!r}: cannot make its lock {lock!r} ({e.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            owner = os.read(fd, 32).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise NVRAMError(f"NVRAM file {self.name!r} is in use by another scara86 ({_process(owner)}); "
                             "two emulators on one store would lose each other's saves: give this one "
                             "its own --nvram FILE, or --nvram none") from None
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError as e:
            os.close(fd)
            raise NVRAMError(f"NVRAM file {self.name!r}: cannot write its lock {lock!r} ({e.strerror}); "
                             "saves would be lost") from None
        self._lock = fd

    def set_battery(self, state: str) -> None:
        if state not in BATTERY_STATES:
            raise ValueError(f"battery state {state!r}: one of {', '.join(BATTERY_STATES)}")
        self.battery = state
        self.publish()

    def publish(self) -> None:
        """The comparator's output onto its line (also once at power-on)."""
        if self.on_battery_good:
            self.on_battery_good(self.battery == "good")

    def checkpoint(self) -> bool:
        """The store is whole now (the firmware waits at its prompt): keep
        this state, and write the file if it changed.  True if written."""
        if self.data == self._saved:
            self.whole = self._saved
            return False
        self.whole = bytes(self.data)
        return self._write(self.whole)

    def save(self, whole_only: bool = False) -> bool:
        """Write the memory back (power-off); False if it could not be
        (`failure` says why).  `whole_only`: the state of the last
        checkpoint instead, for an exit in the middle of a command (a
        signal), where the store may be half way through a change."""
        return self._write(self.whole if whole_only else bytes(self.data))

    def _write(self, blob: bytes) -> bool:
        """The file replaced by `blob`, whole or not at all; False (and
        said) if the host would not take it."""
        if not self.path:
            return True
        if self.battery == "dead":
            blob = lost_contents(self.size)   # (the store is kept only while powered: at power-off it is gone)
        tmp = self.path + ".tmp"
        try:
            _write_file(tmp, blob)
            os.replace(tmp, self.path)
        except OSError as e:
            try:
                os.remove(tmp)
            except OSError:
                pass
            failure = e.strerror or str(e)
            if failure != self.failure and self.on_error is not None:
                self.on_error(f"cannot save the CMOS store in {self.name}: {failure}; "
                              "the file keeps the last save, trying again at the next prompt")
            self.failure = failure
            return False
        self._saved = blob
        if self.failure is not None:
            self.failure = None
            if self.on_error is not None:
                self.on_error(f"the CMOS store is saved in {self.name} again")
        return True

    def close(self) -> None:
        if self._lock is not None:
            os.close(self._lock)              # (the lock goes with it)
            self._lock = None
