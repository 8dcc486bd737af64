/* CAN input HAL: the DAQ frames, from SocketCAN or from UDP in the cannelloni format.
 * Both are drained without blocking once per step. */
#ifndef CAN_HAL_H
#define CAN_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "can_frame.h"
#include "cannelloni.h"
#include <netinet/in.h>

/* The input's budget per step counts WORK, not datagrams: bytes copied out of the kernel
 * (every datagram costs at least CAN_HAL_DATAGRAM_COST_BYTES, its system call) and frames
 * delivered. A 3 kHz DAQ brings ~6 frames and ~100 bytes per step; a flood meets the budget
 * and waits, and what the kernel cannot queue it drops. */
#define CAN_HAL_MAX_DATAGRAMS_PER_POLL (256u) /* SocketCAN: frames per poll */
#define CAN_HAL_BUDGET_BYTES (16384u)
#define CAN_HAL_BUDGET_FRAMES (128u)
#define CAN_HAL_DATAGRAM_COST_BYTES (256u)
/* Cannelloni fills at most one Ethernet frame: anything longer is not a DAQ datagram, and
 * only its first bytes are ever copied (MSG_TRUNC tells the real length). */
#define CAN_HAL_MAX_DATAGRAM_BYTES (1472u)

/* Who may feed the DAQ: `udp:[ADDR:]PORT=PEER[:PEERPORT]` names the sender (any port of
 * PEER when PEERPORT is absent or 0); without it the first sender is learnt and kept. Any
 * other source is dropped and counted. A second stream from the peer's own address shows
 * in the cannelloni sequence numbers: a repeated or backward seq_no is an anomaly. */
typedef struct {
    struct sockaddr_in addr; /* port 0: any port of the address */
    bool known; /* from the spec, or learnt from the first datagram */
    bool have_seq;
    uint8_t last_seq;
    bool anomaly_step; /* an anomaly since the supervisor last looked: DAQ_INTEGRITY */
    uint64_t foreign_datagrams;
    uint64_t seq_anomalies;
} can_udp_peer_t;

typedef enum { CAN_HAL_NONE = 0, CAN_HAL_UDP, CAN_HAL_SOCKETCAN } can_hal_kind_t;

typedef struct {
    can_hal_kind_t kind;
    int fd;
    uint64_t frames; /* frames delivered, either transport */
    uint64_t read_errors;
    cannelloni_counters_t udp; /* UDP only */
    can_udp_peer_t udp_peer;
    uint64_t oversize_datagrams; /* longer than CAN_HAL_MAX_DATAGRAM_BYTES: dropped unparsed */
    uint64_t budget_exhausted; /* steps that left input queued for the next one */
    uint64_t bytes_in;
} can_hal_t;

/* "udp:[ADDR:]PORT[=PEER[:PEERPORT]]" or "socketcan:IFNAME". 0, or -1 with a reason. */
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
