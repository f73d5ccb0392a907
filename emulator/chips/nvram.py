"""Battery-backed CMOS RAM, kept in a host file between runs.

The memory itself is a bytearray that the CPU maps directly; this module
loads it from its file at power-on and writes it back (atomically, through
a temporary file) at power-off.  A file of the wrong size is refused with
a clear error rather than truncated or padded, so nothing stored is lost.
"""
from __future__ import annotations

import os


class NVRAMError(ValueError):
    pass


class NVRAM:
    def __init__(self, size: int, path: str | None = None, fill: int = 0x00):
        self.size = size
        self.path = path
        self.data = bytearray([fill]) * size
        if path and os.path.exists(path):
            blob = open(path, "rb").read()
            if len(blob) != size:
                raise NVRAMError(f"NVRAM file {path!r} holds {len(blob)} bytes; this board's "
                                 f"battery-backed RAM is {size} bytes. Move it aside to start blank.")
            self.data[:] = blob

    def save(self) -> None:
        if not self.path:
            return
        d = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(d, exist_ok=True)
        tmp = self.path + ".tmp"
        with open(tmp, "wb") as f:
            f.write(self.data)
        os.replace(tmp, self.path)
