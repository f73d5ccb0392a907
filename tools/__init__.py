"""What scara86's users run: the `scara86` command and its tools."""
