#include "xcp_transport_udp.h"

#include "xcp_internal.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

/* Until the master has unlocked something it has not shown that it receives what the slave
 * sends (seed & key needs the seed): it may be a spoofed source aiming the answers at someone
 * else. Then one datagram gets one answer, not one per packed message (a 1,500-byte datagram
 * of UPLOADs would otherwise reflect ~64 kB). */
static int locked_session(const xcp_slave_t *x)
{
    return (x->protection & XCP_PROTECTED_RESOURCES) == XCP_PROTECTED_RESOURCES;
}

typedef void (*packet_fn)(xcp_slave_t *x, const uint8_t *p, size_t size, uint64_t now_ns);

/* Split one datagram into packets for `handle`. At most one GET_SEED/UNLOCK/PREEMPT per
 * datagram: a second one and everything after it are dropped (counted), so guesses cannot
 * be packed; likewise past XCP_AUTH_PER_DATAGRAM authenticated commands (each an HMAC). */
static int dispatch_frames(xcp_slave_t *x, const uint8_t *dgram, size_t size, uint64_t now_ns,
                           packet_fn handle)
{
    size_t pos = 0u;
    int n = 0;
    int key_commands = 0;
    unsigned auth_commands = 0u;
    if (size < XCP_UDP_HEADER) {
        xcp_count_malformed(x);
        return 0;
    }
    while (size - pos >= XCP_UDP_HEADER) {
        const uint16_t len = get_u16(&dgram[pos]);
        const uint8_t *packet = &dgram[pos + XCP_UDP_HEADER];
        if (len == 0u || len > size - pos - XCP_UDP_HEADER) {
            xcp_count_malformed(x);
            return n;
        }
        if (xcp_is_key_command(packet, len) && key_commands++ > 0) {
            x->stats.key_cmds_dropped++;
            return n;
        }
        if (xcp_is_auth_command(packet, len) && auth_commands++ >= XCP_AUTH_PER_DATAGRAM) {
            x->stats.auth_cmds_dropped++;
            return n;
        }
        if (n > 0 && locked_session(x)) {
            x->stats.rx_locked_cut++;
            return n;
        }
        /* A LEN above MAX_CTO is well framed but too long: the slave answers CMD_SYNTAX. */
        handle(x, packet, len, now_ns);
        pos += XCP_UDP_HEADER + len;
        n++;
    }
    if (pos != size) {
        xcp_count_malformed(x); /* 1..3 stray bytes after the last message */
    }
    return n;
}

int xcp_eth_dispatch(xcp_slave_t *x, const uint8_t *dgram, size_t size, uint64_t now_ns)
{
    return dispatch_frames(x, dgram, size, now_ns, xcp_handle_packet);
}

static void handle_foreign(xcp_slave_t *x, const uint8_t *p, size_t size, uint64_t now_ns)
{
    (void)xcp_handle_foreign(x, p, size, now_ns);
}

/* Producer side of the deferred ring (real-time thread). The release store of tx_head
 * publishes the slot's contents to the consumer; the acquire load of tx_tail makes sure the
 * consumer is done with a slot before it is reused. */
static int enqueue(xcp_udp_t *u, const uint8_t *packet, uint16_t size)
{
    const uint32_t head = u->tx_head;
    const uint32_t tail = __atomic_load_n(&u->tx_tail, __ATOMIC_ACQUIRE);
    xcp_udp_slot_t *slot;
    if (head - tail >= XCP_UDP_TX_SLOTS) {
        u->tx_ring_full++;
        return -1;
    }
    slot = &u->ring[head % XCP_UDP_TX_SLOTS];
    slot->to = u->reply_override ? u->reply_to : u->peer;
    slot->size = (uint16_t)(XCP_UDP_HEADER + size);
    put_u16(&slot->frame[0], size);
    put_u16(&slot->frame[2], u->ctr++);
    memcpy(&slot->frame[XCP_UDP_HEADER], packet, size);
    __atomic_store_n(&u->tx_head, head + 1u, __ATOMIC_RELEASE);
    return 0;
}

