"""The `scara86` command's entry point: the stop signals first, then the
rest.  A stop (Ctrl-C, SIGTERM, SIGHUP) while the command line's modules
are still being imported is then the same one line and exit status as one
later (_early_signal, below; tools/session.py uses the same state), not a KeyboardInterrupt's
traceback -- or, where it lands inside an extension module's start-up, an
ImportError.  `python -m scara86.tools.cli` does the same at its top.
"""
from __future__ import annotations

import signal
import sys
import threading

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


def install() -> None:
    """The early stop handlers, in the main thread."""
    if threading.current_thread() is threading.main_thread():
        for sig in _SIGNALS:
            signal.signal(sig, _early_signal)


def main() -> int:
    install()
    from scara86.tools.cli import main as cli_main
    return cli_main()
