"""The servo board's memory-mapped I/O block at C000h-C0FFh.

Five axis slots of 16 bytes (axis n at C000h + 16n: 0 J1, 1 J2, 2 Z,
3 J4, 4 gripper), then the board's control bytes:

    +0  R  encoder count, low byte; reading it latches all 16 bits (as the
           HCTL-2016 does), so the high byte read next belongs to it
    +1  R  encoder count, high byte (from the latch)
    +2  W  DAC, low 8 bits (held)
    +3  W  DAC, high 4 bits: the 12-bit code goes to the converter now
           (offset binary: 000h = -10 V, 800h = 0 V, FFFh = +10 V - 1 LSB)
    +4  R  switches: bit 0 home, bit 1 lower limit, bit 2 upper limit (1 = made)
    +5  RW amplifier: bit 0 enable, bit 1 brake released
    +6  W  clear the encoder count (the HCTL-2016's reset)

    C0F0h  R  doorbell latch (bit 0); W  any value clears it (RST 6.5 drops)
    C0F1h  W  pulse the main board's IRQ3 (motion done / fault)

The physics side: `set_encoder`, `dac_volts`, `set_switches`,
`amplifier` for Python; the bridge's kernels (sim/bridge.py) read and write
the same registers in `regs` every physics step.
Anything else in the page reads FFh and is reported.
"""
from __future__ import annotations

import numpy as np

from .. import board as B
# The block's layout and its register array's rows: emulator/native.py (the
# 8085's native loop and the physics' stepper work on the same array).
from ..native import (  # noqa: F401  (this chip's names too: SIO.AXES, SIO.dac_code ...)
    AMP, AMP_BITS, AXES, CLEAR, CONTROL_REGS, DAC_HI, DAC_LO, DAC_ZERO, DOORBELL_LATCH, ENC_HI, ENC_LO, IRQ_TO_MAIN,
    ROW_AMP, ROW_COUNT, ROW_DAC, ROW_DAC_LOW, ROW_DOORBELL, ROW_LATCH, ROW_POWER, ROW_SWITCHES, SLOT, SLOT_REGS,
    SWITCHES, VOLTS_PER_LSB, code_volts, dac_code)
from ..wiring import Lines


def _native_offsets(dac_observed: bool) -> tuple:
    """(reads, writes): 256-entry tables of the offsets the native loop may
    carry out itself (1) -- those with no effect beyond this block's
    registers.  The doorbell's clear and the IRQ pulse drive other
    devices' pins, a DAC high byte calls `on_dac` when one is set: those,
    and every offset that faults, stay with `read` / `write`."""
    r, w = np.zeros(256, np.uint8), np.zeros(256, np.uint8)
    r[DOORBELL_LATCH] = 1
    for axis in range(len(AXES)):
        base = axis * SLOT
        for reg in (ENC_LO, ENC_HI, SWITCHES, AMP):
            r[base + reg] = 1
        for reg in (DAC_LO, AMP, CLEAR) + (() if dac_observed else (DAC_HI,)):
            w[base + reg] = 1
    return r, w




