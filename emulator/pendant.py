"""The teach pendant: the far end of the main board's second serial line.

It is a keypad and a 2 x 16 character display (docs/pendant.md): each key
event goes out as one byte at 9600 baud (`board.PENDANT_KEYS`), a held jog
key again every `PENDANT_REPEAT_S` and its code | PENDANT_RELEASE when let
go; the controller sends each display row as STX, the row digit, the
characters, ETX.  A test, a script (`@pendant KEY [hold S]`) or a person at
the interactive console presses its keys; all of them read `display`.
Holds run in emulated time, so the same script gives the same run.
"""
from __future__ import annotations

from . import board as B
from .clock import MASTER_HZ


class PendantError(ValueError):
    pass


KEYS = {k.label: k for k in B.PENDANT_KEYS}
REPEAT_TICKS = round(B.PENDANT_REPEAT_S * MASTER_HZ)


def key_label(label: str) -> str:
    """A key's name as board.PENDANT_KEYS has it (any case), or an error."""
    if label.upper() not in KEYS:
        raise PendantError(f"the pendant has no key {label!r} (keys: {', '.join(KEYS)})")
    return label.upper()


def key_code(label: str) -> int:
    """The byte a key sends."""
    return KEYS[key_label(label)].code


class Pendant:
    SNAPSHOT_EVENTS = ("_again", "_let_go")

    def __init__(self, clock, usart, send=None):
        """`send(bytes)`: how a key's byte reaches the line (the machine's
        inputs, so that it is recorded); the USART's receiver by default."""
        self.clock = clock
        self.usart = usart
        self._line = send or usart.receive
        self.rows = [" " * B.PENDANT_COLS] * B.PENDANT_ROWS
        self.frames = 0            # rows received
        self.bad_frames = 0        # frames that broke the protocol (counted, ignored)
        self.on_change = None      # callback(): the display changed
        self._frame = None         # bytes of a frame being received
        self._holds = {}           # label -> (release time, the next repeat's event)
        usart.on_tx = self._rx

    # --- what the controller shows --------------------------------------
    @property
    def display(self) -> str:
        return "\n".join(self.rows)

    def _rx(self, byte: int) -> None:
        if byte == B.PENDANT_STX:
            if self._frame is not None:
                self.bad_frames += 1
            self._frame = bytearray()
            return
        if self._frame is None:
            self.bad_frames += 1                   # a byte outside a frame
            return
        if byte != B.PENDANT_ETX:
            self._frame.append(byte)
            if len(self._frame) > 1 + B.PENDANT_COLS:
                self.bad_frames += 1
                self._frame = None
            return
        frame, self._frame = self._frame, None
        row = frame[0] - ord("1") if frame else -1
        if len(frame) != 1 + B.PENDANT_COLS or not 0 <= row < B.PENDANT_ROWS:
            self.bad_frames += 1
            return
        self.rows[row] = frame[1:].decode("latin-1")
        self.frames += 1
        if self.on_change:
            self.on_change()

    # --- the keys ---------------------------------------------------------
    def _send(self, code: int) -> None:
        self._line(bytes([code]))

    def press(self, label: str) -> None:
        """A key goes down: its code (a jog key is then held until `release`)."""
        self._send(key_code(key_label(label)))

    def release(self, label: str) -> None:
        label = key_label(label)
        code = key_code(label)
        hold = self._holds.pop(label, None)
        if hold:
            self.clock.cancel(hold[1])
        if label in B.PENDANT_JOG_KEYS:
            self._send(code | B.PENDANT_RELEASE)

    def tap(self, label: str) -> None:
        """Press and let go (a jog key then moves the arm a hair, if at all)."""
        label = key_label(label)
        self.press(label)
        if label in B.PENDANT_JOG_KEYS:
            self.release(label)

    def hold(self, label: str, seconds: float) -> None:
        """Hold a jog key for `seconds` of emulated time from now: pressed,
        sent again every PENDANT_REPEAT_S, let go at the end."""
        label = key_label(label)
        if label not in B.PENDANT_JOG_KEYS:
            raise PendantError(f"only the jog keys ({', '.join(B.PENDANT_JOG_KEYS)}) are held; "
                               f"{label!r} is pressed and let go")
        if label in self._holds:
            self.release(label)
        self.press(label)
        end = self.clock.now + round(seconds * MASTER_HZ)
        self._holds[label] = (end, None)
        self._repeat(label)

    def extend(self, label: str, seconds: float) -> None:
        """Keep a held jog key down until `seconds` from now (the interactive
        console: every auto-repeated key press of the terminal extends it)."""
        label = key_label(label)
        end = self.clock.now + round(seconds * MASTER_HZ)
        hold = self._holds.get(label)
        if hold is None:
            self.hold(label, seconds)
        elif end > hold[0]:
            self._holds[label] = (end, hold[1])

    def _repeat(self, label: str) -> None:
        end, _ = self._holds[label]
        nxt = self.clock.now + REPEAT_TICKS
        if nxt >= end:
            ev = self.clock.schedule(end, self._let_go, label)
        else:
            ev = self.clock.schedule(nxt, self._again, label)
        self._holds[label] = (end, ev)

    def _again(self, label: str) -> None:
        if label not in self._holds:
            return
        self._send(key_code(label))
        self._repeat(label)

    def _let_go(self, label: str) -> None:
        end, _ = self._holds[label]
        if self.clock.now < end:                   # extended meanwhile
            self._repeat(label)
            return
        self._holds.pop(label)
        self._send(key_code(label) | B.PENDANT_RELEASE)

    @property
    def held(self) -> list:
        return sorted(self._holds)
