"""The bench runners: what puts the plant and a drive on one CAN bus.

lockstep (the cycle-master run loop, simulated time), in_process_drive (the firmware through
cffi on a bus), sync_bus (the synchronous in-process python-can bus of the loopback lockstep),
loopback (the whole bench in one process, for the console), plant_node (the free-running,
paced plant and cycle master for a host that plays itself), realtime (the bench answering a
drive that keeps its own time: the one real-time run loop, and `python -m` the host run of
make realtime), follower (that loop as its own process), realtime_process (SCHED_FIFO,
mlockall, affinity, a frozen collector), drive_timer (the firmware library keeping its own
1 kHz time in another process), vcan and vm (the same runs on SocketCAN, in a VM where the
kernel has no vcan), firmware_config (scenario -> hdc_config)."""
