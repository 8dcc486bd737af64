#include "can_hal.h"

#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "net_util.h"

int can_hal_open(can_hal_t *h, const char *spec, char *err, size_t err_size)
{
    const can_hal_t zero = {0};
    *h = zero;
    h->fd = -1;
    if (strncmp(spec, "udp:", 4) == 0) {
        struct sockaddr_in where;
        if (net_parse_endpoint(spec + 4, "0.0.0.0", &where) != 0) {
            snprintf(err, err_size, "--can %s: expected udp:[ADDR:]PORT", spec);
            return -1;
        }
        h->kind = CAN_HAL_UDP;
        h->fd = net_udp_bind(&where, err, err_size);
        return h->fd < 0 ? -1 : 0;
    }
    if (strncmp(spec, "socketcan:", 10) == 0) {
        return can_hal_socketcan_open(h, spec + 10, err, err_size);
    }
    snprintf(err, err_size, "--can %s: expected udp:[ADDR:]PORT or socketcan:IFNAME", spec);
    return -1;
}

int can_hal_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx)
{
    switch (h->kind) {
    case CAN_HAL_UDP:
        return can_hal_udp_poll(h, sink, ctx);
    case CAN_HAL_SOCKETCAN:
        return can_hal_socketcan_poll(h, sink, ctx);
    case CAN_HAL_NONE:
    default:
        return 0;
    }
}

bool can_hal_wait_readable(const can_hal_t *h, int timeout_ms)
{
    struct pollfd p = {.fd = h->fd, .events = POLLIN, .revents = 0};
    return h->fd >= 0 && poll(&p, 1, timeout_ms) > 0;
}

void can_hal_close(can_hal_t *h)
{
    if (h->fd >= 0) {
        close(h->fd);
    }
    h->fd = -1;
    h->kind = CAN_HAL_NONE;
}
