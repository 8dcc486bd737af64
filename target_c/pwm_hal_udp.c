/* PWM over UDP: the four duty cycles each step, for the virtual wind tunnel. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>

#include "net_util.h"
#include "pwm_hal.h"

int pwm_hal_udp_open(pwm_hal_t *h, const char *endpoint, char *err, size_t err_size)
{
    if (net_parse_endpoint(endpoint, "127.0.0.1", &h->udp_dest) != 0) {
        snprintf(err, err_size, "--pwm udp:%s: expected udp:HOST:PORT", endpoint);
        return -1;
    }
    h->udp_fd = net_udp_sender(err, err_size);
    if (h->udp_fd < 0) {
        return -1;
    }
    h->kind = PWM_HAL_UDP;
    return 0;
}

static void put_u32_be(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

int pwm_hal_udp_write(pwm_hal_t *h, const uint32_t duty_ns[PWM_HAL_N_CHANNELS])
{
    uint8_t msg[PWM_HAL_UDP_SIZE];
    put_u32_be(msg, PWM_HAL_UDP_MAGIC);
    put_u32_be(msg + 4, h->step++);
    put_u32_be(msg + 8, h->period_ns);
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        put_u32_be(msg + 12u + 4u * i, duty_ns[i]);
        h->last_duty_ns[i] = duty_ns[i];
    }
    const ssize_t n = sendto(h->udp_fd, msg, sizeof msg, 0, (const struct sockaddr *)&h->udp_dest,
                             sizeof h->udp_dest);
    /* an unconnected UDP peer that is not listening yet is not a write error */
    return n == (ssize_t)sizeof msg || errno == ECONNREFUSED ? 0 : -errno;
}
