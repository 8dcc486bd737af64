/*
 * Wake-up latency of a 1 kHz absolute-time loop built from the target's own rt_clock.c /
 * rt_loop.c / rt_stats.c, with one factor at a time switched on or off, to measure what
 * each costs beside cyclictest (bench/loop.py, `latency_breakdown`).
 *
 * usage: wake_probe SECONDS SLACK_NS FIFO MLOCK WORK_KB POLL_BEFORE FAULT
 *   SLACK_NS     timer slack to set (-1: leave the default, 50 us for a normal task)
 *   FIFO         1: SCHED_FIFO 80
 *   MLOCK        1: mlockall + stack prefault (rt_make_realtime's, without FIFO if 0)
 *   WORK_KB      after the timestamp, touch this much of a static buffer (a step's
 *                cache footprint)
 *   POLL_BEFORE  1: poll an empty UDP socket 8 times *before* taking the wake-up timestamp
 *   FAULT        1: touch one never-used page per period (what an unlocked, growing
 *                stack or buffer costs)
 * Prints: n=N mean_us=M p99_us=P max_us=X slack_ns=S
 */
#define _GNU_SOURCE
#include <netinet/in.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <unistd.h>

#include "rt_clock.h"
#include "rt_loop.h"
#include "rt_stats.h"

#define PERIOD_NS (1000000LL)
#define WORK_MAX (4u * 1024u * 1024u)
#define FAULT_PAGES (65536u)

static unsigned char work[WORK_MAX];
static rt_series_t lat;

int main(int argc, char **argv)
{
    if (argc != 8) {
        fprintf(stderr, "usage: %s SECONDS SLACK_NS FIFO MLOCK WORK_KB POLL_BEFORE FAULT\n",
                argv[0]);
        return 2;
    }
    const double seconds = atof(argv[1]);
    const long slack = atol(argv[2]);
    const int fifo = atoi(argv[3]), lock = atoi(argv[4]), poll_before = atoi(argv[6]);
    const int fault = atoi(argv[7]);
    size_t work_bytes = (size_t)atol(argv[5]) * 1024u;
    work_bytes = work_bytes > WORK_MAX ? WORK_MAX : work_bytes;
    char note[160] = "";
    if (lock || fifo) {
        (void)rt_make_realtime(80, note, sizeof note); /* both, then undo what is not asked */
        if (!fifo) {
            struct sched_param sp = {0};
            (void)sched_setscheduler(0, SCHED_OTHER, &sp);
        }
        if (!lock) {
            (void)munlockall();
        }
    }
    unsigned char *fresh = fault ? mmap(NULL, (size_t)FAULT_PAGES * 4096u, PROT_READ | PROT_WRITE,
                                        MAP_PRIVATE | MAP_ANONYMOUS, -1, 0) : NULL;
    const int sock = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in a = {0};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)bind(sock, (struct sockaddr *)&a, sizeof a);
    rt_series_initialize(&lat, "wake latency", 10000);
    rt_schedule_t s;
    rt_schedule_initialize(&s, PERIOD_NS, rt_now_ns() + PERIOD_NS);
    if (slack >= 0) {
        s.timer_slack_ns = rt_set_timer_slack_ns(slack);
    } else {
        s.timer_slack_ns = rt_set_timer_slack_ns(50000); /* the kernel's default */
    }
    const long steps = (long)(seconds * 1e9 / (double)PERIOD_NS);
    unsigned sum = 0u;
    for (long k = 0; k < steps; ++k) {
        const int64_t wake = rt_schedule_wait(&s);
        if (poll_before) {
            char b[64];
            for (int i = 0; i < 8; ++i) {
                sum += (unsigned)recv(sock, b, sizeof b, MSG_DONTWAIT);
            }
        }
        const int64_t begin = rt_now_ns();
        rt_series_add(&lat, begin - wake);
        for (size_t i = 0u; i < work_bytes; i += 64u) {
            work[i] = (unsigned char)(work[i] + 1u);
        }
        if (fresh != MAP_FAILED && fresh != NULL && (unsigned long)k < FAULT_PAGES) {
            fresh[(size_t)k * 4096u] = 1u;
        }
        rt_schedule_step_done(&s, rt_now_ns());
    }
    rt_series_refresh(&lat);
    printf("n=%llu mean_us=%.2f p99_us=%.0f max_us=%.1f slack_ns=%ld sum=%u note=%s\n",
           (unsigned long long)lat.count, rt_series_mean_ns(&lat) / 1e3,
           (double)lat.pct.p99_ns / 1e3, (double)lat.max_ns / 1e3, s.timer_slack_ns, sum & 1u,
           note[0] ? "partial" : "ok");
    close(sock);
    return 0;
}
