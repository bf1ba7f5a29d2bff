/* The Linux port's CAN driver: a raw SocketCAN socket bound to one interface by name, or a
 * frame pipe inherited from the parent ("fd:N", frame_pipe.h) where the host has no SocketCAN;
 * both carry one struct can_frame per read and write. */
#ifndef HDC_SOCKETCAN_H
#define HDC_SOCKETCAN_H

#include "drive.h"

/* Returns the socket, or -1 with a message on stderr saying what to check. */
int hdc_socketcan_open(const char *ifname);

/* 1: a frame was read into *frame; 0: nothing (not a classic data frame); -1: error (a frame
 * pipe whose other end is closed: errno EPIPE). */
int hdc_socketcan_read(int fd, hdc_can_frame *frame);

/* 0 on success, -1 on error (errno kept). */
int hdc_socketcan_write(int fd, const hdc_can_frame *frame);

#endif
