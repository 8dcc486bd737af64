/* XCP on TCP (ASAM XCP Part 3): the UDP transport's rules over a byte stream.
 *
 * Each complete message (LEN:u16 CTR:u16 packet) read from a connection is handed to
 * xcp_eth_serve() as if it were a datagram of one message from that connection's address:
 * the connected master's messages go to the slave, every other connection is a foreign
 * source (DISARM, HELLO, PREEMPT only), exactly as on UDP. What TCP changes:
 *  - at most one GET_SEED/UNLOCK/PREEMPT per connection and step: the rest of that
 *    connection's input waits for the next step (on UDP: one per datagram);
 *  - a bad LEN (0, or longer than a datagram could be) loses the framing for good: that
 *    connection is closed (on UDP only the rest of the datagram is dropped);
 *  - when the master's connection closes, its session ends: in ARMED/ACTIVE that is the
 *    HOST_LINK fault (the safe direction; an unsupervised session needs the heartbeat);
 *  - output is whole frames in a per-connection buffer, written without blocking: a master
 *    that stops reading loses frames (counted), never the step's time.
 * The work per step is bounded in bytes and messages over all connections together
 * (XCP_TCP_RX_BYTES_PER_POLL, XCP_TCP_MSGS_PER_POLL), so neither a flood nor a stalled
 * connection can stretch the step. */
#include "xcp_transport_udp.h"

#include "xcp_internal.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

static uint32_t conn_state(const xcp_tcp_conn_t *c)
{
    return __atomic_load_n(&c->state, __ATOMIC_ACQUIRE);
}

static void set_state(xcp_tcp_conn_t *c, uint32_t state)
{
    __atomic_store_n(&c->state, state, __ATOMIC_RELEASE);
}

static int same_addr(const struct sockaddr_in *a, const struct sockaddr_in *b)
{
    return a->sin_addr.s_addr == b->sin_addr.s_addr && a->sin_port == b->sin_port;
}

static int fail(char *err, size_t err_size, const char *what)
{
    if (err != NULL && err_size > 0u) {
        snprintf(err, err_size, "xcp tcp: %s: %s", what, strerror(errno));
    }
    return -1;
}

int xcp_tcp_initialize(xcp_udp_t *u, const char *addr, uint16_t port, char *err,
                       size_t err_size)
{
    struct sockaddr_in sa;
    const int one = 1;
    memset(u, 0, sizeof *u);
    u->fd = -1;
    u->tcp.listen_fd = -1;
    u->tcp.pending_fd = -1;
    u->tcp.enabled = 1u;
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        u->tcp.conns[i].fd = -1;
    }
    u->random_fd = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
    if (u->random_fd < 0) {
        return fail(err, err_size, "/dev/urandom");
    }
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_port = htons(port);
    if (inet_pton(AF_INET, addr, &sa.sin_addr) != 1) {
        errno = EINVAL;
        return fail(err, err_size, addr);
    }
    u->tcp.listen_fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (u->tcp.listen_fd < 0) {
        return fail(err, err_size, "socket");
    }
    (void)setsockopt(u->tcp.listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(u->tcp.listen_fd, (const struct sockaddr *)&sa, sizeof sa) != 0) {
        return fail(err, err_size, "bind");
    }
    if (listen(u->tcp.listen_fd, (int)XCP_TCP_MAX_CONNS) != 0) {
        return fail(err, err_size, "listen");
    }
    return 0;
}

/* Closing happens in two halves: the real-time thread stops using the connection
 * (CLOSING), the consumer of the output closes the descriptor and frees the slot, so a
 * descriptor is never closed while the other thread writes to it. */
static void start_close(xcp_tcp_t *t, xcp_tcp_conn_t *c)
{
    (void)shutdown(c->fd, SHUT_RDWR);
    t->closed++;
    set_state(c, XCP_TCP_CLOSING);
}

static void reap(xcp_tcp_t *t)
{
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        xcp_tcp_conn_t *c = &t->conns[i];
        if (conn_state(c) == XCP_TCP_CLOSING) {
            close(c->fd);
            c->fd = -1;
            c->tx_fill = 0u;
            set_state(c, XCP_TCP_FREE);
        }
    }
}

/* The master's connection is gone: so is its session (nobody left to tell). */
static void lost(xcp_udp_t *u, xcp_slave_t *x, xcp_tcp_conn_t *c)
{
    if (u->have_peer && same_addr(&u->peer, &c->peer)) {
        if (xcp_is_connected(x)) {
            xcp_end_session(x);
        }
        u->have_peer = 0u;
    }
    start_close(&u->tcp, c);
}

static xcp_tcp_conn_t *free_slot(xcp_tcp_t *t, int *closing)
{
    *closing = 0;
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        const uint32_t s = conn_state(&t->conns[i]);
        if (s == XCP_TCP_FREE) {
            return &t->conns[i];
        }
        *closing |= s == XCP_TCP_CLOSING;
    }
    return NULL;
}

