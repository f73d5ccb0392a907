"""The 8086 core's memory map (a part of I8086: i8086.py)."""
from __future__ import annotations

import ctypes

import numpy as np
from unicorn import UC_MEM_FETCH_UNMAPPED, UC_MEM_READ_UNMAPPED, UC_MEM_WRITE_UNMAPPED

from . import fasthook, fasthook_mmio

try:    # the C entry point itself: the Python wrapper costs ~4 us per read
    from unicorn.unicorn_py3.unicorn import uclib as _uclib
except ImportError:     # pragma: no cover - other binding layouts
    _uclib = None


class MemoryMap:
    """I8086's memory map: the regions smaller than a page (the dual-port
    RAM) as MMIO, the EPROM read-only, writes to it and accesses to no
    region reported as faults."""

    def _map_small(self, r, buf) -> None:
        """A region smaller than Unicorn's 4 KB page (the 2 KB dual-port RAM):
        mapped as MMIO over its page, so the rest of the page stays unmapped
        and is reported like any other hole in the map."""
        page = r.base & ~0xFFF
        lo, hi = r.base - page, r.base - page + r.size

        def read(uc, off, size, _):
            if lo <= off and off + size <= hi:
                peer = self.dpram_peer
                if peer is not None:
                    value = int.from_bytes(peer.main_read(self.now_cycles() * self.tpc, off - lo, size), "little")
                else:
                    value = int.from_bytes(buf[off - lo: off - lo + size], "little")
                if self.on_mmio is not None:
                    self.on_mmio("r", page + off, size, value)
                return value
            self._mmio_hole(off, size, 0, False)
            return (1 << (8 * size)) - 1

        def write(uc, off, size, value, _):
            if lo <= off and off + size <= hi:
                if self.on_mmio is not None:
                    self.on_mmio("w", page + off, size, value)
                peer = self.dpram_peer
                if peer is not None:
                    peer.main_write(self.now_cycles() * self.tpc, off - lo, value.to_bytes(size, "little"))
                else:
                    buf[off - lo: off - lo + size] = value.to_bytes(size, "little")
            else:
                self._mmio_hole(off, size, value, True)

        self._keep.append((read, write))
        self._small = (page, r, buf, read, write)
        self._small_native = False
        if fasthook.enabled():
            self._map_small_native()
        else:
            self.uc.mmio_map(page, 0x1000, read, None, write, None)

    def _map_small_native(self) -> None:
        """The small region's page with the native callbacks (fasthook_mmio.native_mmio)."""
        from unicorn.unicorn_py3.unicorn import uclib
        page, r, buf, _, _ = self._small
        lo = r.base - page
        rd, wr = fasthook_mmio.native_mmio(lo, lo + r.size)
        cbuf = (ctypes.c_ubyte * r.size).from_buffer(buf)
        self._keep.append(cbuf)
        err = uclib.uc_mmio_map(self.uc._uch, ctypes.c_uint64(page), ctypes.c_size_t(0x1000),
                                ctypes.c_void_p(rd.address), ctypes.c_void_p(ctypes.addressof(cbuf)),
                                ctypes.c_void_p(wr.address), ctypes.c_void_p(ctypes.addressof(cbuf)))
        if err:
            raise RuntimeError(f"uc_mmio_map of the native dual-port RAM callbacks failed ({err})")
        self._small_native = True

    @property
    def on_mmio(self):
        return self._on_mmio

    @on_mmio.setter
    def on_mmio(self, callback) -> None:
        """callback(direction, linear, size, value) at every access of the
        small region (the probe's tap): its page goes back to the Python
        callbacks, which call it."""
        self._on_mmio = callback
        if callback is not None:
            self._python_mmio()

    @property
    def dpram_peer(self):
        return self._dpram_peer

    @dpram_peer.setter
    def dpram_peer(self, peer) -> None:
        """The other board of the dual-port RAM (emulator.servoboard.ServoBoard:
        `main_read` / `main_write` with the access's master tick, its
        `pending` list): every access of the small region goes to it --
        through the Python callbacks, or with the native hook the native
        ones that put a write on its list themselves (fasthook_mmio.peer_mmio)."""
        self._dpram_peer = peer
        if peer is None:
            return
        if self._native is None or self.on_mmio is not None:
            self._python_mmio()
            return
        from unicorn.unicorn_py3.unicorn import uclib
        page, r, _, _, _ = self._small
        lo = r.base - page
        from .i8085_native import P_HEAD
        rd, wr = fasthook_mmio.peer_mmio()
        pend = peer.pending
        ctx = np.array([self._native.a.ctypes.data, pend.ctypes.data, (len(pend) - P_HEAD) // 3,
                        lo, lo + r.size, self.tpc], dtype=np.int64)
        self._keep.append((ctx, pend))
        self.uc.mem_unmap(page, 0x1000)
        err = uclib.uc_mmio_map(self.uc._uch, ctypes.c_uint64(page), ctypes.c_size_t(0x1000),
                                ctypes.c_void_p(rd.address), ctypes.c_void_p(ctx.ctypes.data),
                                ctypes.c_void_p(wr.address), ctypes.c_void_p(ctx.ctypes.data))
        if err:
            raise RuntimeError(f"uc_mmio_map of the dual-port RAM's peer callbacks failed ({err})")
        self.uc.ctl_remove_cache(0, 0x110000)
        self._small_native = True

    def _python_mmio(self) -> None:
        if getattr(self, "_small_native", False):
            page, _, _, read, write = self._small
            self.uc.mem_unmap(page, 0x1000)
            self.uc.mmio_map(page, 0x1000, read, None, write, None)
            self.uc.ctl_remove_cache(0, 0x110000)
            self._small_native = False

    def _mmio_hole(self, offset: int, size: int, value: int, write: bool) -> None:
        """An access of the small region's page outside the region (from the
        Python callbacks or the native ones): reported as a hole of the map."""
        page = self._small[0]
        what = f"write of {size} byte(s)" if write else f"read of {size} byte(s)"
        self._fault_at("unmapped-memory", page + offset, f"{what}; nothing is mapped here")

    def _fault_at(self, kind, where, detail) -> None:
        if self.on_fault:
            self.on_fault(kind, where, detail)

    def watch_byte(self, addr: int, on_read, on_write) -> None:
        """Tell on_read(addr) / on_write(addr) of every access the code makes
        to the byte at linear `addr` (the RAM's parity chip: a byte it holds
        bad), until `unwatch_byte` (which must not be called from inside
        on_read / on_write: Unicorn is running the hook).  The decoded blocks
        are made again, so that the hook sees accesses from code already
        translated.  While any byte is watched every access pays Unicorn's
        memory-hook check."""
        from unicorn import UC_HOOK_MEM_READ, UC_HOOK_MEM_WRITE, UC_MEM_WRITE
        if not hasattr(self, "_watched"):
            self._watched = {}                    # (Unicorn's hook handles: the host's, not state)
        if addr in self._watched:
            return

        def hook(uc, access, address, size, value, _):
            if address <= addr < address + size:
                (on_write if access == UC_MEM_WRITE else on_read)(addr)
            return True
        self._watched[addr] = self.uc.hook_add(UC_HOOK_MEM_READ | UC_HOOK_MEM_WRITE, hook, None,
                                               max(0, addr - 1), addr)
        self.uc.ctl_remove_cache(0, 1 << 20)

    def unwatch_byte(self, addr: int) -> None:
        h = getattr(self, "_watched", {}).pop(addr, None)
        if h is not None:
            self.uc.hook_del(h)
            self.uc.ctl_remove_cache(0, 1 << 20)

    # --- registers --------------------------------------------------------
    def patch(self, addr: int, data: bytes) -> None:
        """Bytes written into the memory the 8086 sees from outside it (a
        debugger), the EPROM included: its buffer and Unicorn's copy, and
        every decoded block over them made again when next run."""
        end = addr + len(data)
        for r in self.regions:
            if r.base <= addr and end <= r.base + r.size:
                break
        else:
            raise ValueError(f"{addr:05X}h..{end - 1:05X}h is not inside one memory region")
        self.buffers[r.name][addr - r.base:end - r.base] = data
        if r.kind == "rom":                       # (Unicorn's own copy; the others map their buffers)
            self.uc.mem_write(addr, bytes(data))
        for a in [a for a, b in self._blocks.items() if a < end and a + b.size > addr]:
            del self._blocks[a]
        if self._native is not None:
            self._native.forget(addr, end)
        self.uc.ctl_remove_cache(addr, end)

    def _on_rom_write(self, uc, access, address, size, value, _):
        if self.on_fault:
            self.on_fault("rom-write", address & 0xFFFFF, f"write of {value:0{size * 2}X}h dropped: EPROM")
        return True                                 # the write is skipped, execution goes on

    def _on_unmapped(self, uc, access, address, size, value, _):
        address &= 0xFFFFFFFF
        kind = {UC_MEM_READ_UNMAPPED: "read", UC_MEM_WRITE_UNMAPPED: "write",
                UC_MEM_FETCH_UNMAPPED: "fetch"}.get(access, "access")
        if access == UC_MEM_FETCH_UNMAPPED or address >= 0x110000:
            self._halt_cpu(f"instruction fetch from unmapped address {address:05X}h")
            return False
        if self.on_fault:
            self.on_fault("unmapped-memory", address, f"{kind} of {size} byte(s); nothing is mapped here")
        # Open bus: map a page of FFh for the retried access; it is dropped
        # when the CPU next stops (within a quantum), so later accesses are
        # reported again.
        page = address & ~0xFFF
        uc.mem_map(page, 0x1000)
        uc.mem_write(page, b"\xff" * 0x1000)
        self._void_pages.append(page)
        return True

    def _unmap_voids(self) -> None:
        for page in self._void_pages:
            self.uc.mem_unmap(page, 0x1000)
        self._void_pages.clear()
