#define _DEFAULT_SOURCE
#include "socketcan.h"
#include "frame_pipe.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

int hdc_socketcan_open(const char *ifname)
{
    struct sockaddr_can addr;
    struct ifreq ifr;
    int fd;
    if (hdc_frame_pipe_named(ifname)) {
        return hdc_frame_pipe_open(ifname); /* no SocketCAN here: the parent's socketpair */
    }
    if (strlen(ifname) >= sizeof(ifr.ifr_name)) {
        (void)fprintf(stderr, "hdc-drive: interface name '%s' is too long\n", ifname);
        return -1;
    }
    fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        (void)fprintf(stderr, "hdc-drive: cannot open a CAN socket (%s): does this kernel have "
                        "SocketCAN? (modprobe can_raw)\n", strerror(errno));
        return -1;
    }
    (void)memset(&ifr, 0, sizeof(ifr));
    (void)strncpy(ifr.ifr_name, ifname, sizeof(ifr.ifr_name) - 1U);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        (void)fprintf(stderr, "hdc-drive: no CAN interface '%s' (%s): create it, e.g. "
                        "`ip link add dev %s type vcan && ip link set up %s`\n",
                ifname, strerror(errno), ifname, ifname);
        (void)close(fd);
        return -1;
    }
    (void)memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
        (void)fprintf(stderr, "hdc-drive: cannot bind to '%s' (%s)\n", ifname, strerror(errno));
        (void)close(fd);
        return -1;
    }
    return fd;
}

int hdc_socketcan_read(int fd, hdc_can_frame *frame)
{
    struct can_frame cf;
    const ssize_t n = read(fd, &cf, sizeof(cf));
    unsigned i;
    if (n < 0) {
        return ((errno == EINTR) || (errno == EAGAIN)) ? 0 : -1;
    }
    if (n == 0) {
        errno = EPIPE; /* a frame pipe whose other end closed: the bus is gone (raw CAN never reads 0) */
        return -1;
    }
    if (((size_t)n != sizeof(cf))
        || ((cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0U)
        || (cf.can_dlc > 8U)) {
        return 0; /* only classic 11-bit data frames are ours */
    }
    frame->id = cf.can_id & CAN_SFF_MASK;
    frame->dlc = cf.can_dlc;
    for (i = 0U; i < 8U; ++i) {
        frame->data[i] = (i < cf.can_dlc) ? cf.data[i] : 0U;
    }
    return 1;
}

int hdc_socketcan_write(int fd, const hdc_can_frame *frame)
{
    struct can_frame cf;
    (void)memset(&cf, 0, sizeof(cf));
    cf.can_id = frame->id & CAN_SFF_MASK;
    cf.can_dlc = frame->dlc;
    (void)memcpy(cf.data, frame->data, frame->dlc);
    /* send, not write: a frame pipe whose reader is gone gives EPIPE, not a SIGPIPE death */
    return (send(fd, &cf, sizeof(cf), MSG_NOSIGNAL) == (ssize_t)sizeof(cf)) ? 0 : -1;
}