int xcp_udp_flush(xcp_udp_t *u)
{
    if (u->tcp.enabled) {
        return xcp_tcp_flush(u);
    }
    uint32_t tail = u->tx_tail;
    const uint32_t head = __atomic_load_n(&u->tx_head, __ATOMIC_ACQUIRE);
    int n = 0;
    while (tail != head) {
        const xcp_udp_slot_t *slot = &u->ring[tail % XCP_UDP_TX_SLOTS];
        const ssize_t sent = sendto(u->fd, slot->frame, slot->size, 0,
                                    (const struct sockaddr *)&slot->to, sizeof slot->to);
        if (sent != (ssize_t)slot->size) {
            u->tx_send_errors++;
        } else {
            n++;
        }
        tail++;
        __atomic_store_n(&u->tx_tail, tail, __ATOMIC_RELEASE);
    }
    return n;
}

void xcp_udp_set_deferred(xcp_udp_t *u, int deferred)
{
    u->deferred = deferred ? 1u : 0u;
}

static int udp_send(void *ctx, const uint8_t *packet, uint16_t size)
{
    xcp_udp_t *u = (xcp_udp_t *)ctx;
    ssize_t sent;
    const struct sockaddr_in *to = u->reply_override ? &u->reply_to : &u->peer;
    if ((!u->have_peer && !u->reply_override) || size > XCP_MAX_DTO) {
        return -1;
    }
    if (u->deferred) {
        return enqueue(u, packet, size);
    }
    if (u->tcp.enabled) {
        return xcp_tcp_send_now(u, to, packet, size);
    }
    put_u16(&u->tx[0], size);
    put_u16(&u->tx[2], u->ctr++);
    memcpy(&u->tx[XCP_UDP_HEADER], packet, size);
    /* MSG_DONTWAIT: a full socket buffer drops this packet (counted) instead of blocking
     * the step. */
    sent = sendto(u->fd, u->tx, XCP_UDP_HEADER + (size_t)size, MSG_DONTWAIT,
                  (const struct sockaddr *)to, sizeof *to);
    return sent == (ssize_t)(XCP_UDP_HEADER + size) ? 0 : -1;
}

static int udp_random(void *ctx, uint8_t *out, size_t size)
{
    const xcp_udp_t *u = (const xcp_udp_t *)ctx;
    size_t got = 0u;
    while (u->random_fd >= 0 && got < size) {
        const ssize_t r = read(u->random_fd, out + got, size - got);
        if (r <= 0) {
            return -1;
        }
        got += (size_t)r;
    }
    return got == size ? 0 : -1;
}

uint64_t xcp_udp_now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (uint64_t)t.tv_sec * 1000000000u + (uint64_t)t.tv_nsec;
}

static uint64_t udp_clock(void *ctx)
{
    (void)ctx;
    return xcp_udp_now_ns();
}

static int fail(char *err, size_t err_size, const char *what)
{
    if (err != NULL && err_size > 0u) {
        snprintf(err, err_size, "xcp udp: %s: %s", what, strerror(errno));
    }
    return -1;
}

int xcp_udp_initialize(xcp_udp_t *u, const char *addr, uint16_t port, char *err,
                       size_t err_size)
{
    struct sockaddr_in sa;
    memset(u, 0, sizeof *u);
    u->fd = -1;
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
    u->fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (u->fd < 0) {
        return fail(err, err_size, "socket");
    }
    if (bind(u->fd, (const struct sockaddr *)&sa, sizeof sa) != 0) {
        return fail(err, err_size, "bind");
    }
    return 0;
}

uint16_t xcp_udp_port(const xcp_udp_t *u)
{
    struct sockaddr_in sa;
    socklen_t len = sizeof sa;
    if (getsockname(u->tcp.enabled ? u->tcp.listen_fd : u->fd, (struct sockaddr *)&sa, &len) != 0) {
        return 0u;
    }
    return ntohs(sa.sin_port);
}

void xcp_udp_configure(xcp_udp_t *u, xcp_config_t *cfg)
{
    cfg->send = udp_send;
    cfg->send_ctx = u;
    cfg->random = udp_random;
    cfg->random_ctx = u;
    cfg->clock_ns = udp_clock;
    cfg->clock_ctx = u;
}

static int same_peer(const struct sockaddr_in *a, const struct sockaddr_in *b)
{
    return a->sin_addr.s_addr == b->sin_addr.s_addr && a->sin_port == b->sin_port;
}

/* While connected only the connected master is heard; right after a PREEMPT only the
 * pre-empting source may CONNECT (for a second, or until it has); otherwise the sender of
 * the latest datagram becomes the peer that responses go to. */
