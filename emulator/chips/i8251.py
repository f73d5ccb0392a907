"""Intel 8251A USART, asynchronous mode.

From the Intel 8251A data sheet (order no. 205222): after reset the first
control write is the mode instruction, later ones are commands (bit 6,
internal reset, returns to expecting a mode word).  Status bits:
0 TxRDY, 1 RxRDY, 2 TxEMPTY, 3 PE, 4 OE, 5 FE, 6 SYNDET, 7 DSR.

Character timing is real: a character occupies start + data + parity +
stop bits at the baud rate set by the 8253 counter that feeds TxC/RxC
(divided by the mode's x1/x16/x64 factor).  The far end of the line is a
`SerialPeer`: the host's terminal, a script, or a test.
"""
from __future__ import annotations

from ..wiring import Lines

TXRDY, RXRDY, TXEMPTY, PE, OE, FE, SYNDET, DSR = (1 << i for i in range(8))
CMD_RTS = 0x20            # command bit 5: the RTS pin (the far end's CTS)


class I8251(Lines):
    PART = "8251A"
    SNAPSHOT_EVENTS = ("_tx_done", "_rx_done")
    OUTPUTS = {"rxrdy": "on_rxrdy"}
    # The status register (offset 1): reading it changes nothing, and it
    # changes only at this chip's own events or by writes and data reads.
    QUIET_READS = frozenset({1})

    def __init__(self, clock, baud_source, name: str = "usart"):
        """`baud_source()` returns master ticks per TxC/RxC period, or None."""
        self.name = name
        self.clock = clock
        self.baud_source = baud_source
        self.on_rxrdy = None      # callback(level): the RxRDY pin (an IRQ)
        self.on_tx = None         # callback(byte): a character has left the TxD pin
        self.on_rx_ready = None   # callback(): the receiver can take the next character
        self.reset()

    def reset(self) -> None:
        self.expect_mode = True
        self.mode = 0
        self.command = 0
        self.status = TXRDY | TXEMPTY
        self.rx_data = 0
        self._tx_buffer = None    # byte waiting in the transmit buffer
        self._tx_busy = False     # shift register busy
        self._rx_line = []        # bytes on their way from the far end
        self._rx_busy = False
        self._rx_garbled = 0      # a noise burst hit the character in flight: its bits flipped (and no stop bit)
        self._rxrdy_pin = False

    # --- line parameters ------------------------------------------------
    @property
    def factor(self) -> int:
        return {1: 1, 2: 16, 3: 64}.get(self.mode & 3, 1)

    @property
    def bits_per_char(self) -> float:
        data = 5 + ((self.mode >> 2) & 3)
        parity = 1 if self.mode & 0x10 else 0
        stop = {1: 1.0, 2: 1.5, 3: 2.0}.get(self.mode >> 6, 1.0)
        return 1 + data + parity + stop

    def char_ticks(self) -> int:
        period = self.baud_source()
        if not period:
            raise RuntimeError(f"{self.name}: no baud clock (its 8253 counter is not running)")
        return int(period * self.factor * self.bits_per_char)

    @property
    def data_mask(self) -> int:
        return (1 << (5 + ((self.mode >> 2) & 3))) - 1

    # --- CPU side -------------------------------------------------------
    def register_name(self, offset: int, direction: str, value: int) -> str:
        if offset == 0:
            return "receive data" if direction == "r" else "transmit data"
        if direction == "r":
            return "status"
        return "mode" if self.expect_mode else "command"

    def read(self, offset: int) -> int:
        return self.read_status() if offset else self.read_data()

    def write(self, offset: int, value: int) -> None:
        if offset:
            self.write_control(value)
        else:
            self.write_data(value)

    def read_data(self) -> int:
        self.status &= ~RXRDY
        self._update_rxrdy()
        return self.rx_data

    def read_status(self) -> int:
        return self.status | DSR

    def write_control(self, value: int) -> None:
        if self.expect_mode:
            self.mode = value
            self.expect_mode = False
            return
        self.write_command(value)

    def write_command(self, value: int) -> None:
        if value & 0x40:                              # internal reset
            self.reset()
            return
        self.command = value
        if value & 0x10:                              # error reset
            self.status &= ~(PE | OE | FE)
        self._update_rxrdy()
        self._start_tx()
        self._start_rx()                              # (RTS on again: the far end goes on)

    def write_data(self, value: int) -> None:
        self._tx_buffer = value & 0xFF
        self.status &= ~(TXRDY | TXEMPTY)
        self._start_tx()

    # --- transmitter ----------------------------------------------------
    def _start_tx(self) -> None:
        if self._tx_busy or self._tx_buffer is None or not (self.command & 0x01):
            return
        byte, self._tx_buffer = self._tx_buffer, None
        self._tx_busy = True
        self.status |= TXRDY                          # buffer free again
        self.clock.schedule_in(self.char_ticks(), self._tx_done, byte)

    def _tx_done(self, byte: int) -> None:
        self._tx_busy = False
        if self.on_tx:
            self.on_tx(byte & self.data_mask)
        if self._tx_buffer is None:
            self.status |= TXEMPTY
        self._start_tx()

    # --- receiver -------------------------------------------------------
    @property
    def rts(self) -> bool:
        """The RTS pin: the far end (the host's terminal, a script, the pendant)
        starts a character only while it is on -- RTS/CTS flow control."""
        return bool(self.command & CMD_RTS)

    def receive(self, data) -> None:
        """The far end sends bytes; each takes one character time on the line,
        and the next starts only while RTS is on."""
        self._rx_line.extend(data)
        self._start_rx()

    def line_noise(self, bits: int) -> None:
        """A burst of noise on RxD (a fault: emulator/inject.py).  On an idle
        line it looks like a start bit: a character of `bits` is taken in,
        and its stop bit is not there (a framing error).  On a character in
        flight it flips `bits` of it, and its stop bit too."""
        bits &= 0xFF
        if self._rx_busy:
            self._rx_garbled |= bits | 0x100
            return
        self._rx_busy = True
        self._rx_garbled = 0x100
        self.clock.schedule_in(self.char_ticks(), self._rx_done, bits)

    @property
    def line_idle(self) -> bool:
        return not self._rx_busy and not self._rx_line

    def _start_rx(self) -> None:
        if self._rx_busy or not self._rx_line or not self.rts:
            return
        self._rx_busy = True
        self.clock.schedule_in(self.char_ticks(), self._rx_done, self._rx_line.pop(0))

    def _rx_done(self, byte: int) -> None:
        self._rx_busy = False
        garbled, self._rx_garbled = self._rx_garbled, 0
        if self.command & 0x04:                       # RxE: receiver enabled
            if self.status & RXRDY:
                self.status |= OE                     # the unread character is lost
            if garbled:
                byte ^= garbled & 0xFF
                self.status |= FE                     # the stop bit was sampled low
            self.rx_data = byte & self.data_mask
            self.status |= RXRDY
            self._update_rxrdy()
        self._start_rx()
        if self.on_rx_ready and self.line_idle:
            self.on_rx_ready()

    def _update_rxrdy(self) -> None:
        level = bool(self.status & RXRDY) and bool(self.command & 0x04)
        if level != self._rxrdy_pin:
            self._rxrdy_pin = level
            if self.on_rxrdy:
                self.on_rxrdy(level)

    @property
    def tx_idle(self) -> bool:
        return bool(self.status & TXEMPTY)
