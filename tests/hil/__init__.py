"""Tests of the HIL plant emulation (hil/)."""
