"""The `scara86` command.

    scara86 boot [--rom FILE] [--nvram FILE] [--script FILE] [--seconds S] [--json]
                 [--trace FILE.jsonl [--trace-filter EXPR]] [--vcd FILE.vcd]
    scara86 demo [--json] [--trace ...] [--vcd ...]
    scara86 trace FILE.jsonl [FIELD=VALUES ...] [--summary]
    scara86 servo-timing [--script FILE] [--seconds S] [--baseline B.json [--update-baseline]] [--plot PNG]
    scara86 icode NAME [--nvram FILE]
    scara86 asm85 SOURCE -o OUT.bin [--hex ...] [--lst ...] [--map ...]
    scara86 dis85 IMAGE [--map MAP.json] [-o OUT.asm]
    scara86 lint IMAGE
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import threading
import time

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.romimage import ROMError, load, load_servo
from scara86.emulator.symbols import SymbolMap
from scara86.resources import EXAMPLES, image, shipped

MAIN_ROM = image("main.rom")
SERVO_ROM = image("servo.rom")
DEFAULT_NVRAM = "scara86.nvram"


def _fail(msg: str) -> int:
    print(f"scara86: {msg}", file=sys.stderr)
    return 2


def _machine(args):
    from scara86.emulator.chips.nvram import NVRAMError
    from scara86.emulator.machine import Machine
    rom_path = args.rom or MAIN_ROM
    rom = load(rom_path, verify_checksum=not args.no_checksum)
    symbols = SymbolMap.beside(rom_path)
    servo = None
    if args.servo_rom != "none":
        servo = load_servo(args.servo_rom or SERVO_ROM, verify_checksum=not args.no_checksum)
    nvram = None if args.nvram in ("", "none") else args.nvram
    arm = None
    if servo is not None and not getattr(args, "no_arm", False):
        from scara86.sim.arm import Arm, POWER_ON_POSE
        arm = Arm(initial=POWER_ON_POSE)
    try:
        machine = Machine(rom, nvram_path=nvram, symbols=symbols, servo_rom=servo, arm=arm,
                          nvram_read_only=getattr(args, "nvram_read_only", False))
    except NVRAMError as e:
        raise ROMError(str(e)) from None
    # (a save the disk would not take is said at once, on the console's
    # terminal, and the run goes on: the next prompt tries again)
    machine.main.nvram.on_error = lambda msg: print(f"\r\nscara86: {msg}\r", file=sys.stderr, flush=True)
    return machine


# The exit status of a run whose CMOS store could not be written at its end
# (the file keeps the last save that was; stderr and the JSON say why).
EXIT_STORE_NOT_SAVED = 3


def _store_lost(machine) -> str | None:
    """After power-off: why the store's last state is not in its file (said
    on stderr too), or None."""
    nv = machine.main.nvram
    if nv.failure is None:
        return None
    msg = (f"the CMOS store's last changes could not be saved in {nv.name} at power-off ({nv.failure}); "
           "the file keeps the last save there was")
    print(f"scara86: {msg}", file=sys.stderr)
    return msg


class InstrumentError(ValueError):
    pass


def _instruments(args, machine, sinks=()):
    """The probe for --trace / --vcd (and the other `sinks` given), or None
    when nothing is asked for."""
    sinks = list(sinks)
    trace = getattr(args, "trace", None)
    vcd = getattr(args, "vcd", None)
    if getattr(args, "trace_filter", None) and not trace:
        raise InstrumentError("--trace-filter needs --trace FILE")
    if not trace and not vcd and not sinks:
        return None
    from scara86.emulator.probe import Probe
    from scara86.tools.trace import FilterError, TraceFilter, TraceWriter
    try:
        flt = TraceFilter(args.trace_filter or ())
    except FilterError as e:
        raise InstrumentError(str(e)) from None
    try:
        if trace:
            sinks.append(TraceWriter(trace, flt))
        if vcd:
            from scara86.tools.vcd import VCDSink
            sinks.append(VCDSink(vcd, machine))
    except OSError as e:
        for s in sinks:
            s.close()
        raise InstrumentError(f"cannot write {e.filename}: {e.strerror}") from None
    return Probe(machine, sinks)


def _robot(machine) -> dict:
    state = machine.bridge.state()
    if "_homed" in machine.main.symbols:
        state["homed"] = machine.main.read_symbol("_homed", 2) != b"\0\0"
    cell = machine.cell
    state["infeed"] = {"part_sensor": "on" if cell.part else "off", "arrivals_s": cell.arrivals,
                       "blocks_mm": machine.bridge.arm.parts_mm(cell.delivered)}
    return state


class IOLog:
    """The external outputs (8255 port B) as they change, with emulated times."""

    def __init__(self, machine):
        self.machine = machine
        self.history = []
        self._last = None
        machine.main.ppi.wired.append(self._changed)

    def _changed(self, port, value):
        if port == "B" and value != self._last:
            self._last = value
            self.history.append({"t": round(self.machine.clock.now / MASTER_HZ, 6), "outputs": _bits(value)})


def _bits(value: int) -> list:
    """The numbers (1..8) of the bits that are set."""
    return [k + 1 for k in range(8) if value >> k & 1]


def _io(machine, log) -> dict:
    ppi = machine.main.ppi
    return {"inputs": _bits(ppi.pins["A"]), "outputs": _bits(ppi.output("B")),
            "history": log.history if log is not None else [],
            "estop": "closed" if machine.main.estop.closed else "open"}


def _store_tables(machine) -> dict:
    if "_store" not in machine.main.symbols:
        return {}
    from scara86.tools import icode
    store = icode.store_bytes(machine.main)
    return {"variables": icode.variables(store), "locations": icode.locations(store)}


def _report(machine, session, wall: float, done: bool, iolog=None) -> dict:
    cpu = machine.main.cpu
    return {
        "console": session.transcript,
        "emulated_s": round(machine.clock.now / MASTER_HZ, 6),
        "wall_s": round(wall, 3),
        "cycles": machine.cycles(),
        "busy_cycles": {"i8086": cpu.busy_cycles},
        "instructions": {c.name: c.instructions for c in machine.cpus},
        "idle": done,
        "faults": [str(f) for f in machine.faults],
        "io": _io(machine, iolog),
        "pendant": machine.pendant.rows,
        **_store_tables(machine),
        **({"robot": _robot(machine)} if machine.bridge is not None else {}),
    }


# SIGTERM, SIGHUP (the terminal closed) and SIGINT stop a run between two
# quanta, never inside one: the run loops look at this list.
_SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)
_signalled: list = []


_critical = [0]      # > 0: writing the store, a signal waits for it to finish


def _early_signal(signum, frame) -> None:
    """A stop asked for outside a run (starting up, writing the report):
    one line and the signal's exit status -- or, while the store is being
    written, once that is done."""
    if _critical[0]:
        _signalled.append(signum)
        return
    print(f"\r\nscara86: stopped by {signal.Signals(signum).name} outside the run "
          "(the CMOS store as last saved)\r", file=sys.stderr)
    _early_stop.append(signum)
    raise SystemExit(128 + signum)


_early_stop: list = []     # the signal _early_signal stopped on (see main)


def _power_off(machine, whole_only: bool = False) -> None:
    """Machine.power_off, with a stop signal held off until the store is
    written (then carried out)."""
    before = len(_signalled)
    _critical[0] += 1
    try:
        machine.power_off(whole_only=whole_only)
    finally:
        _critical[0] -= 1
    if len(_signalled) > before and not _critical[0] and signal.getsignal(_signalled[-1]) is _early_signal:
        _early_signal(_signalled.pop(), None)


@contextlib.contextmanager
def host_signals():
    def note(signum, frame):
        _signalled.append(signum)
    old = {sig: signal.signal(sig, note) for sig in _SIGNALS}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _stopped_by_signal(machine, session) -> int:
    """The host was told to stop: keep the store as it was at the last
    prompt (or now, at a prompt), say so, exit 128 + the signal."""
    signum = _signalled[0]
    session.checkpoint()
    _power_off(machine, whole_only=True)
    where = machine.main.nvram.name or "nowhere (--nvram none)"
    print(f"\r\nscara86: stopped by {signal.Signals(signum).name} at {machine.clock.now / MASTER_HZ:.3f} "
          f"emulated s; the CMOS store kept as at the last prompt, in {where}\r", file=sys.stderr)
    return 128 + signum


def _begin_sinks(probe) -> None:
    """A run resumed from a state file: the instruments that start from the
    machine as it stands (--vcd's waveforms) start now."""
    for sink in probe.sinks if probe is not None else ():
        if hasattr(sink, "begin"):
            sink.begin()


def _attach(args, machine):
    """A scripted run's instruments (--trace, --vcd), console session and
    output log on a machine."""
    from scara86.emulator.console import ConsoleSession
    sinks = []
    if getattr(args, "strict", False) and machine.servo is not None:
        from scara86.emulator.strict import TickWatch
        sinks.append(TickWatch(machine))         # (--strict: a servo tick's overrun is a fault)
    probe = _instruments(args, machine, sinks)
    return probe, ConsoleSession(machine), IOLog(machine)


class StateSaver:
    """--save-state FILE [--at T]: the machine saved between two quanta once
    emulated time reaches T (the run goes on), or at the run's end."""

    def __init__(self, args, machine, extra):
        self.path = getattr(args, "save_state", None)
        at = getattr(args, "at", None)
        self.at = None if at is None else round(at * MASTER_HZ)
        self.machine = machine
        self.extra = extra
        self.info = None

    def check(self) -> None:
        if self.path and self.info is None and self.at is not None and self.machine.clock.now >= self.at:
            self._save()

    def _save(self) -> None:
        from scara86.emulator import snapshot
        self.info = snapshot.save(self.path, self.machine, self.extra)
        print(f"\rscara86: state saved in {self.path} at {self.info['emulated_s']:.6f} emulated s: "
              f"{self.info['bytes']} bytes in {1000 * self.info['seconds']:.0f} ms\r", file=sys.stderr)

    def finish(self) -> bool:
        """The run is over: saved now if no --at was given; False if --at
        was never reached (said on stderr)."""
        if not self.path or self.info is not None:
            return True
        if self.at is None:
            self._save()
            return True
        print(f"scara86: --save-state: the run ended at {self.machine.clock.now / MASTER_HZ:.6f} emulated s, "
              f"before --at {self.at / MASTER_HZ:g}: no state saved", file=sys.stderr)
        return False


class StateFileError(ValueError):
    pass


def _state_options(args, head=None) -> None:
    """The snapshot options checked before anything runs (a bad one loses nothing)."""
    save, at, load_path = getattr(args, "save_state", None), getattr(args, "at", None), getattr(args, "load_state",
                                                                                                None)
    if at is not None and not save:
        raise StateFileError("--at T says when to --save-state FILE; give the file too")
    if load_path and (getattr(args, "record", None) or getattr(args, "replay", None)):
        raise StateFileError("--load-state cannot be combined with --record or --replay "
                             "(a recording starts at power-on)")
    if save and getattr(args, "replay", None):
        raise StateFileError("--save-state cannot be combined with --replay")
    record = getattr(args, "record", None)
    for option, path, probe in (("--save-state", save, f"{save}.tmp"), ("--record", record, record)):
        if not path:
            continue
        if os.path.isdir(path):
            raise StateFileError(f"{option} {path}: is a directory")
        existed = os.path.exists(probe)
        try:
            open(probe, "ab").close()
            if not existed:
                os.remove(probe)
        except OSError as e:
            raise StateFileError(f"{option} {path}: cannot write there ({e.strerror})") from None
    if head is not None:
        t0 = head["emulated_s"]
        if at is not None and at * MASTER_HZ <= head["tick"]:
            raise StateFileError(f"--at {at:g}: the loaded state is at {t0:.6f} emulated s already")
        if getattr(args, "seconds", None) is not None and args.seconds * MASTER_HZ <= head["tick"]:
            raise StateFileError(f"--seconds {args.seconds:g}: the loaded state is at {t0:.6f} emulated s "
                                 "already (--seconds counts from power-on)")


def _load_state(args, machine, extra):
    """--load-state: the machine and the host objects `extra` as saved."""
    from scara86.emulator import snapshot
    try:
        info = snapshot.load(args.load_state, machine, extra)
    except snapshot.SnapshotError as e:
        raise StateFileError(str(e)) from None
    print(f"scara86: state loaded from {args.load_state} at {info['emulated_s']:.6f} emulated s "
          f"in {1000 * info['seconds']:.0f} ms\r", file=sys.stderr)
    return {"path": args.load_state, "emulated_s": info["emulated_s"],
            "bytes": os.path.getsize(args.load_state), "seconds": round(info["seconds"], 4)}


def state_header(path: str) -> dict:
    from scara86.emulator import snapshot
    try:
        return snapshot.read_header(path)[0]
    except snapshot.SnapshotError as e:
        raise StateFileError(str(e)) from None


def run_script(args, lines, summary=None) -> int:
    """Type `lines` at the prompts; print the JSON report, or the transcript
    and then `summary(report)`'s text, if given.  `lines` None: go on with
    the script of the state loaded (--load-state)."""
    from scara86.emulator.script import ScriptError, parse
    name = getattr(args, "script", None) or "script"
    load_path = getattr(args, "load_state", None)
    try:
        head = state_header(load_path) if load_path else None
        _state_options(args, head)
        parse(lines or [], name)
    except (ScriptError, StateFileError) as e:
        return _fail(str(e))
    machine = _machine(args)
    try:
        probe, session, iolog = _attach(args, machine)
    except InstrumentError as e:
        return _fail(str(e))
    runner = session.script(lines or [], name)
    loaded = None
    if head is not None:
        extra = {"session": session, "iolog": iolog, **({"script": runner} if lines is None else {})}
        try:
            loaded = _load_state(args, machine, extra)
        except StateFileError as e:
            return _fail(str(e))
        _begin_sinks(probe)
    limit = args.seconds if args.seconds is not None else head["emulated_s"] + 60.0
    if getattr(args, "record", None):
        machine.inputs.record(args.record)
    strict = None
    if getattr(args, "strict", False):
        from scara86.emulator.strict import Strict
        strict = Strict(machine)
    saver = StateSaver(args, machine, {"session": session, "iolog": iolog, "script": runner})
    try:
        film = _film(args, machine, session)
    except ValueError as e:
        return _fail(str(e))
    each = saver.check if film is None else (lambda: (saver.check(), film.check()))
    t0 = time.perf_counter()
    try:
        with host_signals():
            done = session.run_script(None, int(limit * MASTER_HZ), runner.name, each=each, runner=runner,
                                      interrupted=lambda: _signalled or (strict is not None and strict.tripped))
            if _signalled:
                machine.inputs.end()
                return _stopped_by_signal(machine, session)
    finally:
        machine.inputs.end()
        if probe is not None:
            probe.close()
    wall = time.perf_counter() - t0
    saved_ok = saver.finish()
    name = runner.name
    _power_off(machine)
    rep = _report(machine, session, wall, done, iolog)
    lost = _store_lost(machine)
    if lost:
        rep["nvram_error"] = lost
    stopped = None
    if session.unmet is None and session.script_error is None and not done and not (strict and strict.tripped):
        stopped = (f"stopped after {rep['emulated_s']} emulated seconds (--seconds) before the script "
                   "finished and the machine idled")
        rep["stopped"] = stopped
    _film_done(film, rep)
    if loaded is not None:
        rep["state_loaded"] = loaded
    if saver.info is not None:
        rep["state_saved"] = {**saver.info, "seconds": round(saver.info["seconds"], 4)}
    if session.unmet is not None:
        rep["unmet"] = f"@expect {session.unmet.text} (line {session.unmet.line})"
    if session.script_error is not None:
        rep["script_error"] = session.script_error
    if getattr(args, "dump_icode", None):
        from scara86.tools import icode
        try:
            rep["icode"] = icode.dump(machine.main, args.dump_icode.upper())
        except KeyError:
            print(f"scara86: --dump-icode: no program {args.dump_icode.upper()} in the store "
                  "(saved with E?)", file=sys.stderr)
            return 2
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        sys.stdout.write(rep["console"])
        if not rep["console"].endswith("\n"):
            sys.stdout.write("\n")
        if summary is not None:
            sys.stdout.write(summary(rep))
        for f in rep["faults"]:
            print(f"scara86: {f}", file=sys.stderr)
    if stopped is not None:
        print(f"scara86: {stopped}", file=sys.stderr)
    if session.unmet is not None:
        print(f"scara86: {name}:{session.unmet.line}: @expect "
              f"{session.unmet.text!r}: not shown by the console within {rep['emulated_s']} emulated seconds",
              file=sys.stderr)
    if session.script_error is not None:
        print(f"scara86: {session.script_error}", file=sys.stderr)
    if strict is not None and strict.tripped:
        print(strict.report(), file=sys.stderr)
        return 1
    if lost:
        return EXIT_STORE_NOT_SAVED
    return 0 if done and saved_ok else 1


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
    limit = int(args.seconds * MASTER_HZ) if args.seconds else None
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


def run_replay(args) -> int:
    """Run a recording (--record) again: the same inputs at the same
    emulated times, from the CMOS store it began with (no NVRAM file is
    read or written); print what a scripted run prints."""
    from scara86.emulator.inputs import Replay, ReplayError
    try:
        rec = Replay(args.replay)
    except ReplayError as e:
        return _fail(str(e))
    args.nvram = "none"
    if rec.header["arm"] is False:
        args.no_arm = True
    machine = _machine(args)
    try:
        rec.check(machine)
    except ReplayError as e:
        return _fail(str(e))
    machine.main.nvram.data[:] = rec.nvram
    try:
        probe, session, iolog = _attach(args, machine)
    except InstrumentError as e:
        return _fail(str(e))
    t0 = time.perf_counter()
    try:
        rec.run(machine)
    finally:
        if probe is not None:
            probe.close()
    rep = _report(machine, session, time.perf_counter() - t0, True, iolog)
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        sys.stdout.write(rep["console"])
    return 0


def _under_control(args):
    """(machine, session, runner) for --debug and --gdb: the --script's
    lines typed at the prompts; or an error message."""
    from scara86.emulator.console import ConsoleSession
    from scara86.emulator.script import ScriptError, script_lines
    lines = []
    if args.script:
        try:
            lines = script_lines(open(shipped(args.script, EXAMPLES), encoding="latin-1").read())
        except OSError as e:
            return f"cannot read script {args.script}: {e.strerror}"
    machine = _machine(args)
    session = ConsoleSession(machine)
    try:
        return machine, session, session.script(lines, args.script or "script")
    except ScriptError as e:
        return str(e)


def run_debug(args) -> int:
    """--debug: the debugger's command line over a scripted console."""
    from scara86.tools.debug_cli import DebugCLI
    got = _under_control(args)
    if isinstance(got, str):
        return _fail(got)
    machine, session, runner = got
    try:
        servo_map = os.path.splitext(args.servo_rom or SERVO_ROM)[0] + ".map.json"
        return DebugCLI(machine, session, runner, limit_s=args.seconds or 600.0,
                        servo_map=servo_map if os.path.exists(servo_map) else None).run(sys.stdin)
    finally:
        _power_off(machine)


def run_gdb(args) -> int:
    """--gdb PORT: GDB drives the 8086; after it detaches the run goes on to --seconds."""
    from scara86.tools.gdbstub import GDBStub
    got = _under_control(args)
    if isinstance(got, str):
        return _fail(got)
    machine, session, runner = got
    try:
        stub = GDBStub(machine, session, runner, args.gdb, args.gdb_host,
                       eprom_writes=getattr(args, "gdb_write_eprom", False))
    except OSError as e:
        return _fail(f"--gdb {args.gdb}: cannot listen on {args.gdb_host}: {e.strerror}")
    print(f"scara86: waiting for GDB on {args.gdb_host}:{stub.port} (the 8086 stopped at power-on)",
          file=sys.stderr, flush=True)
    try:
        stub.serve()
        machine.main.cpu.breakpoints.clear()
        if args.seconds:
            stub.dbg.cont(until_s=args.seconds, poll=runner.poll)
        sys.stdout.write(session.transcript)
    finally:
        _power_off(machine)
    return 0


def cmd_boot(args) -> int:
    from scara86.emulator.script import script_lines
    if getattr(args, "gdb", None) is not None:
        try:
            return run_gdb(args)
        except ROMError as e:
            return _fail(str(e))
    if getattr(args, "debug", False):
        try:
            return run_debug(args)
        except ROMError as e:
            return _fail(str(e))
    try:
        if getattr(args, "replay", None):
            try:
                _state_options(args)
            except StateFileError as e:
                return _fail(str(e))
            return run_replay(args)
        if args.load_state and not args.script:
            # Go on with the script the state was saved in, if it has one.
            try:
                saved_script = "script" in state_header(args.load_state).get("roots", ())
            except StateFileError as e:
                return _fail(str(e))
            if saved_script:
                return run_script(args, None)
        if args.script:
            try:
                lines = script_lines(open(shipped(args.script, EXAMPLES), encoding="latin-1").read())
            except OSError as e:
                return _fail(f"cannot read script {args.script}: {e.strerror}")
            return run_script(args, lines)
        if not sys.stdin.isatty():
            return run_script(args, script_lines(sys.stdin.read()))
        return run_interactive(args)
    except ROMError as e:
        return _fail(str(e))


def cmd_demo(args) -> int:
    from scara86.tools.demo import run_demo
    return run_demo(args)


def cmd_icode(args) -> int:
    """Boot the main board with the CMOS file until the monitor waits, then
    decode the program from emulated memory."""
    from scara86.emulator.console import ConsoleSession
    from scara86.tools import icode
    if not os.path.exists(args.nvram):
        return _fail(f"no CMOS RAM file {args.nvram} (give --nvram)")
    args.nvram_read_only = True
    try:
        machine = _machine(args)
    except ROMError as e:
        return _fail(str(e))
    # (read only: nothing is written back, and no lock, so it may read a
    # store another emulator has open)
    ConsoleSession(machine).run_script([], 10 * MASTER_HZ)
    try:
        sys.stdout.write(icode.table_text(machine.main, args.name.upper()))
    except KeyError:
        return _fail(f"no program {args.name.upper()} in {args.nvram}")
    return 0


def cmd_lint(args) -> int:
    from scara86.tools.lint import lint_image
    try:
        img = load(args.image, verify_checksum=not args.no_checksum)
    except ROMError as e:
        return _fail(str(e))
    findings, count = lint_image(img, SymbolMap.beside(args.image))
    errors = [f for f in findings if f.severity == "error"]
    for f in findings:
        print(f)
    print(f"{args.image}: {count} instructions reachable, {len(errors)} error(s), "
          f"{len(findings) - len(errors)} warning(s)")
    return 1 if errors else 0


def _seconds(text: str) -> float:
    """--seconds: a number of emulated seconds above 0, at most the clock's
    range (emulator/script.py's MAX_SECONDS)."""
    from scara86.emulator.script import MAX_SECONDS
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds") from None
    if not 0 < v <= MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"'{text}': give a finite number of emulated seconds above 0, "
                                         f"at most {MAX_SECONDS:g}")
    return v


