"""`scara86 boot` at a terminal: the console in raw mode, paced to real
time, with Ctrl-T for the world (inputs, E-stop, status) and Ctrl-P for
the teach pendant's keys.
"""
from __future__ import annotations

import os
import sys
import time

from scara86.emulator.clock import MASTER_HZ
from scara86.tools.session import (
    _begin_sinks, _bits, _fail, _film, _film_done, _instruments, _load_state, _machine, _power_off, _signalled,
    _state_options, _stopped_by_signal, _store_lost, EXIT_STORE_NOT_SAVED, host_signals, InstrumentError,
    state_header, StateFileError, StateSaver)


WORLD_KEY = 0x14           # Ctrl-T: the next key acts on the world, not the console


PENDANT_KEY = 0x10         # Ctrl-P: keys go to the teach pendant until the next Ctrl-P


# The terminal's keys for the pendant's (docs/pendant.md); a jog key holds
# its key down for JOG_HOLD_S, and the terminal's auto-repeat keeps it down.
PENDANT_KEYMAP = {"1": "1", "2": "2", "3": "3", "4": "4", "+": "+", "=": "+", "-": "-",
                  "s": "SPEED", "m": "MODE", "r": "RECORD", "d": "DELETE", "x": "EXIT"}


JOG_HOLD_S = 0.6


def pendant_key(machine, key: int) -> bool:
    """A key typed while Ctrl-P has the terminal on the pendant: pressed on
    it (True), or False for a key that means nothing there."""
    label = PENDANT_KEYMAP.get(chr(key).lower())
    if label is None:
        return False
    if label in ("+", "-"):
        machine.pendant.extend(label, JOG_HOLD_S)
    else:
        machine.pendant.tap(label)
    return True


def pendant_status(machine) -> str:
    return f"[pendant | {' | '.join(machine.pendant.rows)} ]"


def world_key(machine, key: int) -> str | None:
    """Ctrl-T then a key at the interactive console: 1-8 toggles that
    external input, e toggles the E-stop chain.  The status line to show,
    or None for a key that means nothing."""
    main = machine.main
    if ord("1") <= key <= ord("8"):
        n = key - ord("0")
        machine.inputs.input(n, not main.ppi.pins["A"] >> (n - 1) & 1)
    elif key in (ord("e"), ord("E")):
        machine.inputs.estop(not main.estop.closed)
    else:
        return None
    on = _bits(main.ppi.pins["A"])
    return (f"[inputs on: {' '.join(map(str, on)) or 'none'}; E-stop chain "
            f"{'closed' if main.estop.closed else 'OPEN'}]")


def run_interactive(args) -> int:
    """The terminal is the operator console; emulation is paced to real time.
    Ctrl-] leaves; Ctrl-T then 1-8 toggles an external input, Ctrl-T e the
    E-stop chain (world_key); Ctrl-P turns the keys over to the teach
    pendant (pendant_key) until the next Ctrl-P, its display shown in a
    status line as it changes.  The CMOS store is written whenever the
    firmware is back at its prompt with it changed, and on every way out
    (Ctrl-], SIGTERM, SIGHUP, SIGINT), with the terminal restored."""
    import termios
    import tty
    from scara86.emulator.console import ConsoleSession
    try:
        head = state_header(args.load_state) if getattr(args, "load_state", None) else None
        _state_options(args, head)
    except StateFileError as e:
        return _fail(str(e))
    machine = _machine(args)
    try:
        probe = _instruments(args, machine)
    except InstrumentError as e:
        return _fail(str(e))
    out = sys.stdout.buffer

    def echo(b):
        out.write(bytes([b]))
        out.flush()
    session = ConsoleSession(machine, echo=echo)
    if head is not None:
        try:
            _load_state(args, machine, {"session": session})
        except StateFileError as e:
            return _fail(str(e))
        _begin_sinks(probe)
        out.write(bytes(session.out[session.out.rfind(b"\n") + 1:]))   # the prompt it stood at
        out.flush()
    saver = StateSaver(args, machine, {"session": session})
    try:
        film = _film(args, machine, session)
    except ValueError as e:
        return _fail(str(e))
    each = saver.check if film is None else (lambda: (saver.check(), film.check()))
    fd = sys.stdin.fileno()
    old = termios.tcgetattr(fd)
    print("scara86: console on this terminal, paced to real time; Ctrl-] leaves; "
          "Ctrl-T 1..8 toggles an external input, Ctrl-T e the E-stop chain; "
          "Ctrl-P: the keys to the teach pendant (1-4 + - s m r d x) and back.\r", file=sys.stderr)
    limit = int(args.seconds * MASTER_HZ) if args.seconds is not None else None
    code = 0
    if getattr(args, "record", None):
        machine.inputs.record(args.record, step=CONSOLE_STEP)
    try:
        tty.setraw(fd, termios.TCSANOW)        # (not TCSAFLUSH: keys typed ahead of it are kept)
        with host_signals():
            _console_loop(machine, session, fd, limit, each)
    finally:
        machine.inputs.end()
        termios.tcsetattr(fd, termios.TCSADRAIN, old)
        _film_done(film)
        if probe is not None:
            probe.close()
        if _signalled:
            code = _stopped_by_signal(machine, session)
        else:
            if not saver.finish():
                code = 1
            session.checkpoint()
            _power_off(machine, whole_only=True)
            if _store_lost(machine):
                code = EXIT_STORE_NOT_SAVED
    print("", file=sys.stderr)
    for f in machine.faults:
        print(f"scara86: {f}", file=sys.stderr)
    return code


