"""Shared test helpers: where things are, and tiny ROM images for CPU tests."""
from __future__ import annotations

import gzip
import json
import os
from pathlib import Path

import pytest

from scara86.tools.film import prepare_gl

prepare_gl()          # offscreen GL for the film's tests, chosen before MuJoCo is first imported

ROOT = Path(__file__).resolve().parent.parent
# Test vectors carried in the repository (copied from the brief's
# shared/testdata, licences beside them) so that a clone runs anywhere.
TESTDATA = Path(os.environ.get("SCARA86_TESTDATA", ROOT / "testdata"))
SST = TESTDATA / "sst8086"
MAIN_ROM = ROOT / "firmware" / "images" / "main.rom"


@pytest.fixture(scope="session")
def sst_vectors():
    path = SST / "tests-50.json.gz"
    assert path.exists(), f"the sst8086 vectors are missing: {path} (set SCARA86_TESTDATA)"
    return json.load(gzip.open(path))


@pytest.fixture(scope="session")
def sst_metadata():
    return json.load(open(SST / "metadata.json"))["opcodes"]


def make_rom(code: bytes, at: int = 0) -> bytes:
    """A valid 64 KB EPROM image: `code` at F000:`at`, reset JMP to it, checksum."""
    from scara86.emulator.romimage import RESET_OFFSET, checksum_fix
    img = bytearray(b"\xff" * 0x10000)
    img[at:at + len(code)] = code
    img[RESET_OFFSET:RESET_OFFSET + 5] = bytes([0xEA, at & 0xFF, at >> 8, 0x00, 0xF0])
    checksum_fix(img)
    return bytes(img)
