/* CAN input HAL: the DAQ frames, from SocketCAN or from UDP in the cannelloni format.
 * Both are drained without blocking once per step. */
#ifndef CAN_HAL_H
#define CAN_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "can_frame.h"
#include "cannelloni.h"

/* At most this many datagrams (UDP) or frames (SocketCAN) per poll: 3 kHz DAQ brings ~6
 * per step; the bound keeps a flood from stretching the step. */
#define CAN_HAL_MAX_DATAGRAMS_PER_POLL (256u)

typedef enum { CAN_HAL_NONE = 0, CAN_HAL_UDP, CAN_HAL_SOCKETCAN } can_hal_kind_t;

typedef struct {
    can_hal_kind_t kind;
    int fd;
    uint64_t frames; /* frames delivered, either transport */
    uint64_t read_errors;
    cannelloni_counters_t udp; /* UDP only */
} can_hal_t;

/* "udp:[ADDR:]PORT" or "socketcan:IFNAME". 0, or -1 with a reason in `err`. */
int can_hal_open(can_hal_t *h, const char *spec, char *err, size_t err_size);
/* Deliver every pending frame; never blocks. Returns frames delivered. */
int can_hal_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx);
/* Wait up to `timeout_ms` for input to become readable (lockstep catch-up). */
bool can_hal_wait_readable(const can_hal_t *h, int timeout_ms);
void can_hal_close(can_hal_t *h);

int can_hal_udp_open(can_hal_t *h, const char *addr, uint16_t port, char *err, size_t err_size);
int can_hal_udp_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx);
int can_hal_socketcan_open(can_hal_t *h, const char *ifname, char *err, size_t err_size);
int can_hal_socketcan_poll(can_hal_t *h, can_frame_sink_t sink, void *ctx);

#endif /* CAN_HAL_H */
