/*
 * One DAQ-to-PWM latency trial against a free-running sewt-target started with
 * `--pwm udp:127.0.0.1:P`, whose receiving socket the caller bound and passes as PWM_FD
 * (the target must never see its PWM reader missing). The probe feeds zero DAQ at 3 kHz per
 * message, sends `ctrl 1` and `arm` on the command port, waits for state=ACTIVE with the
 * pulses at neutral, then sends one datagram carrying a step of STEP_RAW counts in the
 * balance moment (and keeps feeding it) and timestamps the first PWM datagram whose pulses
 * left neutral. The model has direct feedthrough from the balance moment, so that is the
 * PWM write of the first step that used the frame. The step is sent at a random delay of
 * 0..1 ms after a PWM datagram arrived (busy-waited: a timer wake-up on this VM is late and
 * would lock the send to the target's own step phase). Once ACTIVE the probe polls without
 * sleeping, so arrival times are not its own wake-up. The target's step schedule is
 * estimated from the last 64 PWM datagrams (min of arrival - step * Ts), so the latency
 * beyond the unavoidable wait for the next period is printed as well.
 * Prints: latency_ns=L excess_ns=E pwm_step=K pwm_before=J
 *         (latency_ns=-1 reason=... on timeout)
 *
 * usage: latency_probe PWM_FD CAN_PORT CMD_PORT STEP_RAW TIMEOUT_MS
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#define NEUTRAL_FOR_NS (80000000LL) /* ACTIVE and neutral this long before the step: the
                                       * RING's estimate is all taken while polling */
#define FEED_PERIOD_NS (333333LL)    /* one datagram with both frames: 3 kHz per message */
#define TS_NS (1000000LL)
#define RING (64)

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static struct sockaddr_in loopback(int port)
{
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
}

static void send_daq(int fd, const struct sockaddr_in *to, int16_t balance, uint8_t seq)
{
    uint8_t b[5 + 7 + 13] = {2, 0, seq, 0, 2};
    uint8_t *p = b + 5;
    p[2] = 0x01; /* id 0x100 */
    p[4] = 2;
    p[5] = (uint8_t)((uint16_t)balance & 0xffu);
    p[6] = (uint8_t)((uint16_t)balance >> 8);
    p += 7;
    p[2] = 0x01; /* id 0x101 */
    p[3] = 0x01;
    p[4] = 8;
    (void)sendto(fd, b, sizeof b, 0, (const struct sockaddr *)to, sizeof *to);
}

