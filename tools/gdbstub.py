"""`scara86 boot --gdb PORT`: the GDB remote serial protocol for the 8086.

    scara86 boot --gdb 1234 --script S &
    gdb -ex 'set architecture i8086' -ex 'target remote 127.0.0.1:1234'

GDB's i8086 is its i386 in 16-bit code: registers as eax ... gs, 32 bits
each.  Addresses are linear (20 bits): `$pc` (eip) is CS x 16 + IP, `x
0x8d110` reads that linear byte, and `break *0xfbdde` (an address from the
symbol map: F000:BDDE) stops there; cs and the other segment registers
hold their real values.  The machine runs under emulator/debugger.py, so a
run that GDB stops and continues is the run that never stopped.

Served: ? g G p m M c s (vCont c/s) Z0/z0 (breakpoints), Z2/z2 Z3/z3
Z4/z4 (write, read, access watchpoints), k, D, qSupported, qAttached,
qC, qfThreadInfo/qsThreadInfo, and Ctrl-C while running (checked between
quanta).  The 8085 has no GDB target: `scara86 boot --debug` serves it.
Listens on 127.0.0.1 only unless --gdb-host says otherwise.

A packet is taken only whole and with the right checksum (else `-`, and
GDB sends it again); one larger than PACKET_SIZE (said in qSupported) is
dropped unread past that size with a `-`.  A malformed packet is answered
`E01`, an address outside the 8086's memory `E02`, a length past the
packet size `E03`, a write into the EPROM `E04` unless the run allows it
(`--gdb-write-eprom`: the image in memory is patched, the blocks decoded
from it made again).  A GDB that hangs up without `D` or `k` may attach
again: the stub waits for the next one.
"""
from __future__ import annotations

import socket

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.debugger import Debugger

# GDB's i386 register order ('g' packet), 4 bytes each.
GDB_REGS = ("eax", "ecx", "edx", "ebx", "esp", "ebp", "esi", "edi", "eip", "eflags",
            "cs", "ss", "ds", "es", "fs", "gs")
SIGTRAP = 5
PACKET_SIZE = 16 * 1024          # the largest packet we take (GDB reads memory in pieces this big)
E_MALFORMED, E_ADDRESS, E_TOO_LONG, E_EPROM = "E01", "E02", "E03", "E04"


class _Bad(ValueError):
    """A packet that cannot be carried out: the error reply to send."""



