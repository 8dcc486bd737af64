/*
 * DAQ feeder for the benchmarks: cannelloni (version 2) datagrams of the default layout's
 * two messages, DAQ_BALANCE (0x100, 2 bytes) and DAQ_ACC (0x101, 8 bytes), alternating, to
 * 127.0.0.1:PORT. Paced on CLOCK_MONOTONIC in 1 ms slots: each slot sends the frames due
 * by then (RATE frames/s in total), FRAMES_PER_DATAGRAM frames per datagram. RATE 0: as
 * fast as the socket takes them (the sender's own ceiling). Bounded by SECONDS.
 * Prints: sent_frames=N datagrams=D elapsed_s=T send_errors=E late_slots=L
 *
 * usage: can_sender PORT RATE SECONDS FRAMES_PER_DATAGRAM [BALANCE_RAW]
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static size_t put_frame(uint8_t *p, uint64_t k, int16_t balance)
{
    const int acc = (int)(k & 1u);
    const uint32_t id = acc ? 0x101u : 0x100u;
    const uint8_t len = acc ? 8u : 2u;
    p[0] = (uint8_t)(id >> 24);
    p[1] = (uint8_t)(id >> 16);
    p[2] = (uint8_t)(id >> 8);
    p[3] = (uint8_t)id;
    p[4] = len;
    memset(p + 5, 0, len);
    if (!acc) {
        p[5] = (uint8_t)((uint16_t)balance & 0xffu); /* little-endian signal */
        p[6] = (uint8_t)((uint16_t)balance >> 8);
    } else {
        p[5] = (uint8_t)(k >> 1); /* vary the samples a little, inside any range */
    }
    return 5u + len;
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: %s PORT RATE SECONDS FRAMES_PER_DATAGRAM [BALANCE_RAW]\n", argv[0]);
        return 2;
    }
    const int port = atoi(argv[1]);
    const double rate = atof(argv[2]);
    const double seconds = atof(argv[3]);
    const int per = atoi(argv[4]);
    const int16_t balance = (int16_t)(argc > 5 ? atoi(argv[5]) : 0);
    if (port <= 0 || rate < 0 || seconds <= 0 || per < 1 || per > 512) {
        fprintf(stderr, "can_sender: bad arguments\n");
        return 2;
    }
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in to;
    memset(&to, 0, sizeof to);
    to.sin_family = AF_INET;
    to.sin_port = htons((uint16_t)port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || connect(fd, (struct sockaddr *)&to, sizeof to) != 0) {
        perror("can_sender: socket");
        return 1;
    }
    static uint8_t buf[5 + 512 * 13];
    uint64_t sent = 0, datagrams = 0, errors = 0, late = 0;
    uint8_t seq = 0;
    const int64_t start = now_ns();
    const int64_t end = start + (int64_t)(seconds * 1e9);
    int64_t slot = start;
    for (;;) {
        const int64_t t = now_ns();
        if (t >= end) {
            break;
        }
        uint64_t due = rate > 0 ? (uint64_t)((double)(t - start) * 1e-9 * rate) + 1u : sent + (uint64_t)per;
        while (sent < due) {
            uint64_t n = due - sent < (uint64_t)per ? due - sent : (uint64_t)per;
            size_t len = 5;
            buf[0] = 2;
            buf[1] = 0;
            buf[2] = seq++;
            buf[3] = (uint8_t)(n >> 8);
            buf[4] = (uint8_t)n;
            for (uint64_t i = 0; i < n; ++i) {
                len += put_frame(buf + len, sent + i, balance);
            }
            if (send(fd, buf, len, 0) == (ssize_t)len) {
                sent += n;
                datagrams++;
            } else {
                errors++;
                break; /* ENOBUFS / refused: retry in the next slot, do not spin */
            }
        }
        if (rate > 0) {
            slot += 1000000;
            if (slot < now_ns()) {
                late++;
                slot = now_ns();
            }
            struct timespec ts = {(time_t)(slot / 1000000000), (long)(slot % 1000000000)};
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        }
    }
    printf("sent_frames=%llu datagrams=%llu elapsed_s=%.6f send_errors=%llu late_slots=%llu\n",
           (unsigned long long)sent, (unsigned long long)datagrams, (double)(now_ns() - start) * 1e-9,
           (unsigned long long)errors, (unsigned long long)late);
    return 0;
}