static void send_cmd(int fd, const struct sockaddr_in *to, const char *text)
{
    (void)sendto(fd, text, strlen(text), 0, (const struct sockaddr *)to, sizeof *to);
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

int main(int argc, char **argv)
{
    if (argc != 6) {
        fprintf(stderr, "usage: %s PWM_FD CAN_PORT CMD_PORT STEP_RAW TIMEOUT_MS\n", argv[0]);
        return 2;
    }
    const int pwm = atoi(argv[1]);
    const struct sockaddr_in can = loopback(atoi(argv[2]));
    const struct sockaddr_in cmd = loopback(atoi(argv[3]));
    const int16_t step_raw = (int16_t)atoi(argv[4]);
    const int64_t deadline = now_ns() + (int64_t)atoi(argv[5]) * 1000000LL;
    const int tx = socket(AF_INET, SOCK_DGRAM, 0);
    const int cfd = socket(AF_INET, SOCK_DGRAM, 0);
    if (tx < 0 || cfd < 0) {
        perror("latency_probe: socket");
        return 1;
    }
    uint32_t neutral = 0, last_step = 0;
    int active = 0, stepped = 0;
    int64_t next_feed = now_ns(), next_status = now_ns() + 20000000LL, neutral_since = -1, t0 = 0;
    uint32_t before = 0;
    uint8_t seq = 0;
    int64_t ring[RING];
    int ring_n = 0;
    int64_t step_at = -1;
    srand((unsigned)now_ns());
    send_cmd(cfd, &cmd, "ctrl 1");
    while (now_ns() < deadline) {
        int64_t t = now_ns();
        if (t >= next_feed) {
            if (stepped == 0 && step_at >= 0) {
                while (now_ns() < step_at) {
                    /* spin: at most 1 ms */
                }
                uint8_t d[64];
                while (recv(pwm, d, sizeof d, MSG_DONTWAIT) == 28) { /* the newest step seen */
                    last_step = be32(d + 4);
                    ring[ring_n++ % RING] = now_ns() - (int64_t)last_step * TS_NS;
                }
                stepped = 1;
                before = last_step;
                t0 = now_ns();
            }
            send_daq(tx, &can, stepped ? step_raw : 0, seq++);
            next_feed += FEED_PERIOD_NS;
            if (next_feed < t) {
                next_feed = t + FEED_PERIOD_NS; /* the probe stalled: no burst */
            }
        }
        if (!active && t >= next_status) {
            send_cmd(cfd, &cmd, "arm");
            send_cmd(cfd, &cmd, "status");
            next_status = t + 10000000LL;
        }
        int64_t wait = (step_at >= 0 && !stepped ? step_at : next_feed) - now_ns();
        if (step_at >= 0 && !stepped && wait <= 0) {
            next_feed = now_ns(); /* send the step now, from the feed branch */
            continue;
        }
        /* ACTIVE: poll without sleeping, so every arrival time (the schedule's estimate and
         * the measured one alike) is taken when the datagram lands, not when a sleeping
         * probe is woken (an idle vCPU on this VM wakes late, and that was timed as the
         * target's latency) */
        struct timespec ts = {0, wait > 0 && !active ? (long)wait : 0};
        struct pollfd fds[2] = {{pwm, POLLIN, 0}, {cfd, POLLIN, 0}};
        if (ppoll(fds, 2, &ts, NULL) <= 0) {
            continue;
        }
        if (fds[1].revents & POLLIN) {
            char reply[2048];
            ssize_t n = recv(cfd, reply, sizeof reply - 1, MSG_DONTWAIT);
            if (n > 0) {
                reply[n] = '\0';
                if (strncmp(reply, "state=ACTIVE", 12) == 0) {
                    active = 1;
                }
            }
        }
        if (fds[0].revents & POLLIN) {
            uint8_t d[64];
            ssize_t n;
            while ((n = recv(pwm, d, sizeof d, MSG_DONTWAIT)) == 28) {
                const int64_t t1 = now_ns();
                if (be32(d) != 0x53505731u) {
                    continue;
                }
                last_step = be32(d + 4);
                ring[ring_n++ % RING] = t1 - (int64_t)last_step * TS_NS;
                const uint32_t duty0 = be32(d + 12);
                if (neutral == 0) {
                    neutral = duty0; /* the first datagram is neutral (written at open) */
                }
                int at_neutral = 1;
                for (int i = 0; i < 4; ++i) {
                    at_neutral &= be32(d + 12 + 4 * i) == neutral;
                }
                if (stepped) {
                    if (!at_neutral) {
                        int64_t phase = ring[0];
                        for (int i = 1; i < (ring_n < RING ? ring_n : RING); ++i) {
                            phase = ring[i] < phase ? ring[i] : phase;
                        }
                        const int64_t sched = phase + (int64_t)last_step * TS_NS;
                        const int64_t from = sched > t0 ? sched : t0;
                        printf("latency_ns=%lld excess_ns=%lld pwm_step=%u pwm_before=%u\n",
                               (long long)(t1 - t0), (long long)(t1 - from), last_step, before);
                        return 0;
                    }
                } else if (!at_neutral) {
                    neutral_since = -1; /* not at rest: wait */
                } else if (active && neutral_since < 0) {
                    neutral_since = t1;
                } else if (active && step_at < 0 && t1 - neutral_since >= NEUTRAL_FOR_NS) {
                    step_at = t1 + (int64_t)(rand() % 1000000); /* a random phase */
                }
            }
        }
    }
    printf("latency_ns=-1 reason=%s\n", !active ? "never_active" : stepped ? "no_change" : "not_at_rest");
    return 0;
}
