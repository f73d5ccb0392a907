"""The controller described as data: clocks, memory maps, port maps, IRQs.

This is the one place where addresses and port numbers live.  The machine
builder (`machine.py`) wires chips from it, and `tools/genheader.py` turns
it into `board.h` for the firmware, so the C code and the host can never
disagree about where a device sits.  The facts come from the brief's board
description; the decisions it left open are in docs/board.md.
"""
from __future__ import annotations

import functools

from dataclasses import dataclass

from .timebase import Domain

# --- clocks ---------------------------------------------------------------
# 8284A: 15 MHz crystal / 3 = CLK 5 MHz; PCLK = CLK / 2 = 2.5 MHz; the 8253
# runs from PCLK / 2 through a flip-flop.  8085A: 6.144 MHz crystal / 2.
CPU8086 = Domain("i8086", 5_000_000)
PIT_CLK = Domain("i8253", 1_250_000)
CPU8085 = Domain("i8085", 3_072_000)


@dataclass(frozen=True)
class Region:
    name: str
    base: int
    size: int
    kind: str            # "ram", "nvram", "dpram", "rom"
    doc: str = ""

    @property
    def end(self) -> int:
        return self.base + self.size


@dataclass(frozen=True)
class PortRange:
    base: int
    count: int
    device: str          # the chip instance that answers
    regs: tuple = ()     # register names, one per port, for board.h
    doc: str = ""


# --- main board (8086, minimum mode) ---------------------------------------
MAIN_MEMORY = (
    Region("ram", 0x00000, 0x10000, "ram", "64 KB static RAM; vector table at 00000-003FF"),
    Region("nvram", 0x10000, 0x08000, "nvram", "32 KB battery-backed CMOS RAM"),
    # Revision B: a second 64 KB EPROM (bank 2) in the socket beside the
    # first, decoded at D0000h, clear of the dual-port RAM; empty, it reads
    # FFh like an erased part.  The firmware reaches it by far gates
    # (firmware/Makefile, tools/banks.py).
    Region("rom2", 0xD0000, 0x10000, "rom", "64 KB EPROM, bank 2 (revision B); its header at D000:0000"),
    Region("dpram", 0xE0000, 0x00800, "dpram", "2 KB dual-port RAM shared with the servo board"),
    Region("rom", 0xF0000, 0x10000, "rom", "64 KB EPROM, bank 1; reset at FFFF:0000"),
)

MAIN_PORTS = (
    PortRange(0x20, 2, "pic", ("PIC_CMD", "PIC_DATA"), "8259A interrupt controller"),
    PortRange(0x40, 4, "pit", ("PIT_CH0", "PIT_CH1", "PIT_CH2", "PIT_CTRL"),
              "8253 timer: ch0 tick, ch1 console baud, ch2 pendant baud"),
    PortRange(0x60, 4, "ppi", ("PPI_A", "PPI_B", "PPI_C", "PPI_CTRL"),
              "8255: A external inputs, B external outputs, C brake/E-stop"),
    PortRange(0x80, 2, "console", ("CON_DATA", "CON_STAT"), "8251A operator console"),
    PortRange(0x84, 2, "pendant", ("PND_DATA", "PND_STAT"), "8251A teach pendant"),
    PortRange(0xC0, 1, "doorbell", ("DOORBELL",), "write: RST 6.5 on the servo board"),
)

@dataclass(frozen=True)
class Irq:
    n: int                # the 8259A input IR n
    name: str             # IRQ_<name> (the input) and VEC_<name> (its vector's offset) in board.h / board.inc
    pin: str              # "device.line": the output that drives it
    doc: str = ""


# The 8259A's inputs: which output line of which device drives each.  The
# machine wires exactly these (machine.py); the firmware's crt0 installs
# each handler at VEC_<name>.  Adding a line: one row here, its handler in
# the firmware.
MAIN_IRQS = (
    Irq(0, "TICK", "pit.out0", "10 ms system tick"),
    Irq(1, "CONSOLE", "console.rxrdy", "console character received"),
    Irq(2, "PENDANT", "pendant.rxrdy", "pendant character received"),
    Irq(3, "SERVO", "servo_io.irq_main", "servo board: answer, motion done, fault"),
    Irq(4, "ESTOP", "estop.open", "E-stop chain opened"),
)

