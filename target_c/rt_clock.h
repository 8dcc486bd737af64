/* Monotonic time in nanoseconds and absolute sleeps: the clock of the fixed-step loop. */
#ifndef RT_CLOCK_H
#define RT_CLOCK_H

#include <stdint.h>

#define RT_NS_PER_S (1000000000LL)

/* CLOCK_MONOTONIC now: never jumps with NTP or date changes. */
int64_t rt_now_ns(void);
/* Sleep until the absolute monotonic time; an interrupted sleep is resumed, not shortened. */
void rt_sleep_until_ns(int64_t wake_ns);
/* Burn CPU for at least `duration_ns` (fault injection of a slow step). */
void rt_busy_wait_ns(int64_t duration_ns);

#endif /* RT_CLOCK_H */
