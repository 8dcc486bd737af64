#include "can_hal.h"

#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "net_util.h"

/* "ADDR[:PORT]": the DAQ's sender; port 0 (or none) accepts any port of ADDR. */
static int parse_peer(const char *text, can_udp_peer_t *peer)
{
    char with_port[96];
    const int n = snprintf(with_port, sizeof with_port, strchr(text, ':') ? "%s" : "%s:0", text);
    if (n < 0 || (size_t)n >= sizeof with_port
        || net_parse_endpoint(with_port, "0.0.0.0", &peer->addr) != 0) {
        return -1;
    }
    peer->known = true;
    return 0;
}

int can_hal_open(can_hal_t *h, const char *spec, char *err, size_t err_size)
{
    const can_hal_t zero = {0};
    *h = zero;
    h->fd = -1;
    if (strncmp(spec, "udp:", 4) == 0) {
        struct sockaddr_in where;
        char bind_text[96];
        const char *peer = strchr(spec + 4, '=');
        const size_t n = peer != NULL ? (size_t)(peer - (spec + 4)) : strlen(spec + 4);
        if (n >= sizeof bind_text) {
            snprintf(err, err_size, "--can %s: expected udp:[ADDR:]PORT[=PEER[:PORT]]", spec);
            return -1;
        }
        memcpy(bind_text, spec + 4, n);
        bind_text[n] = '\0';
        if (net_parse_endpoint(bind_text, "0.0.0.0", &where) != 0
            || (peer != NULL && parse_peer(peer + 1, &h->udp_peer) != 0)) {
            snprintf(err, err_size, "--can %s: expected udp:[ADDR:]PORT[=PEER[:PORT]]", spec);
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
