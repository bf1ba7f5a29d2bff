"""Flashing the drive over CAN (issue 16): signed images, UDS on ISO-TP, the update procedure."""
