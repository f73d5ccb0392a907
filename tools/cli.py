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
import signal
import sys
import threading

if __name__ == "__main__":              # (python -m: the stop signals before the imports below, tools/command.py)
    from scara86.tools.command import install
    install()

from scara86.tools.boot import cmd_boot  # noqa: E402
from scara86.tools.icode import cmd_icode  # noqa: E402
from scara86.tools.lint import cmd_lint  # noqa: E402
from scara86.tools.session import _early_signal, _early_stop, _SIGNALS, DEFAULT_NVRAM  # noqa: E402


def cmd_demo(args) -> int:
    from scara86.tools.demo import run_demo
    return run_demo(args)


def _warm(args) -> int:
    from scara86.tools.warm import cmd_warm
    return cmd_warm(args)


def _seconds(text: str, zero: bool = False) -> float:
    """--seconds: a number of emulated seconds above 0 (or 0 itself, where
    `zero`), at most the clock's range (emulator/script.py's MAX_SECONDS)."""
    from scara86.emulator.script import MAX_SECONDS
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds") from None
    if not (0 <= v if zero else 0 < v) or not v <= MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"'{text}': give a finite number of emulated seconds "
                                         f"{'from 0' if zero else 'above 0'}, at most {MAX_SECONDS:g}")
    return v


def _seconds_from_zero(text: str) -> float:
    return _seconds(text, zero=True)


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
    p.add_argument("--rom", help="main board EPROM image: bank 1 (raw 64 KB), both banks (raw 128 KB, bank 2 "
                   "first), or Intel HEX; default: the committed firmware/images/main.rom")
    p.add_argument("--rom2", metavar="BANK2", help="bank 2's EPROM (D0000h, the board's revision B) from a file "
                   "of its own (raw 64 KB or Intel HEX), beside a one-bank --rom")
    p.add_argument("--nvram", default=nvram_default,
                   help=(f"battery-backed RAM file (default ./{nvram_default}, in the directory it is run "
                         "from: two runs there share it, and the second is refused; " if nvram_default != "none" else
                         "battery-backed RAM file (default none: a blank store, not kept; ")
                   + "'none' = blank, not kept)")
    p.add_argument("--servo-rom", help="servo board EPROM image (raw 8 KB or Intel HEX); default: the "
                   "committed firmware/images/servo.rom; 'none' leaves the servo board out")
    p.add_argument("--no-checksum", action="store_true", help="boot an image whose checksum byte is wrong")
    p.add_argument("--no-arm", action="store_true", help="leave the MuJoCo arm off the servo board")
    p.add_argument("--fault", metavar="'KIND TARGET [VALUE ...] [at T] [for S]'", action="append", default=[],
                   help="break a part on purpose, at T emulated seconds (default power-on) for S (default: to "
                   "the end); repeatable.  Kinds: " + ", ".join(_fault_kinds()) + " (docs/faults.md)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the transcript")


def _fault_kinds() -> list:
    from scara86.emulator.inject import KINDS
    return list(KINDS)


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
    if argv and argv[0] in ("asm85", "dis85", "trace", "plot", "symbols", "sweep", "elog"):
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
                   "on|off [at T], @estop on|off [at T], @pendant KEY [hold S], @part [at T], @fault KIND TARGET "
                   "[VALUE ...] [at T] [for S], @wait S, "
                   "@expect TEXT, @# a comment (see README)")
    p.add_argument("--seconds", type=_seconds_from_zero, default=None,
                   help="emulated time to run to at most, counted from power-on (script default 60 s; "
                   "after --load-state, 60 s more); 0: start up (images, store, physics, compiled "
                   "code) and stop before the first instruction")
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
    p = sub.add_parser("sweep", help="a matrix of runs (scripts x images x gains ...) on every core, each "
                       "checked against its baseline; results.jsonl and JUnit XML (see scara86 sweep --help)",
                       add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p = sub.add_parser("elog", help="the controller's fault log, read from a CMOS file (see scara86 elog --help)",
                       add_help=False)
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
    p = sub.add_parser("warm", help="compile the native code into the user's cache ahead of the first run "
                       "(once a version; make's install step runs it)")
    p.set_defaults(fn=_warm)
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
