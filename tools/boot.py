"""`scara86 boot`: the controller booted with a script (or stdin), a
recording replayed, under the debugger or GDB; at a terminal, the
interactive console (tools/interactive.py).
"""
from __future__ import annotations

import json
import os
import sys
import time

from scara86.emulator.clock import MASTER_HZ
from scara86.emulator.romimage import ROMError
from scara86.resources import EXAMPLES, shipped
from scara86.tools.interactive import run_interactive
from scara86.tools.session import (
    _attach, _begin_sinks, _fail, _film, _film_done, _load_state, _machine, _power_off, _report, _signalled,
    _state_options, _stopped_by_signal, _store_lost, EXIT_STORE_NOT_SAVED, host_signals, InstrumentError, SERVO_ROM,
    state_header, StateFileError, StateSaver)


def _handlers(probe) -> dict:
    """The probe's open interrupt handlers, a root of the state file (so a
    trace resumed inside one records its return)."""
    if probe is None:
        return {}
    from scara86.emulator.probe import OpenHandlers
    return {"handlers": OpenHandlers(probe)}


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
        extra = {"session": session, "iolog": iolog, **({"script": runner} if lines is None else {}),
                 **_handlers(probe)}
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
    saver = StateSaver(args, machine, {"session": session, "iolog": iolog, "script": runner, **_handlers(probe)})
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
    if args.seconds == 0:                     # start-up only: asked for, not a script cut short
        done = True
        rep["stopped"] = "started up and stopped before the first instruction (--seconds 0)"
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
    _tell(args, rep, session, name, summary, stopped)
    if strict is not None and strict.tripped:
        print(strict.report(), file=sys.stderr)
        return 1
    if lost:
        return EXIT_STORE_NOT_SAVED
    return 0 if done and saved_ok else 1


def _tell(args, rep: dict, session, name: str, summary, stopped: str | None) -> None:
    """A scripted run's outcome: the JSON report, or the transcript (and the
    summary's text); what went wrong, on stderr."""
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


def run_replay(args) -> int:
    """Run a recording (--record) again: the same inputs at the same
    emulated times, from the CMOS store it began with (no NVRAM file is
    read or written); print what a scripted run prints."""
    from scara86.emulator.inputs import Replay, ReplayError
    try:
        rec = Replay(args.replay)
    except ReplayError as e:
        return _fail(str(e))
    if getattr(args, "fault", None):
        return _fail("--fault with --replay: a recording holds the faults of its run")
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
        return DebugCLI(machine, session, runner, limit_s=600.0 if args.seconds is None else args.seconds,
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