# Firmware conventions fixed by the board (the ROM's crt0 follows them).
PIC_VECTOR_BASE = 0x20    # ICW2: IRQ0 -> INT 20h, keeps clear of 8086 exceptions 0-4
PIC_EOI = 0x20            # OCW2: non-specific EOI (8259A data sheet, OCW2 R SL EOI = 001)
# DS = SS = ES at 0800h (linear 08000h): the data segment spans the upper
# 32 KB of static RAM and the 32 KB CMOS RAM right above it, so small-model
# C reaches the battery-backed store with near pointers (DS:8000h).
DATA_SEGMENT = 0x0800
STACK_TOP = 0x8000        # SP at DS:8000 = linear 10000h, the top of static RAM
PIT_TICK_COUNT = 12500    # ch0 mode 2: 1.25 MHz / 12500 = 100 Hz (10 ms)
CONSOLE_BAUD_DIVISOR = 130  # ch1 mode 3: 1.25 MHz / 130 = 9615 baud with the 8251A's x1 clock
PENDANT_BAUD_DIVISOR = 130

# Values the firmware needs, exported to board.h / board.inc by tools/genheader.py.
FIRMWARE_CONSTANTS = {
    "PIC_VECTOR_BASE": PIC_VECTOR_BASE,
    "PIC_EOI": PIC_EOI,
    "DATA_SEG": DATA_SEGMENT,
    "STACK_TOP": STACK_TOP,
    "NV_OFFSET": 0x10000 - DATA_SEGMENT * 16,   # DS offset of the CMOS RAM
    "PIT_TICK_COUNT": PIT_TICK_COUNT,
    "CON_BAUD_DIV": CONSOLE_BAUD_DIVISOR,
    "PND_BAUD_DIV": PENDANT_BAUD_DIVISOR,
    "TICK_HZ": 100,
}

# The teach pendant's byte protocol on its 8251A (docs/pendant.md).  From
# the pendant: one byte per key event, the key's code when it is pressed
# (and again every PENDANT_REPEAT_S while a jog key is held), the code |
# PENDANT_RELEASE when a jog key is let go.  To the pendant: a display row,
# PENDANT_STX, the row ('1' or '2'), PENDANT_COLS characters, PENDANT_ETX.
@dataclass(frozen=True)
class PendantKey:
    ident: str            # PK_<ident> in board.h
    label: str            # as a script (@pendant) and the docs name it
    code: int
    doc: str


PENDANT_KEYS = (
    PendantKey("AXIS1", "1", 0x31, "axis 1: J1 in joint mode, X in world mode"),
    PendantKey("AXIS2", "2", 0x32, "axis 2: J2, or Y"),
    PendantKey("AXIS3", "3", 0x33, "axis 3: Z (the quill) in either mode"),
    PendantKey("AXIS4", "4", 0x34, "axis 4: J4, or the tool's roll"),
    PendantKey("JOGP", "+", 0x2B, "jog the axis in its + direction while held"),
    PendantKey("JOGM", "-", 0x2D, "jog it in - while held"),
    PendantKey("SPEED", "SPEED", 0x53, "jog speed: LOW, MED, HIGH, LOW, ..."),
    PendantKey("MODE", "MODE", 0x4D, "joint mode / world mode"),
    PendantKey("RECORD", "RECORD", 0x52, "store the pose (and, teaching a program, a MOVE line)"),
    PendantKey("DELETE", "DELETE", 0x44, "take back the last RECORD"),
    PendantKey("EXIT", "EXIT", 0x58, "leave teach mode (the program taught is saved)"),
)
PENDANT_JOG_KEYS = ("+", "-")
PENDANT_RELEASE = 0x80
PENDANT_REPEAT_S = 0.1        # a held jog key is sent again this often ...
PENDANT_HOLD_TICKS = 30       # ... and the controller stops the jog after 30 ticks (300 ms) without it
PENDANT_STX, PENDANT_ETX = 0x02, 0x03
PENDANT_COLS, PENDANT_ROWS = 16, 2
FIRMWARE_CONSTANTS.update({f"PK_{k.ident}": k.code for k in PENDANT_KEYS},
                          PK_RELEASE=PENDANT_RELEASE, PND_HOLD_TICKS=PENDANT_HOLD_TICKS,
                          PND_STX=PENDANT_STX, PND_ETX=PENDANT_ETX, PND_COLS=PENDANT_COLS)