class GDBStub:
    def __init__(self, machine, session, runner, port: int, host: str = "127.0.0.1", log=None,
                 eprom_writes: bool = False):
        self.m = machine
        self.session = session
        self.runner = runner
        self.dbg = Debugger(machine)
        self.log = log
        self.eprom_writes = eprom_writes
        self.server = socket.create_server((host, port))
        self.port = self.server.getsockname()[1]
        self.conn = None
        self._last_stop = None

    # --- transport --------------------------------------------------------------
    def accept(self) -> None:
        self.conn, _ = self.server.accept()
        self.conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._buf = b""
        self._skip_to_next = False           # (an overlong packet's tail is being read past)

    def _read_packet(self):
        """The next whole packet's payload with a good checksum (acknowledged
        `+`), b"\x03" for an interrupt, or None when GDB hung up.  A bad
        checksum or an overlong packet is answered `-` and dropped."""
        while True:
            buf = self._buf
            start = buf.find(b"$")
            k = buf.find(b"\x03", 0, start if start >= 0 else len(buf))   # (before a packet: acks, Ctrl-C, noise)
            if k >= 0:
                self._buf = buf[k + 1:]
                return b"\x03"
            if start < 0:
                self._buf = b""
            else:
                self._skip_to_next = False
                buf = self._buf = buf[start:]
                end = buf.find(b"#", 1, PACKET_SIZE + 2)
                if end < 0 and len(buf) > PACKET_SIZE + 1:
                    self._nak(f"a packet of more than {PACKET_SIZE} bytes")
                    self._buf = buf[1:]              # (the rest is read past, up to the next '$')
                    self._skip_to_next = True
                    continue
                if end >= 0 and len(buf) >= end + 3:
                    payload, check = buf[1:end], buf[end + 1:end + 3]
                    self._buf = buf[end + 3:]
                    try:
                        good = int(check, 16) == sum(payload) & 0xFF
                    except ValueError:
                        good = False
                    if not good:
                        self._nak("a bad checksum")
                        continue
                    self.conn.sendall(b"+")
                    return payload
            data = self.conn.recv(4096)
            if not data:
                return None
            if self._skip_to_next:
                at = data.find(b"$")
                if at < 0:
                    continue
                data, self._skip_to_next = data[at:], False
            self._buf += data

    def _nak(self, why: str) -> None:
        self.conn.sendall(b"-")
        if self.log is not None:
            self.log(f"-- {why}: asked again")

    def send(self, payload: str) -> None:
        data = payload.encode("latin-1")
        self.conn.sendall(b"$" + data + b"#" + f"{sum(data) & 0xFF:02x}".encode())
        if self.log is not None:
            self.log(f"<- {payload[:80]}")

    def _interrupted(self) -> bool:
        """Between quanta while running: has GDB sent Ctrl-C -- or hung up?
        (A GDB gone while the target runs stops it: the stop reply then finds
        no one, and the stub waits for a GDB again, instead of running on for
        the continue's hour with nobody to tell.)"""
        self.conn.setblocking(False)
        try:
            data = self.conn.recv(4096)
            if not data:
                return True                   # (the other end closed)
        except BlockingIOError:
            data = b""
        except ConnectionError:
            return True
        finally:
            self.conn.setblocking(True)
        self._buf += data
        if b"\x03" in self._buf:
            self._buf = self._buf.replace(b"\x03", b"", 1)
            return True
        return False

    # --- the session ---------------------------------------------------------------
    def serve(self) -> None:
        """Answer GDB until it detaches or kills; a GDB that hangs up
        without either may attach again."""
        while True:
            self.accept()
            try:
                if self._session():
                    return
            except ConnectionError:
                pass
            finally:
                self.conn.close()

    def _session(self) -> bool:
        """One GDB's packets; True once it detached or killed."""
        while True:
            pkt = self._read_packet()
            if pkt is None:
                return False
            text = pkt.decode("latin-1")
            if self.log is not None:
                self.log(f"-> {text[:80]}")
            if text in ("k", "D") or text.startswith("D;"):
                self.send("OK")
                return True
            self.send(self.answer(text))

    def answer(self, p: str) -> str:
        """The reply to packet `p`; a malformed one gets its error code."""
        try:
            return self._answer(p)
        except _Bad as e:
            return str(e)
        except (ValueError, IndexError, KeyError):
            return E_MALFORMED

    def _answer(self, p: str) -> str:
        d = self.dbg
        if p == "?":
            return f"S{SIGTRAP:02x}"
        if p.startswith("qSupported"):
            return f"PacketSize={PACKET_SIZE:x};swbreak+;hwbreak+"
        if p == "qAttached":
            return "1"
        if p == "qC":
            return "QC1"
        if p == "qfThreadInfo":
            return "m1"
        if p == "qsThreadInfo":
            return "l"
        if p[:1] in ("H", "T"):
            return "OK"
        if p == "vCont?":
            return "vCont;c;s"
        if p == "g":
            return "".join(_le32(v) for v in self.registers())
        if p[:1] == "p":
            k = _hex(p[1:])
            return _le32(self.registers()[k]) if k < len(GDB_REGS) else "xxxxxxxx"
        if p[:1] in ("G", "P"):
            return self.write_registers(p)
        if p[:1] == "m":
            addr, n = _hexes(p[1:], ",", 2)
            return self.read_memory(addr, n).hex()
        if p[:1] == "M":
            head, sep, data = p[1:].partition(":")
            addr, n = _hexes(head, ",", 2)
            if not sep or len(data) != 2 * n:
                raise _Bad(E_MALFORMED)
            self.write_memory(addr, bytes.fromhex(data))
            return "OK"
        if p[:2] in ("Z0", "z0", "Z1", "z1"):
            _, addr, _ = _hexes(p[1:], ",", 3)
            (self.m.main.cpu.breakpoints.add if p[0] == "Z" else self.m.main.cpu.breakpoints.discard)(
                self._address(addr))
            return "OK"
        if p[:2] in ("Z2", "Z3", "Z4", "z2", "z3", "z4"):
            _, addr, n = _hexes(p[1:], ",", 3)
            addr = self._address(addr)
            if not 0 < n <= 0x10000:
                raise _Bad(E_TOO_LONG)
            access = {"2": "w", "3": "r", "4": "rw"}[p[1]]
            (d.watch if p[0] == "Z" else d.unwatch)(addr, n, access)
            return "OK"
        if p == "c" or p.startswith("vCont;c") or p.startswith("c"):
            return self.resume(step=False)
        if p == "s" or p.startswith("vCont;s") or p.startswith("s"):
            return self.resume(step=True)
        return ""

    @staticmethod
    def _address(addr: int) -> int:
        if addr > 0xFFFFF:
            raise _Bad(E_ADDRESS)
        return addr

    def read_memory(self, addr: int, n: int) -> bytes:
        """Linear addr..addr+n-1 as the 8086 sees it (a hole in the map reads
        as the bus floats: FFh)."""
        if n > PACKET_SIZE // 2:
            raise _Bad(E_TOO_LONG)
        if addr > 0xFFFFF or addr + n > 0x100000:
            raise _Bad(E_ADDRESS)
        out = bytearray(b"\xff" * n)
        for r in self.m.main.cpu.regions:
            lo, hi = max(addr, r.base), min(addr + n, r.base + r.size)
            if lo < hi:
                buf = self.m.main.cpu.buffers[r.name]
                out[lo - addr:hi - addr] = buf[lo - r.base:hi - r.base]
        return bytes(out)

    def write_memory(self, addr: int, data: bytes) -> None:
        if len(data) > PACKET_SIZE // 2:
            raise _Bad(E_TOO_LONG)
        cpu = self.m.main.cpu
        for r in cpu.regions:
            if r.base <= addr and addr + len(data) <= r.base + r.size:
                break
        else:
            raise _Bad(E_ADDRESS)
        if r.kind == "rom" and not self.eprom_writes:
            raise _Bad(E_EPROM)
        cpu.patch(addr, data)

    def registers(self) -> list:
        cpu = self.m.main.cpu
        r = {n: cpu.reg(n) & 0xFFFF for n in ("ax", "cx", "dx", "bx", "sp", "bp", "si", "di", "flags",
                                              "cs", "ss", "ds", "es")}
        lin = self.dbg.linear_ip()
        return [r["ax"], r["cx"], r["dx"], r["bx"], r["sp"], r["bp"], r["si"], r["di"], lin, r["flags"],
                r["cs"], r["ss"], r["ds"], r["es"], 0, 0]

    def write_registers(self, p: str) -> str:
        cpu = self.m.main.cpu
        names = ("ax", "cx", "dx", "bx", "sp", "bp", "si", "di", None, "flags", "cs", "ss", "ds", "es")
        if p.startswith("P"):
            k, sep, v = p[1:].partition("=")
            if not sep or len(v) != 8:
                raise _Bad(E_MALFORMED)
            pairs = [(_hex(k), int.from_bytes(bytes.fromhex(v), "little"))]
        else:
            if len(p) - 1 > 8 * len(GDB_REGS) or (len(p) - 1) % 8:
                raise _Bad(E_MALFORMED)
            raw = bytes.fromhex(p[1:])
            pairs = [(k, int.from_bytes(raw[4 * k:4 * k + 4], "little")) for k in range(min(len(raw) // 4, 14))]
        for k, v in pairs:
            if k == 8:                               # eip: a linear address, kept in this CS
                cpu.set_reg("ip", (v - (cpu.reg("cs") << 4)) & 0xFFFF)
            elif k < len(names) and names[k]:
                cpu.set_reg(names[k], v & 0xFFFF)
        return "OK"

    def resume(self, step: bool) -> str:
        d = self.dbg
        if step:
            d.step()
            return f"S{SIGTRAP:02x}"
        stop = d.cont(until_s=self.m.clock.now / MASTER_HZ + 3600, poll=self._poll)
        if stop is None or stop.kind == "interrupted":
            return f"S{2:02x}"                       # SIGINT
        if stop.kind == "watch" and d.watch_hits:
            h = d.watch_hits[-1]
            key = "watch" if h["write"] else "rwatch"
            return f"T{SIGTRAP:02x}{key}:{h['address']:x};"
        return f"T{SIGTRAP:02x}swbreak:;" if stop.kind == "breakpoint" else f"S{SIGTRAP:02x}"

    def _poll(self) -> None:
        if self.runner is not None:
            self.runner.poll()
        if self._interrupted():
            from scara86.emulator.debugger import Stop
            self.dbg._ask(Stop("interrupted", self.dbg.linear_ip()))


def _hex(text: str) -> int:
    """A hex number as the protocol writes it (digits only, at most 8)."""
    if not 0 < len(text) <= 8 or any(c not in "0123456789abcdefABCDEF" for c in text):
        raise _Bad(E_MALFORMED)
    return int(text, 16)


def _hexes(text: str, sep: str, count: int) -> list:
    parts = text.split(sep)
    if len(parts) != count:
        raise _Bad(E_MALFORMED)
    return [_hex(x) for x in parts]


def _le32(v: int) -> str:
    return (v & 0xFFFFFFFF).to_bytes(4, "little").hex()
