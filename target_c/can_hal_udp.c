/* CAN over UDP, cannelloni format: works on any machine, bridges to a real bus through
 * cannelloni, and is what the tests and the virtual wind tunnel use. */
#include <errno.h>
#include <sys/socket.h>

#include "can_hal.h"

int can_hal_udp_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx)
{
    /* static: one datagram buffer for the process, no stack spike in the 1 kHz task */
    static uint8_t datagram[65536];
    int delivered = 0;
    /* bounded: a flooded port must not stretch the step; the rest waits for the next one */
    for (uint32_t i = 0u; i < CAN_HAL_MAX_DATAGRAMS_PER_POLL; ++i) {
        const ssize_t n = recv(h->fd, datagram, sizeof datagram, 0);
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                h->read_errors++;
            }
            break;
        }
        const int got = cannelloni_parse(datagram, (size_t)n, sink, ctx, &h->udp);
        if (got > 0) {
            delivered += got;
            h->frames += (uint64_t)got;
        }
    }
    return delivered;
}