# The work cell's part sensor (sim/cell.py: a light barrier across the
# infeed nest) drives external input 8, the 8255's PA7: on while a block
# stands in the nest.
PART_SENSOR_INPUT = 8

# 8255 port C bits (lower half outputs, upper half inputs).
# (PC0, which board.md also names for the gripper valve, is left unconnected:
# the valve is driven by the servo board, its I/O slot 4; docs/board.md.)
PPI_BRAKE_BIT = 1         # out, PC1: Z-axis brake, 1 = released
PPI_C_BRAKE = 1 << PPI_BRAKE_BIT
PPI_BSR_BRAKE_ON = PPI_BRAKE_BIT << 1   # the 8255's bit set/reset word (bits 3-1 the bit, bit 0 its value): PC1 = 0
PPI_ESTOP_BIT = 4         # in, PC4: 1 = E-stop chain closed (machine may run)
PPI_C_ESTOP = 1 << PPI_ESTOP_BIT
PPI_TRIP_BIT = 0          # out, PC0 (revision B): 1 = the trip relay opens the E-stop chain
PPI_BSR_TRIP = PPI_TRIP_BIT << 1 | 1    # its bit set word: trip
PPI_BATTERY_BIT = 5       # in, PC5 (revision B): 1 = the CMOS battery is good (its comparator)
PPI_C_BATTERY = 1 << PPI_BATTERY_BIT
S55_ESTOP_BIT = 0         # the servo board's 8155, PA0: the E-stop chain too (1 = closed)
S55_PA_ESTOP = 1 << S55_ESTOP_BIT
FIRMWARE_CONSTANTS.update(PPI_C_BRAKE=PPI_C_BRAKE, PPI_C_ESTOP=PPI_C_ESTOP, PPI_BSR_BRAKE_ON=PPI_BSR_BRAKE_ON,
                          PPI_BSR_TRIP=PPI_BSR_TRIP, PPI_C_BATTERY=PPI_C_BATTERY)


# --- servo board (8085A) ----------------------------------------------------
AXIS_NAMES = ("J1", "J2", "Z", "J4")  # the servo axes, in the order of their I/O slots and DPRAM blocks

SERVO_MEMORY = (
    Region("rom", 0x0000, 0x2000, "rom", "8 KB EPROM; reset at 0000h"),
    Region("ram8155", 0x2000, 0x0100, "ram", "the 8155's 256 bytes"),
    Region("ram", 0x2800, 0x0800, "ram", "2 KB static RAM"),
    Region("dpram", 0x8000, 0x0800, "dpram", "the dual-port RAM (E0000h on the main board)"),
    Region("servo_io", 0xC000, 0x0100, "mmio", "servo I/O block: encoders, DACs, switches, amplifiers"),
)

SERVO_PORTS = (
    PortRange(0x20, 6, "i8155", ("S55_CMD", "S55_PA", "S55_PB", "S55_PC", "S55_TLO", "S55_THI"),
              "8155 command/status, ports A-C, timer"),
)

# The 8085's interrupt inputs and the output line that drives each.
SERVO_INTERRUPTS = {
    "trap": "estop.open",             # the E-stop chain (TRAP: edge and level)
    "rst75": "i8155.timer_out",       # the 2 ms servo tick
    "rst65": "servo_io.doorbell",     # the main board rang (port C0h)
    "rst55": None,                    # spare
}

