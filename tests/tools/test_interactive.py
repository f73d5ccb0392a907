"""The interactive console in a real pseudo-terminal: typing, Ctrl-T's keys
for the world (an external input, the E-stop chain), Ctrl-] to leave."""
import os
import pty
import select
import subprocess
import sys
import time

from tests.conftest import ROOT


def read_until(fd, text, seconds=30):
    out = b""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        r, _, _ = select.select([fd], [], [], 0.2)
        if r:
            try:
                out += os.read(fd, 4096)
            except OSError:
                break
            if text.encode() in out:
                return out.decode("latin-1")
    raise AssertionError(f"{text!r} not seen; the terminal showed:\n{out.decode('latin-1')[-800:]}")


def test_a_program_waiting_on_an_input_goes_on_when_the_operator_toggles_it():
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none", "--servo-rom", "none"],
                         stdin=slave, stdout=slave, stderr=slave, cwd=ROOT, close_fds=True)
    os.close(slave)
    try:
        read_until(master, "> ")
        for line in ("EDIT W", "10 IFSIG 2 THEN 20", "GOTO 10", "20 SIGNAL 1", "E", "RUN W"):
            os.write(master, line.encode() + b"\r")
            time.sleep(0.3)
        time.sleep(1.0)
        os.write(master, b"\x142")                      # Ctrl-T 2: input 2 on
        shown = read_until(master, "RUN W: done")
        assert "[inputs on: 2; E-stop chain closed]" in shown
        if "\n> " not in shown.split("RUN W: done")[1]:
            read_until(master, "\n> ")
        os.write(master, b"LD")                          # (a line begun at the prompt ...)
        read_until(master, "LD")                         # (echoed)
        os.write(master, b"\x14e")                      # Ctrl-T e: the chain opens
        read_until(master, "E-stop chain OPEN]\r\n> LD")   # (... drawn again under the status line)
        os.write(master, b"\x1d")                       # Ctrl-] leaves
        assert p.wait(timeout=20) == 0
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)


def test_the_operator_teaches_from_the_terminal_through_ctrl_p():
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "scara86.tools.cli", "boot", "--nvram", "none"],
                         stdin=slave, stdout=slave, stderr=slave, cwd=ROOT, close_fds=True)
    os.close(slave)
    try:
        read_until(master, "> ")
        os.write(master, b"ZERO-RETURN\r")
        read_until(master, "all axes homed", seconds=60)
        os.write(master, b"TEACH\r")
        read_until(master, "to the monitor")
        os.write(master, b"\x10")                       # Ctrl-P: the keys to the pendant
        read_until(master, "[keys to the pendant")
        os.write(master, b"s")                          # SPEED: MED
        read_until(master, "[pendant | JOINT J1     MED |")
        os.write(master, b"+")
        time.sleep(0.2)
        os.write(master, b"+")                          # (as the terminal's auto-repeat would)
        time.sleep(1.5)
        os.write(master, b"x")                          # EXIT
        shown = read_until(master, "TEACH: back to the monitor")
        os.write(master, b"\x10\x1d")                   # the keys back; Ctrl-] leaves
        assert p.wait(timeout=20) == 0
        angles = [float(line.split("| J1")[1].split("deg")[0]) for line in shown.splitlines() if "| J1 " in line]
        assert max(angles) > 3                          # jogged ~0.8 s at 10 deg/s, shown as it went
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)
