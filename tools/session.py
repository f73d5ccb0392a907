"""What every way of running the machine from the command line shares:
building it from the options, its report, the stop signals, the state
files, the film.  (The subcommands: tools/boot.py, interactive.py,
icode.py, lint.py; the parser: cli.py.)
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
import time

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.romimage import ROM2_BASE, ROM_SIZE, ROMError, load, load_bank2, load_servo
from scara86.emulator.symbols import SymbolMap
from scara86.resources import image


MAIN_ROM = image("main.rom")


SERVO_ROM = image("servo.rom")


DEFAULT_NVRAM = "scara86.nvram"


def _fail(msg: str) -> int:
    print(f"scara86: {msg}", file=sys.stderr)
    return 2


def _machine(args):
    from scara86.emulator.chips.nvram import NVRAMError
    from scara86.emulator.machine import Machine
    _say_compiling()
    rom_path = args.rom or MAIN_ROM
    rom = load(rom_path, verify_checksum=not args.no_checksum)
    if getattr(args, "rom2", None):
        if len(rom) != ROM_SIZE:
            raise ROMError(f"--rom2 {args.rom2}: {rom_path} holds both banks already")
        rom = load_bank2(args.rom2, verify_checksum=not args.no_checksum) + rom
    symbols = SymbolMap.beside(rom_path)
    bank2 = f"{ROM2_BASE >> 4:04X}:"
    if len(rom) == ROM_SIZE and any(e["addr"].startswith(bank2) for e in symbols.entries.values()):
        raise ROMError(f"{rom_path}: one EPROM bank (64 KB), but its map puts code in bank 2 (D000h, the "
                       "board's revision B): give the 128 KB image of both banks (make -C firmware builds it)")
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
    from scara86.emulator.inject import FaultError
    for text in getattr(args, "fault", None) or ():
        try:
            machine.inputs.fault(text, f"--fault '{text}'")
        except FaultError as e:
            machine.power_off()
            raise ROMError(str(e)) from None
    return machine


def _say_compiling() -> None:
    """At a terminal, a run that has to compile the native code first says
    so (the wait is tens of seconds, once a version: emulator/jitcache.py)."""
    from scara86.emulator import jitcache, native
    if native.enabled() and sys.stderr.isatty():
        text = jitcache.notice()
        if text:
            print(f"scara86: {text}", file=sys.stderr, flush=True)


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


# The stop signals' state (defined with the entry point, first of all: tools/command.py).
from scara86.tools.command import _critical, _early_signal, _early_stop, _signalled, _SIGNALS  # noqa: E402,F401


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