# The rest of the netlist: (output line, input line).  A line between the
# boards is delivered as an event at the sender's time (docs/dpram.md).
WIRES = (
    ("pic.int", "i8086.intr"),        # the 8259A's INT to the 8086's INTR
    ("estop.closed", f"ppi.PC{PPI_ESTOP_BIT}"),  # the 8255 reads the chain (1 = closed)
    ("doorbell.ring", "servo_io.ring"),  # port C0h's write strobe sets the servo board's latch
    ("estop.closed", f"i8155.PA{S55_ESTOP_BIT}"),  # the servo ROM waits on it to start again
    ("cell.part", f"ppi.PA{PART_SENSOR_INPUT - 1}"),  # the part sensor (only when the arm is simulated)
    ("nvram.battery_good", f"ppi.PC{PPI_BATTERY_BIT}"),  # revision B: the CMOS battery's comparator
    (f"ppi.PC{PPI_TRIP_BIT}", "estop.trip"),  # revision B: the main board's trip relay in the chain
    ("estop.closed", "servo_io.power"),  # revision B: the chain switches the amplifiers' supply
    ("parity.error", "i8086.nmi"),    # revision B: the static RAM's parity error
)
# The devices of each board by the names the netlist uses (the CPUs too).
# (The E-stop chain is outside both boards; the main board's object holds it,
# and its lines reach either board directly, not as events.)
MAIN_DEVICES = ("pic", "pit", "ppi", "console", "pendant", "doorbell", "estop", "nvram", "parity", "i8086")
SERVO_DEVICES = ("i8155", "servo_io", "i8085")
EXTERNAL_DEVICES = ("estop", "cell")   # outside both boards (the work cell: sim/cell.py)

SERVO_TICK_COUNT = 6144               # 3.072 MHz / 6144 = 500 Hz (2 ms)
NAXES = len(AXIS_NAMES)
FLIMIT_DEFAULT = 4000                 # the following-error limit after reset, counts (DP_FLIMIT)
# The faults the controller finds itself, one table (docs/faults.md): code,
# name (FAULT_<name> in board.h / servo.inc), what the console says.  Codes
# 1-8 are the servo board's DP_FAULT kinds (x 10h, + axis + 1; + 0 where
# no axis is to blame); the rest the main board's own findings.  Every one
# goes into the fault log (ELOG) with the time, the axis, the program and
# its line.  `stops`: the arm is stopped (amplifiers off, brake on).
DIAG_FAULTS = (
    # code, name, message, stops
    (1, "FOLLOWING", "following error", True),
    (2, "LIMIT", "limit switch", True),
    (3, "ESTOP", "E-stop chain open", True),
    (4, "AMP", "amplifier fault", True),
    (5, "ENCODER", "encoder counts implausible", True),
    (6, "NO_COUNTS", "no encoder counts while driven", True),
    (7, "SATURATED", "drive saturated (overload or brake)", True),
    (8, "MAIN_SILENT", "main board silent (its heartbeat stopped)", True),
    (9, "SERVO_SILENT", "servo board not answering (its heartbeat stopped)", True),
    (10, "HOME_SWITCH", "home switch implausible (stuck?)", True),
    (11, "EPROM", "EPROM checksum error", True),
    (12, "PARITY", "RAM parity error", True),
    (13, "BATTERY", "CMOS battery low", False),
    (14, "STORE_LOST", "CMOS store lost (battery)", False),
    (15, "LINE_NOISE", "console line noise (framing errors)", False),
    (16, "SELFTEST", "self-test failed", False),
)
FAULT_CODES = {name: code for code, name, _, _ in DIAG_FAULTS}
FAULT_FOLLOWING, FAULT_LIMIT, FAULT_ESTOP = FAULT_CODES["FOLLOWING"], FAULT_CODES["LIMIT"], FAULT_CODES["ESTOP"]
SERVO_FAULT_KINDS = 8                  # codes 1..8 are DP_FAULT kinds (4 bits)
assert all(c == i + 1 for i, (c, *_) in enumerate(DIAG_FAULTS))