static int accept_source(xcp_udp_t *u, const xcp_slave_t *x, const struct sockaddr_in *from,
                         uint64_t now_ns)
{
    if (xcp_is_connected(x) && u->have_peer && !same_peer(&u->peer, from)) {
        return 0;
    }
    if (!xcp_is_connected(x) && now_ns < u->reserved_until_ns && !same_peer(&u->peer, from)) {
        return 0;
    }
    if (!same_peer(&u->peer, from) || !u->have_peer) {
        u->peer = *from;
        u->have_peer = 1u;
        u->ctr = 0u;
    }
    return 1;
}

static void take_preemption(xcp_udp_t *u, xcp_slave_t *x, const struct sockaddr_in *from,
                            uint64_t now_ns);

/* DISARM, HELLO and PREEMPT from a source that is not the master: answered to that source.
 * A DISARM's source is recorded (stats); a successful PREEMPT ends the master's session
 * (told to the old master) and keeps the next CONNECT for the new one. */
static void serve_foreign(xcp_udp_t *u, xcp_slave_t *x, const struct sockaddr_in *from,
                          const uint8_t *data, size_t n, uint64_t now_ns)
{
    const uint32_t malformed = x->stats.rx_malformed;
    x->stats.rx_foreign++; /* counted per datagram; only those three commands are served */
    u->reply_to = *from;
    u->reply_override = 1u;
    (void)dispatch_frames(x, data, n, now_ns, handle_foreign);
    x->stats.rx_malformed = malformed; /* another peer's garbage is not the link's */
    u->reply_override = 0u;
    take_preemption(u, x, from, now_ns);
}

static void take_preemption(xcp_udp_t *u, xcp_slave_t *x, const struct sockaddr_in *from,
                            uint64_t now_ns)
{
    if (xcp_take_preempted(x)) { /* the EV went to the old peer */
        u->peer = *from;
        u->have_peer = 1u;
        u->ctr = 0u;
        u->reserved_until_ns = now_ns + 1000000000u;
    }
}

void xcp_eth_serve(xcp_udp_t *u, xcp_slave_t *x, const struct sockaddr_in *from,
                   const uint8_t *data, size_t n, uint64_t now_ns)
{
    const uint32_t disarms = x->stats.disarms;
    if (!accept_source(u, x, from, now_ns)) {
        serve_foreign(u, x, from, data, n, now_ns);
    } else {
        (void)xcp_eth_dispatch(x, data, n, now_ns);
        if (xcp_is_connected(x)) {
            u->reserved_until_ns = 0u; /* the reservation is used up by its CONNECT */
        }
        take_preemption(u, x, from, now_ns);
    }
    if (x->stats.disarms != disarms) { /* who disarmed: kept for the log and the A2L */
        x->stats.disarm_source_ip = from->sin_addr.s_addr;
        x->stats.disarm_source_port = ntohs(from->sin_port);
    }
}

void xcp_udp_poll(xcp_udp_t *u, xcp_slave_t *x, uint64_t now_ns)
{
    if (u->tcp.enabled) {
        xcp_tcp_poll(u, x, now_ns);
        xcp_link_check(x, now_ns);
        return;
    }
    for (unsigned i = 0u; u->fd >= 0 && i < XCP_UDP_MAX_DATAGRAMS_PER_POLL; ++i) {
        struct sockaddr_in from;
        socklen_t from_len = sizeof from;
        const ssize_t n = recvfrom(u->fd, u->rx, sizeof u->rx, MSG_DONTWAIT,
                                   (struct sockaddr *)&from, &from_len);
        if (n < 0) {
            break; /* EAGAIN: nothing more this step (other errors: try next step) */
        }
        if (from_len != sizeof from || from.sin_family != AF_INET) {
            continue;
        }
        xcp_eth_serve(u, x, &from, u->rx, (size_t)n, now_ns);
    }
    xcp_link_check(x, now_ns);
}

void xcp_udp_terminate(xcp_udp_t *u)
{
    xcp_tcp_terminate(u);
    if (u->fd >= 0) {
        close(u->fd);
    }
    if (u->random_fd >= 0) {
        close(u->random_fd);
    }
    u->fd = -1;
    u->random_fd = -1;
}
