"""Battery-backed RAM file and the doorbell latch."""
import pytest

from scara86.emulator.chips.doorbell import Doorbell
from scara86.emulator.chips.nvram import NVRAM, NVRAMError


def test_contents_survive_a_power_cycle(tmp_path):
    path = str(tmp_path / "cmos.bin")
    n = NVRAM(0x8000, path)
    n.data[0:4] = b"PROG"
    n.save()
    n.close()                                  # (power-off: written back, the file let go)
    again = NVRAM(0x8000, path)
    assert again.data[0:4] == b"PROG" and len(again.data) == 0x8000


def test_wrong_size_file_is_refused_and_left_alone(tmp_path):
    path = tmp_path / "cmos.bin"
    path.write_bytes(b"x" * 100)
    with pytest.raises(NVRAMError, match="100 bytes"):
        NVRAM(0x8000, str(path))
    assert path.read_bytes() == b"x" * 100


def test_no_file_means_blank_and_nothing_written(tmp_path):
    n = NVRAM(16)
    n.save()
    assert n.data == bytearray(16)


def test_doorbell_rings_on_write_and_reads_open_bus():
    d = Doorbell()
    rung = []
    d.on_ring = rung.append
    d.write(0, 0x00)
    d.write(0, 0xFF)
    assert rung == [True, False, True, False] and d.rings == 2          # a pulse per write
    assert d.read(0) == 0xFF
