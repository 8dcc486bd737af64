/* CAN over UDP, cannelloni format: works on any machine, bridges to a real bus through
 * cannelloni, and is what the tests and the virtual wind tunnel use. */
#include <errno.h>
#include <sys/socket.h>

#include "can_hal.h"

static bool same_peer(const can_udp_peer_t *p, const struct sockaddr_in *from)
{
    return p->addr.sin_addr.s_addr == from->sin_addr.s_addr
           && (p->addr.sin_port == 0u || p->addr.sin_port == from->sin_port);
}

/* Only the configured (or the first) sender feeds the DAQ. */
static bool accept_source(can_udp_peer_t *p, const struct sockaddr_in *from)
{
    if (!p->known) {
        p->addr = *from; /* learnt: the first sender owns the input until the target restarts */
        p->known = true;
    }
    if (!same_peer(p, from)) {
        p->foreign_datagrams++;
        return false;
    }
    return true;
}

/* One stream counts up by one per datagram (a lost datagram is a forward jump); a repeated
 * or backward seq_no means a second stream interleaves with it. */
static void check_sequence(can_udp_peer_t *p, uint8_t seq)
{
    const uint8_t ahead = (uint8_t)(seq - p->last_seq);
    if (p->have_seq && (ahead == 0u || ahead >= 128u)) {
        p->seq_anomalies++;
        p->anomaly_step = true;
    }
    p->last_seq = seq;
    p->have_seq = true;
}

int can_hal_udp_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx)
{
    /* static: one datagram buffer for the process, no stack spike in the 1 kHz task */
    static uint8_t datagram[CAN_HAL_MAX_DATAGRAM_BYTES + 1u];
    int delivered = 0;
    uint32_t bytes = 0u;
    while (bytes < CAN_HAL_BUDGET_BYTES && (uint32_t)delivered < CAN_HAL_BUDGET_FRAMES) {
        struct sockaddr_in from;
        socklen_t from_len = sizeof from;
        /* MSG_TRUNC: the real length back, only the buffer's worth copied */
        const ssize_t n = recvfrom(h->fd, datagram, sizeof datagram, MSG_TRUNC,
                                   (struct sockaddr *)&from, &from_len);
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                h->read_errors++;
            }
            return delivered;
        }
        const size_t copied = (size_t)n < sizeof datagram ? (size_t)n : sizeof datagram;
        bytes += (uint32_t)copied + CAN_HAL_DATAGRAM_COST_BYTES;
        h->bytes_in += (uint64_t)n;
        if (from_len != sizeof from || !accept_source(&h->udp_peer, &from)) {
            continue;
        }
        if ((size_t)n > CAN_HAL_MAX_DATAGRAM_BYTES) {
            h->oversize_datagrams++;
            continue;
        }
        const int got = cannelloni_parse(datagram, (size_t)n, sink, ctx, &h->udp);
        if (got >= 0) {
            check_sequence(&h->udp_peer, datagram[2]);
        }
        if (got > 0) {
            delivered += got;
            h->frames += (uint64_t)got;
        }
    }
    h->budget_exhausted++; /* the rest waits for the next step (or the kernel drops it) */
    return delivered;
}