# The servo I/O block at C000h (chips/servo_io.py, docs/board.md): a 16-byte
# slot per axis in AXIS_NAMES' order, then the gripper's, then the board's
# control bytes.  A slot's registers, at +0, +1, ...: (the name the
# firmware and the host use, what the I/O trace calls it).
SERVO_IO_BASE = next(r.base for r in SERVO_MEMORY if r.name == "servo_io")
SIO_SLOT = 16
SERVO_IO_REGS = (
    ("SIO_ENC_LO", "encoder low"),    # R: reading it latches all 16 bits (HCTL-2016)
    ("SIO_ENC_HI", "encoder high"),   # R: from the latch
    ("SIO_DAC_LO", "DAC low"),        # W: low 8 bits, held
    ("SIO_DAC_HI", "DAC high"),       # W: high 4 bits; the 12-bit code converts now
    ("SIO_SWITCH", "switches"),       # R: SW_HOME | SW_LOWER | SW_UPPER | SW_AMP_FAULT
    ("SIO_AMP", "amplifier"),         # RW: AMP_ON | AMP_BRAKE_OFF (the gripper's: AMP_ON closes it)
    ("SIO_CLEAR", "clear count"),     # W: the counter to 0
)
GRIP_SLOT = NAXES                     # the gripper valve's slot, after the axes
SW_HOME, SW_LOWER, SW_UPPER = 0x01, 0x02, 0x04
SW_AMP_FAULT = 0x08                   # the amplifier's fault output (revision B: wired to bit 3 of the switches)
AMP_ON, AMP_BRAKE_OFF = 0x01, 0x02
SIO_DOORBELL_OFF = 0xF0               # R: the doorbell latch (bit 0); W: clears it (RST 6.5 drops)
SIO_IRQ_MAIN_OFF = 0xF1               # W: pulse the main board's IRQ3
# The DACs: 12 bits, offset binary over +-10 V (000h = -10 V, 800h = 0 V, FFFh = +10 V - 1 LSB).
DAC_ZERO = 0x800
DAC_MAX = 0x7FF                       # the servo output's range: +-2047 steps about DAC_ZERO
DAC_VOLTS_PER_STEP = 10.0 / DAC_ZERO

# The dual-port RAM's layout (offsets; docs/dpram.md).
DPRAM_LAYOUT = {
    "DP_CMD": 0x000,                  # 8086 -> 8085: command byte, then arguments
    "DP_ARGS": 0x001,
    "DP_REPLY": 0x010,                # 8085 -> 8086: command | 80h when answered, then data
    "DP_REPLY_DATA": 0x011,
    "DP_TICKS": 0x020,                # 2 ms ticks counted by the 8085 (16 bits)
    # The servo loop: one block per axis (0-3: J1, J2, Z, J4) at DP_AXIS +
    # AX_SIZE x axis, 16-bit values little-endian (DPRAM_AXIS below).
    "DP_AXIS": 0x040,
    "DP_SERVO": 0x090,                # bit n: axis n under closed-loop control (amplifier on)
    "DP_FAULT": 0x091,                # 0, or 10h x fault + axis + 1 (fault 1: following error, 2: limit switch)
    "DP_FLIMIT": 0x092,               # following-error limit, counts (16 bits)
    # The setpoint ring (docs/dpram.md): the 8086 appends a segment every
    # 10 ms from its timer interrupt, the 8085 interpolates it tick by tick.
    "DP_RHEAD": 0x094,                # 8086: the next entry it will fill (0..RING_N-1)
    "DP_RTAIL": 0x095,                # 8085: the next entry it will take
    "DP_RBUSY": 0x096,                # 8085: 1 while a segment moves the setpoints
    "DP_RDRY": 0x097,                 # 8085: times the setpoints came to a stand (the ring ran dry), mod 256
    "DP_GRIP": 0x098,                 # 8086: the gripper valve, 1 = closed (the 8085 drives it)
    "DP_HEART": 0x099,                # 8086: its 10 ms tick count, mod 256 (the 8085 watches it move)
    "DP_RING": 0x100,                 # RING_N entries of RING_ENTRY bytes (RING_LAYOUT), to 1FFh
}
# The bytes each top-level field spans (the blocks DP_AXIS and DP_RING are
# laid out below); the rest of the 2 KB is unused.
DPRAM_SIZES = {"DP_CMD": 1, "DP_ARGS": 15, "DP_REPLY": 1, "DP_REPLY_DATA": 15, "DP_TICKS": 2,
               "DP_SERVO": 1, "DP_FAULT": 1, "DP_FLIMIT": 2, "DP_RHEAD": 1, "DP_RTAIL": 1,
               "DP_RBUSY": 1, "DP_RDRY": 1, "DP_GRIP": 1, "DP_HEART": 1}
