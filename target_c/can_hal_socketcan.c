/* SocketCAN raw socket: the real bus on a Linux target (can0, vcan0). Compiles anywhere
 * with Linux headers; needs a kernel with AF_CAN to open. */
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "can_hal.h"

int can_hal_socketcan_open(can_hal_t *h, const char *ifname, char *err, size_t err_size)
{
    const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        snprintf(err, err_size, "socketcan:%s: socket(PF_CAN): %s", ifname, strerror(errno));
        return -1;
    }
    const unsigned index = if_nametoindex(ifname);
    if (index == 0u) {
        snprintf(err, err_size, "socketcan:%s: no such interface", ifname);
        close(fd);
        return -1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)index;
    const int flags = fcntl(fd, F_GETFL, 0);
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0 || flags < 0 ||
        fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
        snprintf(err, err_size, "socketcan:%s: bind: %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    h->kind = CAN_HAL_SOCKETCAN;
    h->fd = fd;
    return 0;
}

int can_hal_socketcan_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx)
{
    int delivered = 0;
    for (uint32_t i = 0u; i < CAN_HAL_MAX_DATAGRAMS_PER_POLL; ++i) {
        struct can_frame raw;
        const ssize_t n = read(h->fd, &raw, sizeof raw);
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                h->read_errors++;
            }
            break;
        }
        if ((size_t)n != sizeof raw || (raw.can_id & CAN_ERR_FLAG) != 0u) {
            continue;
        }
        can_frame_t f;
        memset(&f, 0, sizeof f);
        f.extended = (raw.can_id & CAN_EFF_FLAG) != 0u;
        f.rtr = (raw.can_id & CAN_RTR_FLAG) != 0u;
        f.id = raw.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
        f.len = raw.can_dlc > 8u ? 8u : raw.can_dlc;
        memcpy(f.data, raw.data, f.len);
        sink(ctx, &f);
        h->frames++;
        delivered++;
    }
    return delivered;
}