CONSOLE_STEP = MASTER_HZ // 100     # the interactive loop's stride: 10 ms of emulated time


def _status(session, text: str) -> None:
    """A status line of the host's between the console's lines, and the
    console's line as it stood (its prompt, what was typed) drawn again."""
    print(f"\r\n{text}\r", file=sys.stderr)
    tail = bytes(session.out[session.out.rfind(b"\n") + 1:])
    if tail:
        sys.stdout.buffer.write(tail)
        sys.stdout.buffer.flush()


def _console_loop(machine, session, fd, limit, each=None) -> None:
    """run_interactive's loop: the terminal's keys in, 10 ms of emulation,
    paced; until Ctrl-], a signal, the CPU stopping or `limit`; `each()`
    after every step (--save-state's moment)."""
    import select
    prefix = on_pendant = False
    shown = {"changed": False, "at": 0.0}

    def changed():
        shown["changed"] = True
    machine.pendant.on_change = changed
    step = CONSOLE_STEP
    t0 = time.perf_counter()
    e0 = machine.clock.now
    n = 0
    while (limit is None or machine.clock.now < limit) and not _signalled:
        r, _, _ = select.select([fd], [], [], 0)
        if r:
            data = os.read(fd, 64)
            if b"\x1d" in data:
                break
            typed = bytearray()
            for b in data:
                if b == PENDANT_KEY:
                    on_pendant = not on_pendant
                    keys = ("pendant: 1-4 axis, + - jog, s speed, m mode, r record, d delete, x exit; Ctrl-P back"
                            if on_pendant else "console")
                    _status(session, f"[keys to the {keys}]")
                elif on_pendant:
                    pendant_key(machine, b)
                elif prefix:
                    prefix = False
                    status = world_key(machine, b)
                    if status:
                        _status(session, status)
                elif b == WORLD_KEY:
                    prefix = True
                else:
                    typed.append(b)
            if typed:
                session.type(bytes(typed).replace(b"\n", b"\r"))
        machine.run(machine.clock.now + step)
        if each is not None:
            each()
        if machine.main.cpu.stopped:
            break
        n += 1
        if n % 10 == 0:
            session.checkpoint()              # (a tenth of a second: a completed save is on disk)
        now = time.perf_counter()
        mid_line = session.out[-1:] not in (b"", b"\n") and now - shown["at"] < 1.0
        if shown["changed"] and now - shown["at"] >= 0.25 and not mid_line:
            # (the display changes ten times a second; a console line is not cut in two)
            shown["changed"] = False
            shown["at"] = now
            _status(session, pendant_status(machine))
        ahead = (machine.clock.now - e0) / MASTER_HZ - (time.perf_counter() - t0)
        if ahead > 0:
            time.sleep(ahead)
