/* CAN frames over an inherited SOCK_SEQPACKET socket: the transport of hdc-boot and hdc-drive
 * on hosts without SocketCAN (this machine, CI). The parent (hil/bench/boot_bench.py, a test)
 * makes a socketpair, keeps one end as a python-can bus (hil/bench/frame_pipe.py) and hands the
 * other to the process as `--interface fd:N`; an exec (hdc-boot -> hdc-drive -> hdc-boot: an
 * ECU reset) keeps it, a SIGKILL (a power cut) closes it, so the parent sees the bus go quiet.
 *
 * One record per frame, the host's own struct can_frame (16 bytes: id, dlc, 3 pad, 8 data), so
 * the port reads and writes a frame pipe and a raw CAN socket with the same code and python-can's
 * socketcan layout applies on the other end. SEQPACKET keeps record boundaries and reports the
 * peer's close as a zero-length read. */
#ifndef HDC_FRAME_PIPE_H
#define HDC_FRAME_PIPE_H

#include <stdbool.h>

/* True when name is a frame pipe spec ("fd:" then a descriptor number), not an interface name. */
bool hdc_frame_pipe_named(const char *name);

/* The descriptor of spec "fd:N" once checked to be an open AF_UNIX SOCK_SEQPACKET socket, or
 * -1 with a message on stderr saying what is wrong. The descriptor stays inheritable across
 * exec (the reset path needs it), and its owner never closes it before an exec. */
int hdc_frame_pipe_open(const char *spec);

#endif
