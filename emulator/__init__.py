"""scara86: a cycle-level emulator of a 1980s SCARA robot controller."""
