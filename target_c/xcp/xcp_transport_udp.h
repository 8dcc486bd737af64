/* XCP on Ethernet, UDP (ASAM XCP Part 3): framing and a non-blocking POSIX socket.
 *
 * Each XCP message is LEN:u16 CTR:u16 (little-endian) followed by LEN bytes of packet; a
 * datagram may hold several. The master's CTR is not checked (the standard leaves it to
 * the master); the slave numbers its own messages, responses and DTOs alike.
 *
 * The socket is served by xcp_udp_poll() from the real-time thread once per step: it reads
 * at most XCP_UDP_MAX_DATAGRAMS_PER_POLL datagrams without blocking, so the time it takes
 * per step is bounded whatever the master sends. */
#ifndef XCP_TRANSPORT_UDP_H
#define XCP_TRANSPORT_UDP_H

#include "xcp_slave.h"

#include <netinet/in.h>
#include <stddef.h>
#include <stdint.h>

#define XCP_UDP_HEADER 4u
#define XCP_UDP_MAX_DATAGRAM 1500u
#define XCP_UDP_MAX_DATAGRAMS_PER_POLL 8u
/* Deferred mode: frames queued between two flushes. 256 ms of 1 kHz DTOs: the sender
 * thread may be starved for a while (a loaded machine) without losing samples. */
#define XCP_UDP_TX_SLOTS 256u

/* One queued frame, with the peer it was addressed to when queued. */
typedef struct {
    struct sockaddr_in to;
    uint16_t size;
    uint8_t frame[XCP_UDP_HEADER + XCP_MAX_DTO];
} xcp_udp_slot_t;

typedef struct {
    int fd;
    int random_fd; /* /dev/urandom, opened at init for the seeds */
    struct sockaddr_in peer;
    uint8_t have_peer;
    uint16_t ctr;
    /* while serving a foreign source (DISARM, HELLO, PREEMPT) responses go to it */
    struct sockaddr_in reply_to;
    uint8_t reply_override;
    uint64_t reserved_until_ns; /* after a PREEMPT: only `peer` may CONNECT until then */
    uint8_t rx[XCP_UDP_MAX_DATAGRAM];
    uint8_t tx[XCP_UDP_HEADER + XCP_MAX_DTO];
    /* Deferred sending: a single-producer (real-time thread) single-consumer (flush)
     * ring, so the kernel's send path can run outside the step. */
    uint8_t deferred;
    uint32_t tx_head; /* written by the producer only */
    uint32_t tx_tail; /* written by the consumer only */
    uint32_t tx_ring_full;  /* frames dropped because the ring was full (producer) */
    uint32_t tx_send_errors; /* sendto failures (consumer) */
    xcp_udp_slot_t ring[XCP_UDP_TX_SLOTS];
} xcp_udp_t;

/* Bind a non-blocking UDP socket to addr:port ("127.0.0.1", "0.0.0.0", ...).
 * 0, or -1 with a message in err. */
int xcp_udp_initialize(xcp_udp_t *u, const char *addr, uint16_t port, char *err,
                       size_t err_size);

/* The UDP port actually bound (useful with port 0). */
uint16_t xcp_udp_port(const xcp_udp_t *u);

/* Fill the transport's callbacks into a slave configuration (send, random, clock). */
void xcp_udp_configure(xcp_udp_t *u, xcp_config_t *cfg);

/* Deferred mode (call before the first poll): every packet the slave sends is queued
 * instead of sent, and xcp_udp_flush() sends them. Flush from a lower-priority thread (or
 * late in the step): on loopback, sendto runs the receiver's side of the stack too and took
 * ~25 us per 520-byte DTO here, which the step then does not pay. Without this call the
 * slave sends inline, from the real-time thread. */
void xcp_udp_set_deferred(xcp_udp_t *u, int deferred);

/* Send what is queued; safe to call from one other thread concurrently with the real-time
 * thread's poll/event. Returns the number of frames sent. */
int xcp_udp_flush(xcp_udp_t *u);

/* Serve the link: read pending datagrams (bounded), hand their packets to the slave,
 * then run the slave's link supervision. Never blocks. */
void xcp_udp_poll(xcp_udp_t *u, xcp_slave_t *x, uint64_t now_ns);

/* Split one datagram into XCP packets and hand each to the slave. Framing errors (shorter
 * than a header, LEN 0, LEN past the end of the datagram) are counted and the rest of the
 * datagram dropped: after a bad LEN nothing that follows can be trusted. A second
 * GET_SEED/UNLOCK/PREEMPT in one datagram is dropped with the rest of it (counted in
 * key_cmds_dropped). Returns the number of packets handed on. No socket involved, so
 * tests can feed it directly. */
int xcp_eth_dispatch(xcp_slave_t *x, const uint8_t *dgram, size_t size, uint64_t now_ns);

/* CLOCK_MONOTONIC in ns. */
uint64_t xcp_udp_now_ns(void);

/* Close the socket. In deferred mode stop (join) the flushing thread first. */
void xcp_udp_terminate(xcp_udp_t *u);

#endif /* XCP_TRANSPORT_UDP_H */
