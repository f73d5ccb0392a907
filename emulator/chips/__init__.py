"""One module per chip.  A chip knows its registers and its pins, never the
CPU that reads it: the board wires the pins (see `emulator/machine.py`)."""