class ServoIO(Lines):
    PART = "servo I/O"
    OUTPUTS = {"doorbell": "on_doorbell", "irq_main": "on_irq_main"}
    INPUTS = {"ring": "ring_in", "power": "power_in"}

    def __init__(self, name: str = "servo_io"):
        self.name = name
        self.regs = np.zeros((ROW_POWER + 1, len(AXES)), np.int64)
        self.regs[ROW_DAC] = DAC_ZERO
        self.regs[ROW_POWER] = 1               # (the supply on until the E-stop chain says otherwise)
        self.on_doorbell = None                # callback(level): RST 6.5
        self.on_irq_main = None                # callback(level): a pulse (True, then False) on the main board's IRQ3
        self.on_dac = None                     # callback(axis, code)
        self.on_fault = None                   # callback(offset, detail)
        # (offset, "r" | "w") an instrument watches: left to `read` / `write`
        # (the probe's tap) rather than the native loop (a tap's, not state)
        self.observed = frozenset()

    SNAPSHOT_SKIP = ("observed",)

    # The rows by name (views of `regs`: the array is the state).
    count = property(lambda self: self.regs[ROW_COUNT])       # the quadrature counters (16 bits, wrapping)
    dac = property(lambda self: self.regs[ROW_DAC])           # the 12-bit codes the converters hold
    switches = property(lambda self: self.regs[ROW_SWITCHES])
    amp = property(lambda self: self.regs[ROW_AMP])

    @property
    def doorbell(self) -> bool:
        return bool(self.regs[ROW_DOORBELL, 0])

    @doorbell.setter
    def doorbell(self, level: bool) -> None:
        self.regs[ROW_DOORBELL, 0] = 1 if level else 0

    def native_offsets(self) -> tuple:
        """The offsets the 8085's native loop may carry out (see `_native_offsets`)."""
        r, w = _native_offsets(self.on_dac is not None)
        for offset, direction in self.observed:
            (r if direction == "r" else w)[offset] = 0
        return r, w

    # --- the physics side -------------------------------------------------
    def set_encoder(self, axis: int, count: int) -> None:
        self.regs[ROW_COUNT, axis] = count & 0xFFFF

    def dac_volts(self, axis: int) -> float:
        return code_volts(int(self.regs[ROW_DAC, axis]))

    def set_switches(self, axis: int, home=False, lower=False, upper=False) -> None:
        self.regs[ROW_SWITCHES,
                  axis] = (B.SW_HOME if home else 0) | (B.SW_LOWER if lower else 0) | (B.SW_UPPER if upper else 0)

    def amplifier(self, axis: int) -> dict:
        return {"enabled": bool(self.amp[axis] & B.AMP_ON), "brake_released": bool(self.amp[axis] & B.AMP_BRAKE_OFF)}

    def power_in(self, level: bool) -> None:
        """The amplifiers' supply, through the E-stop chain: off, no amplifier
        drives (whatever its enable bit) and the Z brake's coil drops."""
        self.regs[ROW_POWER] = 1 if level else 0

    @property
    def powered(self) -> bool:
        return bool(self.regs[ROW_POWER, 0])

    def ring_in(self, level: bool) -> None:
        """The main board's doorbell strobe (port C0h): its rising edge sets the latch."""
        if level:
            self.doorbell = True
            if self.on_doorbell:
                self.on_doorbell(True)

    # --- the 8085 side ------------------------------------------------------
    @staticmethod
    def register_name(offset: int) -> tuple:
        """(device, register) an offset of the block addresses, as the trace names them."""
        if offset in CONTROL_REGS:
            return "servo I/O", CONTROL_REGS[offset]
        axis, reg = divmod(offset, SLOT)
        if axis < len(AXES) and reg < len(SLOT_REGS):
            return f"servo I/O {AXES[axis]}", SLOT_REGS[reg]
        return "servo I/O", f"+{offset:02X}h (no register)"

    def read(self, offset: int) -> int:
        if offset == DOORBELL_LATCH:
            return 1 if self.doorbell else 0
        axis, reg = divmod(offset, SLOT)
        if axis < len(AXES):
            regs = self.regs
            if reg == ENC_LO:
                regs[ROW_LATCH, axis] = regs[ROW_COUNT, axis]
                return int(regs[ROW_LATCH, axis]) & 0xFF
            if reg == ENC_HI:
                return int(regs[ROW_LATCH, axis]) >> 8
            if reg == SWITCHES:
                return int(regs[ROW_SWITCHES, axis])
            if reg == AMP:
                return int(regs[ROW_AMP, axis])
        self._fault(offset, "read: no register here")
        return 0xFF

    def write(self, offset: int, value: int) -> None:
        if offset == DOORBELL_LATCH:
            self.doorbell = False
            if self.on_doorbell:
                self.on_doorbell(False)
            return
        if offset == IRQ_TO_MAIN:
            if self.on_irq_main:
                self.on_irq_main(True)
                self.on_irq_main(False)
            return
        axis, reg = divmod(offset, SLOT)
        if axis < len(AXES):
            regs = self.regs
            if reg == DAC_LO:
                regs[ROW_DAC_LOW, axis] = value
                return
            if reg == DAC_HI:
                regs[ROW_DAC, axis] = dac_code(int(regs[ROW_DAC_LOW, axis]), value)
                if self.on_dac:
                    self.on_dac(axis, int(regs[ROW_DAC, axis]))
                return
            if reg == AMP:
                regs[ROW_AMP, axis] = value & AMP_BITS
                return
            if reg == CLEAR:
                regs[ROW_COUNT, axis] = 0
                return
        self._fault(offset, f"write {value:02X}h: no register here")

    def _fault(self, offset, detail):
        if self.on_fault:
            self.on_fault(offset, detail)
