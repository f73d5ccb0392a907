"""Intel 8259A programmable interrupt controller (single, 8086 mode).

Register behaviour from the Intel 8259A data sheet (order no. 231468):
ICW1-ICW4 initialisation sequence, OCW1 mask, OCW2 EOI/rotation commands,
OCW3 read-register select, poll and special mask mode.
"""
from __future__ import annotations

from ..wiring import Lines


class I8259(Lines):
    PART = "8259A"
    OUTPUTS = {"int": "on_int"}
    INPUTS = {f"IR{n}": (lambda self, level, n=n: self.set_irq(n, level)) for n in range(8)}

    def __init__(self, name: str = "pic"):
        self.name = name
        self.on_int = None        # callback(level: bool): the INT pin
        self.on_eoi = None        # callback(level): an EOI command ended level's service
        self.reset()

    # --- state ----------------------------------------------------------
    def reset(self) -> None:
        self.irr = 0              # interrupt request register
        self.isr = 0              # in-service register
        self.imr = 0xFF           # all masked until the firmware programs OCW1
        self.vector_base = 0
        self.level_triggered = False
        self.auto_eoi = False
        self.rotate_in_aeoi = False
        self.special_mask = False
        self.lowest = 7           # lowest-priority level; IR(lowest+1) is highest
        self.read_isr = False
        self.poll = False
        self.initialised = False
        self._init_step = 0       # 0: not initialising; else next ICW expected
        self._need_icw3 = False
        self._need_icw4 = False
        self._pins = 0            # current levels on IR0-7
        self._int = False

    # --- pins -----------------------------------------------------------
    def set_irq(self, n: int, level: bool) -> None:
        bit = 1 << n
        was = self._pins & bit
        if level:
            self._pins |= bit
            if self.level_triggered or not was:
                self.irr |= bit
        else:
            self._pins &= ~bit
            if self.level_triggered:
                self.irr &= ~bit
        self._update()

    # --- priority resolution --------------------------------------------
    def _order(self):
        """IR levels from highest to lowest priority."""
        first = (self.lowest + 1) & 7
        return [(first + i) & 7 for i in range(8)]

    def _highest_request(self):
        req = self.irr & ~self.imr
        if not req:
            return None
        for lv in self._order():
            bit = 1 << lv
            if self.isr & bit and not (self.special_mask and self.imr & bit):
                return None       # a level at or above is in service
            if req & bit:
                return lv
        return None

    def _update(self) -> None:
        level = self.initialised and self._highest_request() is not None
        if level != self._int:
            self._int = level
            if self.on_int:
                self.on_int(level)

    @property
    def int_pending(self) -> bool:
        return self._int

    def acknowledge(self) -> int:
        """The two INTA cycles: returns the vector number the 8086 reads."""
        lv = self._highest_request()
        if lv is None:
            lv = 7                # spurious: IR7's vector, ISR untouched
        else:
            bit = 1 << lv
            if not self.level_triggered:
                self.irr &= ~bit
            if self.auto_eoi:
                if self.rotate_in_aeoi:
                    self.lowest = lv
            else:
                self.isr |= bit
        self._update()
        return (self.vector_base & 0xF8) | lv

    # --- registers ------------------------------------------------------
    def register_name(self, offset: int, direction: str, value: int) -> str:
        """The register an access is about to reach (the name depends on the
        value written and on where the initialisation sequence stands)."""
        if direction == "r":
            if offset:
                return "IMR"
            return "poll" if self.poll else ("ISR" if self.read_isr else "IRR")
        if offset == 0:
            return "ICW1" if value & 0x10 else ("OCW3" if value & 0x08 else "OCW2")
        return f"ICW{self._init_step}" if self._init_step else "OCW1"

    def read(self, offset: int) -> int:
        if offset == 0:
            return self.read_irr_isr()
        return self.read_imr()

    def write(self, offset: int, value: int) -> None:
        if offset == 0:
            if value & 0x10:
                self.write_icw1(value)
            elif value & 0x08:
                self.write_ocw3(value)
            else:
                self.write_ocw2(value)
        elif self._init_step:
            self.write_icw(value)
        else:
            self.write_ocw1(value)

    def read_irr_isr(self) -> int:
        if self.poll:
            self.poll = False
            lv = self._highest_request()
            if lv is None:
                return 0
            self.acknowledge()
            return 0x80 | lv
        return self.isr if self.read_isr else self.irr

    def read_imr(self) -> int:
        return self.imr

    def write_icw1(self, value: int) -> None:
        # ICW1 resets the edge-sense latch, clears IMR and ISR, IR7 lowest,
        # special mask off, status read set to IRR.
        self.level_triggered = bool(value & 0x08)
        self._need_icw3 = not (value & 0x02)       # SNGL = 0: cascaded
        self._need_icw4 = bool(value & 0x01)
        self.imr = 0
        self.isr = 0
        self.irr = self._pins if self.level_triggered else 0
        self.lowest = 7
        self.special_mask = False
        self.read_isr = False
        self.poll = False
        self.auto_eoi = False
        self.initialised = False
        self._init_step = 2
        self._update()

    def write_icw(self, value: int) -> None:
        step = self._init_step
        if step == 2:
            self.vector_base = value & 0xF8
            step = 3 if self._need_icw3 else 4
            if step == 4 and not self._need_icw4:
                step = 0
        elif step == 3:
            step = 4 if self._need_icw4 else 0     # ICW3 (cascade) is accepted, unused
        elif step == 4:
            self.auto_eoi = bool(value & 0x02)
            step = 0
        self._init_step = step
        if step == 0:
            self.initialised = True
            self._update()

    def write_ocw1(self, value: int) -> None:
        self.imr = value & 0xFF
        self._update()

    def write_ocw2(self, value: int) -> None:
        cmd = (value >> 5) & 7
        lv = value & 7
        if cmd in (1, 5):                           # non-specific EOI (5: and rotate)
            served = self._highest_in_service()
            if served is not None:
                self.isr &= ~(1 << served)
                if cmd == 5:
                    self.lowest = served
                if self.on_eoi:
                    self.on_eoi(served)
        elif cmd in (3, 7):                         # specific EOI (7: and rotate)
            self.isr &= ~(1 << lv)
            if cmd == 7:
                self.lowest = lv
            if self.on_eoi:
                self.on_eoi(lv)
        elif cmd == 6:                              # set priority
            self.lowest = lv
        elif cmd == 4:
            self.rotate_in_aeoi = True
        elif cmd == 0:
            self.rotate_in_aeoi = False
        self._update()

    def _highest_in_service(self):
        for lv in self._order():
            if self.isr & (1 << lv):
                return lv
        return None

    def write_ocw3(self, value: int) -> None:
        if value & 0x40:                            # ESMM: SMM bit is valid
            self.special_mask = bool(value & 0x20)
        if value & 0x04:
            self.poll = True
        if value & 0x02:                            # RR: RIS bit is valid
            self.read_isr = bool(value & 0x01)
        self._update()