/* All slots taken: close the oldest connection that is not the master's, so a holder of
 * idle connections cannot keep the keyed host (PREEMPT) or a DISARM out. */
static void evict_oldest(xcp_udp_t *u, xcp_slave_t *x)
{
    xcp_tcp_conn_t *oldest = NULL;
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        xcp_tcp_conn_t *c = &u->tcp.conns[i];
        const int master = u->have_peer && same_addr(&u->peer, &c->peer);
        if (conn_state(c) == XCP_TCP_OPEN && !master
            && (oldest == NULL || c->opened_ns < oldest->opened_ns)) {
            oldest = c;
        }
    }
    if (oldest != NULL) {
        u->tcp.evicted++;
        lost(u, x, oldest);
    }
}

/* A new connection is taken from the kernel into `pending` first; it gets a slot when one
 * is free (an evicted one is free once the output's consumer has closed it: a step later). */
static void accept_new(xcp_udp_t *u, xcp_slave_t *x, uint64_t now_ns)
{
    xcp_tcp_t *t = &u->tcp;
    for (uint32_t i = 0u; i < XCP_TCP_ACCEPTS_PER_POLL; ++i) {
        int closing = 0;
        const int one = 1;
        if (t->pending_fd < 0) {
            socklen_t len = sizeof t->pending_peer;
            const int fd = accept(t->listen_fd, (struct sockaddr *)&t->pending_peer, &len);
            if (fd < 0) {
                return;
            }
            /* accept() (C99 + POSIX, no accept4): non-blocking and close-on-exec here */
            if (len != sizeof t->pending_peer || t->pending_peer.sin_family != AF_INET
                || fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK) != 0
                || fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) {
                close(fd);
                continue;
            }
            t->pending_fd = fd;
        }
        xcp_tcp_conn_t *c = free_slot(t, &closing);
        if (c == NULL) {
            if (!closing) {
                evict_oldest(u, x);
            }
            return;
        }
        (void)setsockopt(t->pending_fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        c->fd = t->pending_fd;
        c->peer = t->pending_peer;
        c->opened_ns = now_ns;
        c->rx_fill = 0u;
        c->tx_fill = 0u;
        t->pending_fd = -1;
        t->accepted++;
        set_state(c, XCP_TCP_OPEN); /* publishes fd and peer to the consumer */
    }
}

/* Hand the complete messages at the front of c->rx on, within the budget. 1 if this
 * connection must stop for this step (a key command, the budget), else 0; -1 on bad
 * framing (the connection is then closed by the caller). */
static int serve_messages(xcp_udp_t *u, xcp_slave_t *x, xcp_tcp_conn_t *c, uint64_t now_ns,
                          uint32_t *msgs)
{
    uint32_t pos = 0u;
    int stop = 0;
    while (!stop && c->rx_fill - pos >= XCP_UDP_HEADER) {
        const uint32_t len = (uint32_t)(c->rx[pos] | (c->rx[pos + 1u] << 8));
        const uint32_t frame = XCP_UDP_HEADER + len;
        if (len == 0u || frame > sizeof c->rx) {
            u->tcp.framing_errors++;
            return -1;
        }
        if (c->rx_fill - pos < frame) {
            break; /* the rest of it comes later */
        }
        if (*msgs >= XCP_TCP_MSGS_PER_POLL) {
            stop = 1;
            break;
        }
        stop = xcp_is_key_command(&c->rx[pos + XCP_UDP_HEADER], len);
        xcp_eth_serve(u, x, &c->peer, &c->rx[pos], frame, now_ns);
        (*msgs)++;
        pos += frame;
    }
    memmove(c->rx, &c->rx[pos], c->rx_fill - pos);
    c->rx_fill -= pos;
    return stop;
}

/* Read what fits (buffer and budget), then serve it. */
static void serve_conn(xcp_udp_t *u, xcp_slave_t *x, xcp_tcp_conn_t *c, uint64_t now_ns,
                       uint32_t *bytes_left, uint32_t *msgs)
{
    int rc = serve_messages(u, x, c, now_ns, msgs); /* what waited since the last step */
    if (rc == 0 && *bytes_left > 0u && c->rx_fill < sizeof c->rx) {
        uint32_t room = (uint32_t)sizeof c->rx - c->rx_fill;
        room = room < *bytes_left ? room : *bytes_left;
        const ssize_t n = recv(c->fd, &c->rx[c->rx_fill], room, MSG_DONTWAIT);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
            lost(u, x, c); /* closed by the peer, or reset */
            return;
        }
        if (n > 0) {
            c->rx_fill += (uint32_t)n;
            *bytes_left -= (uint32_t)n;
            rc = serve_messages(u, x, c, now_ns, msgs);
        }
    }
    if (rc < 0) {
        lost(u, x, c);
    } else if (rc > 0) {
        u->tcp.budget_deferred++;
    }
}

