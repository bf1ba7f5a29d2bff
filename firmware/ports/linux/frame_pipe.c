/* The frame pipe (see frame_pipe.h). */
#define _DEFAULT_SOURCE
#include "frame_pipe.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>

static const char FD_PREFIX[] = "fd:";

bool hdc_frame_pipe_named(const char *name)
{
    return (name != NULL) && (strncmp(name, FD_PREFIX, sizeof(FD_PREFIX) - 1U) == 0);
}

int hdc_frame_pipe_open(const char *spec)
{
    struct stat st;
    const char *digits;
    char *end = NULL;
    long n;
    int fd;
    int type = 0;
    int domain = 0;
    socklen_t len = (socklen_t)sizeof(type);
    if (!hdc_frame_pipe_named(spec)) {
        (void)fprintf(stderr, "frame pipe: '%s' is not of the form fd:N\n", (spec != NULL) ? spec : "");
        return -1;
    }
    digits = &spec[sizeof(FD_PREFIX) - 1U];
    errno = 0;
    n = strtol(digits, &end, 10);
    if ((errno != 0) || (end == digits) || (*end != '\0') || (n < 0) || (n > 65535L)) {
        (void)fprintf(stderr, "frame pipe: '%s': N must be a descriptor number\n", spec);
        return -1;
    }
    fd = (int)n;
    if ((fstat(fd, &st) != 0) || !S_ISSOCK(st.st_mode)) {
        (void)fprintf(stderr, "frame pipe: descriptor %d is not an open socket: start the process "
                        "with one end of socketpair(AF_UNIX, SOCK_SEQPACKET) inherited as it\n", fd);
        return -1;
    }
    if ((getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0) || (type != SOCK_SEQPACKET)) {
        (void)fprintf(stderr, "frame pipe: descriptor %d is not a SOCK_SEQPACKET socket\n", fd);
        return -1;
    }
    len = (socklen_t)sizeof(domain);
    if ((getsockopt(fd, SOL_SOCKET, SO_DOMAIN, &domain, &len) != 0) || (domain != AF_UNIX)) {
        (void)fprintf(stderr, "frame pipe: descriptor %d is not an AF_UNIX socket\n", fd);
        return -1;
    }
    /* a CAN bus keeps working across a reset: the descriptor must survive the exec */
    if (fcntl(fd, F_SETFD, 0) != 0) {
        (void)fprintf(stderr, "frame pipe: descriptor %d: %s\n", fd, strerror(errno));
        return -1;
    }
    return fd;
}