def _port(text: str) -> int:
    """--gdb: a TCP port, 0 (any free one) to 65535."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a port number") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"'{text}': a port is 0 (any free one) to 65535")
    return v


def _machine_args(p, nvram_default=DEFAULT_NVRAM):
    p.add_argument("--rom", help="main board EPROM image (raw 64 KB or Intel HEX); "
                   "default: the committed firmware/images/main.rom")
    p.add_argument("--nvram", default=nvram_default,
                   help=(f"battery-backed RAM file (default ./{nvram_default}, in the directory it is run "
                         "from: two runs there share it, and the second is refused; " if nvram_default != "none" else
                         "battery-backed RAM file (default none: a blank store, not kept; ")
                   + "'none' = blank, not kept)")
    p.add_argument("--servo-rom", help="servo board EPROM image (raw 8 KB or Intel HEX); default: the "
                   "committed firmware/images/servo.rom; 'none' leaves the servo board out")
    p.add_argument("--no-checksum", action="store_true", help="boot an image whose checksum byte is wrong")
    p.add_argument("--no-arm", action="store_true", help="leave the MuJoCo arm off the servo board")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the transcript")


def _instrument_args(p):
    p.add_argument("--trace", metavar="FILE.jsonl",
                   help="write every I/O access and interrupt event of both CPUs, one JSON object a line, "
                   "in emulated time order (read it with `scara86 trace`); a name ending in .gz is written "
                   "compressed (about a tenth of the size)")
    p.add_argument("--trace-filter", metavar="EXPR", action="append",
                   help="keep only the records EXPR selects (repeatable; all must hold); see below")
    p.add_argument("--vcd", metavar="FILE.vcd",
                   help="write waveforms (DACs, positions, setpoints, interrupt lines, handler spans, serial "
                   "bytes, 8255 ports, gripper, brake) for GTKWave; time in emulated ns")
    p.add_argument("--video", metavar="FILE.mp4",
                   help="film the arm: MuJoCo's scene rendered offscreen at 25 frames per emulated second, "
                   "with emulated time, the program line, joints and gripper overlaid (H.264, imageio's ffmpeg)")
    p.add_argument("--frames", metavar="DIR", help="the film's frames as PNG files into DIR")
    p.add_argument("--view", action="store_true", help="MuJoCo's interactive viewer beside the console "
                   "(needs a display)")


def _film(args, machine, session):
    """The Film for --video / --frames (or the View for --view), or None."""
    video, frames = getattr(args, "video", None), getattr(args, "frames", None)
    if getattr(args, "view", False):
        from scara86.tools.film import View
        return View(machine)
    if not video and not frames:
        return None
    from scara86.tools.film import Film
    return Film(machine, video, frames, waiting=session.waiting_for_input)


def _film_done(film, rep=None) -> None:
    if film is None or not hasattr(film, "count"):
        if film is not None:
            film.close()                     # (the viewer)
        return
    t0 = time.perf_counter()
    film.close()
    info = {"frames": film.count, "seconds_filmed": round(film.count / film.fps, 2),
            "render_s": round(film.render_s + time.perf_counter() - t0, 2)}
    if rep is not None:
        rep["film"] = info
    print(f"scara86: film: {info['frames']} frames ({info['seconds_filmed']} s at {film.fps} per s), "
          f"rendered and encoded in {info['render_s']} s", file=sys.stderr)


def _servo_timing(args) -> int:
    from scara86.tools import servotiming
    return servotiming.main(args)


def main(argv=None) -> int:
    try:
        return _main(argv)
    except BaseException:
        # The SystemExit of a stop while starting up, raised wherever the
        # signal found the program: inside an extension module's import it
        # comes out as an ImportError ("initialization failed").  It has
        # said its line; the exit status is the signal's.
        if _early_stop:
            return 128 + _early_stop[0]
        raise


def _main(argv) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if threading.current_thread() is threading.main_thread():
        for sig in _SIGNALS:                 # (first of all: a stop while starting up is one line too)
            signal.signal(sig, _early_signal)
    # The tools with their own command lines get theirs whole (so that
    # `scara86 asm85 --help` and `scara86 asm85 -o x.bin t.asm` reach them).
    if argv and argv[0] in ("asm85", "dis85", "trace", "plot", "symbols"):
        from importlib import import_module
        return import_module(f"scara86.tools.{'elfsyms' if argv[0] == 'symbols' else argv[0]}").main(argv[1:])
    ap = argparse.ArgumentParser(prog="scara86", description="SCARA robot controller emulator")
    sub = ap.add_subparsers(dest="cmd", required=True)
    from scara86.tools.trace import FILTER_HELP
    p = sub.add_parser("boot", help="boot the controller; the terminal is its console",
                       epilog="trace " + FILTER_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    _machine_args(p)
    _instrument_args(p)
    p.add_argument("--script", help="type each line of FILE when the firmware waits for input (a blank "
                   "line: a bare RETURN); lines starting with @ are directives in emulated time: @input N "
                   "on|off [at T], @estop on|off [at T], @pendant KEY [hold S], @part [at T], @wait S, "
                   "@expect TEXT, @# a comment (see README)")
    p.add_argument("--seconds", type=_seconds, default=None,
                   help="emulated time to run to at most, counted from power-on (script default 60 s; "
                   "after --load-state, 60 s more)")
    p.add_argument("--record", metavar="FILE", help="keep every input (console, pendant, external inputs, "
                   "E-stop, deliveries) with its emulated time, for --replay")
    p.add_argument("--replay", metavar="FILE", help="run a --record recording again: the same run, "
                   "cycle for cycle (the ROMs must be the ones it was made with)")
    p.add_argument("--save-state", metavar="FILE", help="save the whole machine (both CPUs, every chip, "
                   "RAM, CMOS, the arm's physics, the script's place) into FILE at --at T, or at the run's end; "
                   "the run goes on")
    p.add_argument("--at", metavar="T", type=_seconds, help="when to --save-state: the first quantum "
                   "boundary at or after T emulated seconds")
    p.add_argument("--load-state", metavar="FILE", help="resume a --save-state FILE (same ROMs): the run "
                   "goes on as it would have, with its script unless --script gives a new one; --seconds "
                   "still counts from power-on")
    p.add_argument("--strict", action="store_true", help="stop at the first emulator fault (unmapped "
                   "access, unknown port, EPROM write, an instruction the 8086 does not have, a servo tick "
                   "over its period) and show the 8086's last 32 instructions")
    p.add_argument("--debug", action="store_true", help="stop at power-on under the debugger: its commands "
                   "from the terminal or a pipe (b mlib_ik, w WHERE, c, s, n, f, r, x, dis, bt, last; 'help'); "
                   "the console's input is the --script")
    p.add_argument("--gdb", metavar="PORT", type=_port, help="serve GDB's remote protocol for the 8086 on PORT "
                   "(gdb: set architecture i8086; target remote 127.0.0.1:PORT); stopped at power-on; "
                   "addresses are linear (docs/debugger.md)")
    p.add_argument("--gdb-host", default="127.0.0.1", help="the address --gdb listens on (default loopback only)")
    p.add_argument("--gdb-write-eprom", action="store_true", help="let GDB's memory writes patch the EPROM "
                   "image in memory (refused with E04 otherwise; the file is never changed)")
    p.add_argument("--dump-icode", metavar="NAME",
                   help="after the script, read program NAME's records from emulated memory (with --json)")
    p.set_defaults(fn=cmd_boot)
    p = sub.add_parser("icode", help="a stored program's intermediate code, decoded")
    p.add_argument("name", help="the program's name, as FDIR lists it (read from the --nvram store)")
    p.add_argument("--rom", help=argparse.SUPPRESS)
    p.add_argument("--servo-rom", default="none", help=argparse.SUPPRESS)
    p.add_argument("--nvram", default=DEFAULT_NVRAM, help=f"the CMOS RAM file (default ./{DEFAULT_NVRAM})")
    p.add_argument("--no-checksum", action="store_true")
    p.set_defaults(fn=cmd_icode)
    p = sub.add_parser("demo", help="the demonstration: home, then palletize 9 blocks (examples/palletize.txt)",
                       epilog="trace " + FILTER_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    _machine_args(p, nvram_default="none")   # a fresh store: the demo types its program into it
    _instrument_args(p)
    p.add_argument("--seconds", type=_seconds, default=240.0, help="emulated seconds at most (default 240)")
    p.set_defaults(fn=cmd_demo)
    p = sub.add_parser("asm85", help="the 8085 assembler (see scara86 asm85 --help)", add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p.set_defaults(fn=lambda a: __import__("scara86.tools.asm85", fromlist=["main"]).main(a.rest))
    p = sub.add_parser("dis85", help="the 8085 disassembler, asm85's inverse (see scara86 dis85 --help)",
                       add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p = sub.add_parser("plot", help="each joint's setpoint, position, following error and DAC volts "
                       "over time, from a --vcd or --trace file (see scara86 plot --help)", add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p = sub.add_parser("symbols", help="write GDB's symbol file (an ELF: the map's symbols, bcc's frames) for "
                       "a main EPROM image (see scara86 symbols --help)", add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p = sub.add_parser("trace", help="print an I/O trace as readable lines, or --summary", add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p.set_defaults(fn=lambda a: __import__("scara86.tools.trace", fromlist=["main"]).main(a.rest))
    from scara86.tools.servotiming import __doc__ as st_doc
    p = sub.add_parser("servo-timing", help="both boards' interrupt timing figures, checked against a baseline",
                       description=st_doc.split("\n\n", 2)[2], formatter_class=argparse.RawDescriptionHelpFormatter)
    _machine_args(p, nvram_default="none")
    p.add_argument("--script", help="type each line of FILE at the prompts (default: boot and stay idle)")
    p.add_argument("--seconds", type=_seconds, default=2.0, help="emulated seconds to measure (default 2)")
    p.add_argument("--baseline", metavar="B.json",
                   help="check the figures against this baseline (exit 1 if any regressed); "
                   "idle or motion: the shipped ones")
    p.add_argument("--update-baseline", action="store_true", help="write the figures as the new baseline B.json")
    p.add_argument("--plot", metavar="OUT.png", help="draw the histograms and the per-tick timeline (matplotlib)")
    p.set_defaults(fn=_servo_timing)
    p = sub.add_parser("lint", help="report instructions an 8086 does not have")
    p.add_argument("image", help="a main-board EPROM image (raw 64 KB or Intel HEX), its .map.json beside it "
                   "for the functions' names")
    p.add_argument("--no-checksum", action="store_true")
    p.set_defaults(fn=cmd_lint)
    args = ap.parse_args(argv)
    if getattr(args, "seconds", 0) is None and args.cmd == "boot" and not args.load_state and (
            args.script or not sys.stdin.isatty()):
        args.seconds = 60.0
    if getattr(args, "video", None) or getattr(args, "frames", None):
        from scara86.tools.film import prepare_gl
        prepare_gl()                  # (before MuJoCo is imported)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
