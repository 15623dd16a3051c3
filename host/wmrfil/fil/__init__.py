"""Firmware in the loop: the motor-level plant emulator, its HIL link, and the emulated robot."""