void xcp_tcp_poll(xcp_udp_t *u, xcp_slave_t *x, uint64_t now_ns)
{
    uint32_t bytes_left = XCP_TCP_RX_BYTES_PER_POLL;
    uint32_t msgs = 0u;
    if (!u->deferred) {
        reap(&u->tcp); /* inline mode: this thread is also the output's consumer */
    }
    accept_new(u, x, now_ns);
    /* round robin: under the budget, every connection gets its turn to be first */
    for (uint32_t k = 0u; k < XCP_TCP_MAX_CONNS; ++k) {
        xcp_tcp_conn_t *c = &u->tcp.conns[(u->tcp.next + k) % XCP_TCP_MAX_CONNS];
        if (conn_state(c) == XCP_TCP_OPEN) {
            serve_conn(u, x, c, now_ns, &bytes_left, &msgs);
        }
    }
    u->tcp.next = (u->tcp.next + 1u) % XCP_TCP_MAX_CONNS;
}

/* Consumer side: write as much of the connection's output as the socket takes now. */
static void write_out(xcp_tcp_t *t, xcp_tcp_conn_t *c)
{
    if (c->tx_fill == 0u) {
        return;
    }
    const ssize_t n = send(c->fd, c->tx, c->tx_fill, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) {
        memmove(c->tx, &c->tx[n], c->tx_fill - (uint32_t)n);
        c->tx_fill -= (uint32_t)n;
    } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        t->tx_dropped++; /* the reader sees the error and closes it */
        c->tx_fill = 0u;
    }
}

/* Queue one whole frame on the connection to `to` and write what the socket takes. */
static int put_frame(xcp_tcp_t *t, const struct sockaddr_in *to, const uint8_t *frame,
                     uint32_t size)
{
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        xcp_tcp_conn_t *c = &t->conns[i];
        if (conn_state(c) != XCP_TCP_OPEN || !same_addr(&c->peer, to)) {
            continue;
        }
        if (XCP_TCP_TX_BYTES - c->tx_fill < size) {
            write_out(t, c); /* make room if the reader has taken something meanwhile */
        }
        if (XCP_TCP_TX_BYTES - c->tx_fill < size) {
            t->tx_dropped++;
            return -1;
        }
        memcpy(&c->tx[c->tx_fill], frame, size);
        c->tx_fill += size;
        write_out(t, c);
        return 0;
    }
    return -1; /* that connection is gone */
}

int xcp_tcp_send_now(xcp_udp_t *u, const struct sockaddr_in *to, const uint8_t *packet,
                     uint16_t size)
{
    u->tx[0] = (uint8_t)size;
    u->tx[1] = (uint8_t)(size >> 8);
    u->tx[2] = (uint8_t)u->ctr;
    u->tx[3] = (uint8_t)(u->ctr >> 8);
    u->ctr++;
    memcpy(&u->tx[XCP_UDP_HEADER], packet, size);
    return put_frame(&u->tcp, to, u->tx, XCP_UDP_HEADER + (uint32_t)size);
}

int xcp_tcp_flush(xcp_udp_t *u)
{
    uint32_t tail = u->tx_tail;
    const uint32_t head = __atomic_load_n(&u->tx_head, __ATOMIC_ACQUIRE);
    int n = 0;
    reap(&u->tcp);
    while (tail != head) {
        const xcp_udp_slot_t *slot = &u->ring[tail % XCP_UDP_TX_SLOTS];
        n += put_frame(&u->tcp, &slot->to, slot->frame, slot->size) == 0 ? 1 : 0;
        tail++;
        __atomic_store_n(&u->tx_tail, tail, __ATOMIC_RELEASE);
    }
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        if (conn_state(&u->tcp.conns[i]) == XCP_TCP_OPEN) {
            write_out(&u->tcp, &u->tcp.conns[i]); /* what a slow reader left */
        }
    }
    return n;
}

void xcp_tcp_terminate(xcp_udp_t *u)
{
    if (!u->tcp.enabled) {
        return;
    }
    for (uint32_t i = 0u; i < XCP_TCP_MAX_CONNS; ++i) {
        xcp_tcp_conn_t *c = &u->tcp.conns[i];
        if (conn_state(c) != XCP_TCP_FREE && c->fd >= 0) {
            close(c->fd);
        }
        c->fd = -1;
        set_state(c, XCP_TCP_FREE);
    }
    if (u->tcp.pending_fd >= 0) {
        close(u->tcp.pending_fd);
    }
    if (u->tcp.listen_fd >= 0) {
        close(u->tcp.listen_fd);
    }
    u->tcp.pending_fd = -1;
    u->tcp.listen_fd = -1;
}
