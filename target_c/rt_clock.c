#include "rt_clock.h"

#include <errno.h>
#include <time.h>

int64_t rt_now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * RT_NS_PER_S + (int64_t)ts.tv_nsec;
}

void rt_sleep_until_ns(int64_t wake_ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(wake_ns / RT_NS_PER_S);
    ts.tv_nsec = (long)(wake_ns % RT_NS_PER_S);
    /* TIMER_ABSTIME: a signal only resumes the same absolute deadline, so no drift builds up */
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

void rt_busy_wait_ns(int64_t duration_ns)
{
    const int64_t until_ns = rt_now_ns() + duration_ns;
    while (rt_now_ns() < until_ns) {
    }
}
