"""The arm: a MuJoCo model of the SCARA, its drives, and the bridge to the
servo board's I/O block (DAC volts in, encoder counts and switches out)."""
