"""The CMOS store's host file when the host is not kind: a name that is a
symbolic link, a disk that fills up (issue 27 items 2 and 7)."""
import errno
import json
import os
import subprocess

import pytest

from scara86.emulator.chips import nvram as nvram_mod
from scara86.emulator.chips.nvram import NVRAM, NVRAMError
from tests.tools.test_cli import scara86

SIZE = 32768


def lset(tmp_path, nv, name, *more):
    script = tmp_path / f"{name}.txt"
    script.write_text(f"LSET {name} = 400, 100, 50, 0\n")
    return scara86("boot", "--script", str(script), "--nvram", str(nv), "--no-arm", "--json", *more)


def locations(nv):
    copy = nv.parent.parent / f"copy-of-{nv.name}"         # (read from a copy: the file itself untouched)
    copy.write_bytes(nv.read_bytes())
    r = scara86("boot", "--script", os.devnull, "--nvram", str(copy), "--no-arm", "--json")
    assert r.returncode == 0, r.stderr
    return {loc["name"] for loc in json.loads(r.stdout)["locations"] if loc["pose_mm"] is not None}


def test_a_save_through_a_symbolic_link_reaches_the_file_and_the_link_stays(tmp_path):
    real = tmp_path / "store" / "cmos.nvram"
    real.parent.mkdir()
    assert lset(tmp_path, real, "A").returncode == 0
    link = tmp_path / "link.nv"
    link.symlink_to(real)
    r = lset(tmp_path, link, "B")
    assert r.returncode == 0, r.stderr
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert {"A", "B"} <= locations(real)
    assert not (tmp_path / "link.nv.tmp").exists() and not (tmp_path / "link.nv.lock").exists()


def test_the_lock_is_the_file_s_whatever_name_reaches_it(tmp_path):
    real = tmp_path / "cmos.nvram"
    link = tmp_path / "other-name.nv"
    link.symlink_to(real)
    first = NVRAM(SIZE, str(real))
    try:
        with pytest.raises(NVRAMError, match="in use by another scara86"):
            NVRAM(SIZE, str(link))
    finally:
        first.close()
    NVRAM(SIZE, str(link)).close()               # (free again once the first lets go)


def test_a_write_the_disk_refuses_keeps_the_old_file_says_so_and_is_tried_again(tmp_path, monkeypatch):
    path = tmp_path / "cmos.nvram"
    nv = NVRAM(SIZE, str(path))
    said = []
    nv.on_error = said.append
    nv.data[0] = 0x11
    assert nv.checkpoint() and path.read_bytes()[0] == 0x11
    real_write = nvram_mod._write_file

    def full(p, blob):
        with open(p, "wb") as f:
            f.write(blob[:100])                  # (part of it went in before the disk filled)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(nvram_mod, "_write_file", full)
    nv.data[0] = 0x22
    assert nv.checkpoint() is False
    assert path.read_bytes()[0] == 0x11 and len(path.read_bytes()) == SIZE
    assert not (tmp_path / "cmos.nvram.tmp").exists()
    assert len(said) == 1 and "No space left on device" in said[0] and "trying again" in said[0]
    assert nv.checkpoint() is False and len(said) == 1          # (said once, tried each time)
    monkeypatch.setattr(nvram_mod, "_write_file", real_write)
    assert nv.checkpoint() and path.read_bytes()[0] == 0x22
    assert nv.failure is None and "saved in" in said[-1]
    nv.close()


def test_no_room_for_the_lock_is_a_clear_refusal(tmp_path, monkeypatch):
    real_write = os.write

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(os, "write", full)
    try:
        with pytest.raises(NVRAMError, match="cannot write its lock .*No space left"):
            NVRAM(SIZE, str(tmp_path / "cmos.nvram"))
    finally:
        monkeypatch.setattr(os, "write", real_write)


@pytest.fixture
def small_disk(tmp_path):
    """A 128 KiB tmpfs with room for the store but not for a second copy of
    it (the temporary file of an atomic save)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=128k", "tmpfs", str(mnt)], capture_output=True)
    if r.returncode != 0:
        pytest.fail(f"cannot mount a small tmpfs for the full-disk test: {r.stderr.decode().strip()}")
    yield mnt
    subprocess.run(["umount", str(mnt)])


def test_a_full_disk_from_the_command_line(tmp_path, small_disk):
    nv = small_disk / "cmos.nvram"
    assert lset(tmp_path, nv, "A").returncode == 0
    before = nv.read_bytes()
    filler = small_disk / "filler"
    try:
        with open(filler, "wb") as f:
            while True:
                f.write(b"\0" * 4096)
                f.flush()
    except OSError:
        pass
    r = lset(tmp_path, nv, "B")
    assert r.returncode == 3, (r.returncode, r.stderr)
    rep = json.loads(r.stdout)
    assert "No space left on device" in rep["nvram_error"] and "keeps the last save" in rep["nvram_error"]
    assert "cannot save the CMOS store" in r.stderr and "Traceback" not in r.stderr
    assert nv.read_bytes() == before and not (small_disk / "cmos.nvram.tmp").exists()
    filler.unlink()
    assert lset(tmp_path, nv, "C").returncode == 0              # (room again: saved as usual)
    assert {"A", "C"} <= locations(nv) and "B" not in locations(nv)
