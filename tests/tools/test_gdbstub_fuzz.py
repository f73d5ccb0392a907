"""The GDB stub against packets no GDB would send (issue 27 item 6): 10,000
random and mutated packets, each answered (an error code, an empty reply
or a NAK), the stub alive after them, no write into the EPROM, and a real
`gdb -batch` that attaches afterwards works as usual."""
import random
import re
import shutil
import socket
import subprocess
import sys

from tests.conftest import MAIN_ROM, ROOT

PACKETS = 10_000
VALID = ["?", "g", "p8", "p0", "m400,10", "mfb312,4", "mffff0,5", "M400,2:9090", "Mfb312,2:9090",
         "Z0,fb312,1", "z0,fb312,1", "Z2,400,2", "z2,400,2", "Z4,500,4", "z4,500,4", "G" + "00" * 64,
         "P0=01000000", "qSupported:multiprocess+;xmlRegisters=i386", "qAttached", "qC", "qfThreadInfo",
         "qsThreadInfo", "Hg0", "Hc-1", "vCont?", "s", "vCont;s", "X400,1:\x90", "qXfer:features:read:x:0,fff"]
# (run control is GDB's own part below: a fuzzed continue would run for an hour)
FORBIDDEN = ("c", "vCont;c", "k", "D", "C", "vKill", "R", "r")


def frame(payload: bytes, good: bool = True) -> bytes:
    check = sum(payload) & 0xFF
    return b"$" + payload + b"#" + f"{check if good else check ^ 0x5A:02x}".encode()


def mutate(rng, p: str) -> str:
    ops = rng.randrange(7)
    chars = list(p)
    if ops == 0 and chars:
        chars[rng.randrange(len(chars))] = chr(rng.randrange(32, 127))
    elif ops == 1:
        chars.insert(rng.randrange(len(chars) + 1), rng.choice(",:;=zxg-ffffffff"))
    elif ops == 2 and chars:
        del chars[rng.randrange(len(chars)):]
    elif ops == 3:
        chars = list(re.sub(r"[0-9a-f]+", lambda m: rng.choice(["ffffffffff", "", "zz", "-1", m.group(0) * 3]), p))
    elif ops == 4:
        chars += [chr(rng.randrange(32, 127)) for _ in range(rng.randrange(1, 40))]
    elif ops == 5:
        chars = list(p[:1] + "".join(rng.choice("0123456789abcdefxyz,:=") for _ in range(rng.randrange(60))))
    else:
        chars = list(p.replace(",", "", 1))
    return "".join(chars)


def packets(rng):
    """(bytes to send, whether a reply packet is due)."""
    for k in range(PACKETS):
        r = rng.random()
        if r < 0.5:
            p = mutate(rng, rng.choice(VALID))
        elif r < 0.8:
            p = "".join(chr(rng.randrange(32, 127)) for _ in range(rng.randrange(1, 80)))
        elif r < 0.9:
            p = rng.choice(VALID)
        else:
            p = None
        if p is not None:
            p = p.replace("$", "").replace("#", "").replace("}", "")
            if not p or p.startswith(FORBIDDEN) or p[0] in "cCkD":
                p = "g"
        if p is None:
            if rng.random() < 0.5:
                yield frame(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64)))
                            .replace(b"#", b"").replace(b"$", b""), good=False), "nak"
            else:
                yield frame(b"m" + b"0" * 20_000), "nak"        # (past PacketSize, no end in sight)
        elif rng.random() < 0.1:
            yield frame(p.encode("latin-1"), good=False), "nak"
        else:
            yield frame(p.encode("latin-1")), "reply"


class Conn:
    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=60)
        self.buf = b""

    def byte(self) -> bytes:
        while not self.buf:
            data = self.s.recv(65536)
            assert data, "the stub hung up"
            self.buf += data
        b, self.buf = self.buf[:1], self.buf[1:]
        return b

    def reply(self) -> str:
        while True:
            while b"#" not in self.buf or len(self.buf) < self.buf.index(b"#") + 3:
                data = self.s.recv(65536)
                assert data, "the stub hung up"
                self.buf += data
            start, end = self.buf.index(b"$"), self.buf.index(b"#")
            payload, self.buf = self.buf[start + 1:end], self.buf[end + 3:]
            return payload.decode("latin-1")


def test_ten_thousand_bad_packets_then_gdb_as_usual(tmp_path):
    gdb = shutil.which("gdb-multiarch") or shutil.which("gdb")
    assert gdb, "gdb is installed by the test set-up (make toolchain)"
    script = tmp_path / "s.txt"
    script.write_text("LSET A = 400, 100, 50, 0\n")
    emu = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none", "--gdb", "0",
                            "--script", str(script), "--seconds", "2", "--no-arm"], cwd=ROOT,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)", emu.stderr.readline()).group(1))
        c = Conn(port)
        rng = random.Random(27)
        kinds = {"reply": 0, "nak": 0}
        errors = 0
        for data, due in packets(rng):
            c.s.sendall(data)
            ack = c.byte()
            if due == "nak":
                assert ack == b"-", data[:60]
            else:
                assert ack == b"+", data[:60]
                answer = c.reply()
                errors += answer.startswith("E")
            kinds[due] += 1
        assert sum(kinds.values()) == PACKETS and errors > 1000 and kinds["nak"] > 500
        c.s.sendall(frame(b"mffff0,5"))
        assert c.byte() == b"+"
        assert bytes.fromhex(c.reply()) == MAIN_ROM.read_bytes()[-0x10:-0xB]       # (bank 1 as it was: the reset JMP)
        c.s.sendall(frame(b"mffff0,ffffffff"))
        assert c.byte() == b"+" and c.reply() == "E03"
        c.s.close()                                         # (hung up without detaching)

        out = subprocess.run([gdb, "-batch", "-nx", "-ex", "set architecture i8086",
                              "-ex", f"target remote 127.0.0.1:{port}", "-ex", "info registers eip",
                              "-ex", "stepi", "-ex", "info registers eip", "-ex", "x/2xb 0xffff0",
                              "-ex", "detach"], capture_output=True, text=True, timeout=120)
        assert emu.wait(timeout=120) == 0, emu.stderr.read()
    finally:
        emu.kill()
    eips = re.findall(r"^eip\s+0x([0-9a-f]+)", out.stdout, re.M)
    assert len(eips) == 2 and eips[0] != eips[1], out.stdout + out.stderr
    assert re.search(r"0xffff0:\s+0xea", out.stdout), out.stdout      # (the reset vector's far jump)


def test_a_gdb_that_hangs_up_while_the_target_runs_stops_it_and_another_may_attach(tmp_path):
    emu = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none", "--gdb", "0",
                            "--script", "/dev/null", "--seconds", "1", "--no-arm"], cwd=ROOT,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)", emu.stderr.readline()).group(1))
        c = Conn(port)
        c.s.sendall(frame(b"c"))                        # run (for up to an emulated hour) ...
        assert c.byte() == b"+"
        c.s.close()                                     # ... and hang up without a word
        again = Conn(port)                              # the stub stopped it, and is listening again
        again.s.sendall(frame(b"?"))
        assert again.byte() == b"+" and again.reply().startswith("S")
        again.s.sendall(frame(b"D"))
        assert again.byte() == b"+" and again.reply() == "OK"
        assert emu.wait(timeout=120) == 0
    finally:
        emu.kill()