RING_N = 8                            # a power of two: the indices wrap by masking
RING_LAYOUT = {
    # A segment moves each axis' setpoint by step + frac/256 counts on each of its ticks.
    "RE_STEP": 0,                     # 4 x signed 16: the whole counts of each axis' step
    "RE_FRAC": 8,                     # 4 x unsigned 8: its fraction, 1/256 count
    "RE_FF": 12,                      # 4 x signed 16: feed-forward added to the servo output, DAC steps
    "RE_TICKS": 20,                   # the segment's length in 2 ms ticks (1..255; 5 = 10 ms)
    "RING_ENTRY": 32,
}
DPRAM_AXIS = {
    "AX_SETPT": 0,                    # 8085: the setpoint, encoder counts (16 bits, wrapping): the ring's sum
    "AX_ACTUAL": 2,                   # position: the encoder extended to 32 bits
    "AX_FERR": 6,                     # the last following error, counts (signed 16)
    "AX_KP": 8,                       # 1/8 DAC LSB per count of error (0..127)
    "AX_KD": 9,                       # 1/2 DAC LSB per count per tick of speed (0..127)
    "AX_KI": 10,                      # integrator shift (0 = no integral action)
    "AX_BIAS": 11,                    # x 4 DAC LSB, signed: gravity and friction feed-forward
    "AX_SWITCH": 12,                  # the axis' switches as the 8085 last read them (home, lower, upper)
    "AX_EDGES": 13,                   # 8085: changes of the home switch seen, mod 256
    "AX_EDGE": 14,                    # 8085: the count (16 bits) at the tick of the last change
    "AX_SIZE": 16,
}
CMD_PING = 0x01
CMD_TEST = 0x02                       # the servo board's self-test (docs/faults.md): DP_REPLY_DATA its findings
REPLY_DONE = 0x80

SERVO_CONSTANTS = {
    "SERVO_TICK_COUNT": SERVO_TICK_COUNT,
    "NAXES": NAXES,
    "FLIMIT0": FLIMIT_DEFAULT,
    **{f"FAULT_{name}": code << 4 for code, name, _, _ in DIAG_FAULTS if code <= SERVO_FAULT_KINDS},
    "S55_PA_ESTOP": S55_PA_ESTOP,
    "SERVO_IO": SERVO_IO_BASE,
    "SIO_SLOT": SIO_SLOT,
    **{name: k for k, (name, _) in enumerate(SERVO_IO_REGS)},
    "GRIP_SLOT": GRIP_SLOT,
    "SW_HOME": SW_HOME, "SW_LOWER": SW_LOWER, "SW_UPPER": SW_UPPER, "SW_AMP_FAULT": SW_AMP_FAULT,
    "AMP_ON": AMP_ON, "AMP_BRAKE_OFF": AMP_BRAKE_OFF,
    "SIO_DOORBELL": SERVO_IO_BASE + SIO_DOORBELL_OFF,
    "SIO_IRQ_MAIN": SERVO_IO_BASE + SIO_IRQ_MAIN_OFF,
    "DAC_ZERO_HI": DAC_ZERO >> 8,
    "DAC_MAX": DAC_MAX,
    "DAC_MIN": -DAC_MAX & 0xFFFF,
    "DPRAM": 0x8000,
    "CMD_PING": CMD_PING,
    "CMD_TEST": CMD_TEST,
    "REPLY_DONE": REPLY_DONE,
}
FIRMWARE_CONSTANTS.update({k: v for k, v in DPRAM_LAYOUT.items()}, CMD_PING=CMD_PING, CMD_TEST=CMD_TEST,
                          REPLY_DONE=REPLY_DONE)
