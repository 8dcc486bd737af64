/* XCP on Ethernet, UDP or TCP (ASAM XCP Part 3): framing and non-blocking POSIX sockets.
 *
 * Each XCP message is LEN:u16 CTR:u16 (little-endian) followed by LEN bytes of packet; a
 * datagram may hold several. The master's CTR is not checked (the standard leaves it to
 * the master); the slave numbers its own messages, responses and DTOs alike.
 *
 * The socket is served by xcp_udp_poll() from the real-time thread once per step: it reads
 * at most XCP_UDP_MAX_DATAGRAMS_PER_POLL datagrams without blocking, so the time it takes
 * per step is bounded whatever the master sends.
 *
 * TCP (xcp_tcp_initialize, xcp_transport_tcp.c) is the same protocol over a byte stream, for
 * labs that prefer it: the same LEN:u16 CTR:u16 framing, the same seed & key and session
 * rules, and the same work bound per step (bytes and messages, not connections). */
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

/* XCP on TCP: a few connections at once, so that a master that holds the link (a squatter)
 * cannot keep a keyed host from reaching it to PREEMPT, or anyone from sending DISARM. One
 * connection is the session's master; the others are served like foreign UDP sources. */
#define XCP_TCP_MAX_CONNS 4u
#define XCP_TCP_ACCEPTS_PER_POLL 2u
/* Per step, over all connections: as many bytes as XCP_UDP_MAX_DATAGRAMS_PER_POLL full
 * datagrams, and at most this many messages. A flood fills the kernel's buffers and TCP's
 * flow control stops the sender; the step reads no more than this. */
#define XCP_TCP_RX_BYTES_PER_POLL (XCP_UDP_MAX_DATAGRAMS_PER_POLL * XCP_UDP_MAX_DATAGRAM)
#define XCP_TCP_MSGS_PER_POLL 64u
/* A master that does not read: its frames wait here (whole frames only, so a full socket
 * never cuts one and the stream stays framed); what does not fit is dropped and counted. */
#define XCP_TCP_TX_BYTES 65536u

enum { XCP_TCP_FREE = 0, XCP_TCP_OPEN = 1, XCP_TCP_CLOSING = 2 };

typedef struct {
    int fd;
    uint32_t state; /* XCP_TCP_*; the real-time thread opens, the consumer frees (atomics) */
    struct sockaddr_in peer;
    uint64_t opened_ns;
    uint32_t rx_fill;                   /* real-time thread only */
    uint8_t rx[XCP_UDP_MAX_DATAGRAM];   /* one message at most this long, framed */
    uint32_t tx_fill;                   /* consumer (flush, or inline: the one thread) only */
    uint8_t tx[XCP_TCP_TX_BYTES];
} xcp_tcp_conn_t;

typedef struct {
    uint8_t enabled;
    int listen_fd;
    int pending_fd;             /* accepted, waiting for a slot (-1: none) */
    struct sockaddr_in pending_peer;
    uint32_t next;              /* round robin: where the next poll starts reading */
    uint32_t accepted;
    uint32_t evicted;           /* connections closed to make room for a new one */
    uint32_t closed;            /* by the peer, or for an error or bad framing */
    uint32_t framing_errors;
    uint32_t tx_dropped;        /* frames that did not fit a connection's output buffer */
    uint32_t budget_deferred;   /* polls that left input for the next step (work budget) */
    xcp_tcp_conn_t conns[XCP_TCP_MAX_CONNS];
} xcp_tcp_t;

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
    xcp_tcp_t tcp; /* tcp.enabled: the TCP transport instead of the UDP socket */
} xcp_udp_t;

/* Bind a non-blocking UDP socket to addr:port ("127.0.0.1", "0.0.0.0", ...).
 * 0, or -1 with a message in err. */
int xcp_udp_initialize(xcp_udp_t *u, const char *addr, uint16_t port, char *err,
                       size_t err_size);

/* The same on TCP: a non-blocking listening socket on addr:port. Every other function
 * (configure, deferred, flush, poll, port, terminate) then serves TCP. */
int xcp_tcp_initialize(xcp_udp_t *u, const char *addr, uint16_t port, char *err,
                       size_t err_size);

/* The UDP (or TCP) port actually bound (useful with port 0). */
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
 * key_cmds_dropped). While the session has nothing unlocked, only the first message of a
 * datagram is handled (no reply flood towards a spoofed source). Returns the number of
 * packets handed on. No socket involved, so tests can feed it directly. */
int xcp_eth_dispatch(xcp_slave_t *x, const uint8_t *dgram, size_t size, uint64_t now_ns);

/* One datagram (or one TCP message, framed) from `from`: the master's, or served as a
 * foreign source's (DISARM, HELLO, PREEMPT), pre-emption and DISARM source kept. */
void xcp_eth_serve(xcp_udp_t *u, xcp_slave_t *x, const struct sockaddr_in *from,
                   const uint8_t *data, size_t n, uint64_t now_ns);

/* TCP internals (xcp_transport_tcp.c), called through the functions above. */
void xcp_tcp_poll(xcp_udp_t *u, xcp_slave_t *x, uint64_t now_ns);
int xcp_tcp_flush(xcp_udp_t *u);
int xcp_tcp_send_now(xcp_udp_t *u, const struct sockaddr_in *to, const uint8_t *packet,
                     uint16_t size);
void xcp_tcp_terminate(xcp_udp_t *u);

/* CLOCK_MONOTONIC in ns. */
uint64_t xcp_udp_now_ns(void);

/* Close the socket. In deferred mode stop (join) the flushing thread first. */
void xcp_udp_terminate(xcp_udp_t *u);

#endif /* XCP_TRANSPORT_UDP_H */
