"""Host-side tools of the hybrid drive: the CAN protocol (protocol.py) and its bus budget."""
