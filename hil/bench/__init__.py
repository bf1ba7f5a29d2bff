"""The bench runners: what puts the plant and a drive on one CAN bus.

lockstep (the cycle-master run loop, simulated time), in_process_drive (the firmware through
cffi on a bus), sync_bus (the synchronous in-process python-can bus of the loopback lockstep),
loopback (the whole bench in one process, for the console), plant_node (the free-running
plant that answers a drive on its own time), realtime (the bench as cycle master on the wall
clock), follower (the real-time follower process), drive_timer (the drive keeping its own
1 kHz time in another process), vcan and vm (the same runs on SocketCAN, in a VM where the
kernel has no vcan), firmware_config (scenario -> hdc_config)."""