FIRMWARE_CONSTANTS.update(DPRAM_AXIS)
FIRMWARE_CONSTANTS.update(RING_LAYOUT, RING_N=RING_N, NAXES=NAXES, FLIMIT_DEFAULT=FLIMIT_DEFAULT,
                          SW_HOME=SW_HOME, SW_AMP_FAULT=SW_AMP_FAULT, SERVO_FAULT_KINDS=SERVO_FAULT_KINDS,
                          NFAULT_CODES=len(DIAG_FAULTS), **{f"FAULT_{name}": code for code, name, _, _ in DIAG_FAULTS})


def _field(layout: dict, offset: int):
    """(name, offset into it) of the field of `layout` (name -> start) that
    holds `offset`: each field runs to the next one's start."""
    best = None
    for name, start in layout.items():
        if start <= offset and (best is None or start > best[1]):
            best = (name, start)
    return best


@functools.lru_cache(maxsize=None)     # (a pure function of the offset: a trace asks it per access)
def dpram_field(offset: int) -> str:
    """The dual-port RAM field an offset falls in, by the names of
    DPRAM_LAYOUT / DPRAM_AXIS / RING_LAYOUT (docs/dpram.md): 'DP_RHEAD',
    'J2 AX_ACTUAL+1', 'ring[3] RE_STEP Z'."""
    axis_end = DPRAM_LAYOUT["DP_AXIS"] + DPRAM_AXIS["AX_SIZE"] * len(AXIS_NAMES)
    ring = DPRAM_LAYOUT["DP_RING"]
    entry = RING_LAYOUT["RING_ENTRY"]

    def plus(name, k):
        return f"{name}+{k}" if k else name
    if DPRAM_LAYOUT["DP_AXIS"] <= offset < axis_end:
        axis, rel = divmod(offset - DPRAM_LAYOUT["DP_AXIS"], DPRAM_AXIS["AX_SIZE"])
        name, start = _field({k: v for k, v in DPRAM_AXIS.items() if k != "AX_SIZE"}, rel)
        return f"{AXIS_NAMES[axis]} {plus(name, rel - start)}"
    if ring <= offset < ring + entry * RING_N:
        n, rel = divmod(offset - ring, entry)
        name, start = _field({k: v for k, v in RING_LAYOUT.items() if k != "RING_ENTRY"}, rel)
        k = rel - start
        if name == "RE_TICKS":
            return f"ring[{n}] RE_TICKS" if k == 0 else f"ring[{n}] +{rel} (unused)"
        width = 1 if name == "RE_FRAC" else 2
        axis, byte = divmod(k, width)
        if axis >= len(AXIS_NAMES):
            return f"ring[{n}] +{rel}"
        return f"ring[{n}] {name} {AXIS_NAMES[axis]}{'+1' if byte else ''}"
    name, start = _field({k: v for k, v in DPRAM_LAYOUT.items() if k in DPRAM_SIZES}, offset)
    if offset - start >= DPRAM_SIZES[name] or offset >= ring:
        return f"+{offset:03X}h (unused)"
    return plus(name, offset - start)


def region(name: str, memory=MAIN_MEMORY) -> Region:
    for r in memory:
        if r.name == name:
            return r
    raise KeyError(name)


def port_owner(port: int, ports=MAIN_PORTS):
    """(device name, register offset) for a port, or None if nothing answers."""
    for p in ports:
        if p.base <= port < p.base + p.count:
            return p.device, port - p.base
    return None
