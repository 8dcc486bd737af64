#include "rt_loop.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include "rt_clock.h"

void rt_schedule_initialize(rt_schedule_t *s, int64_t period_ns, int64_t first_wake_ns)
{
    const rt_schedule_t zero = {0};
    *s = zero;
    s->period_ns = period_ns;
    s->next_wake_ns = first_wake_ns;
    s->timer_slack_ns = rt_set_timer_slack_ns(RT_TIMER_SLACK_NS);
}

long rt_set_timer_slack_ns(long slack_ns)
{
#ifdef __linux__
    /* A normal task's sleeps may end up to 50 us late (the default slack) so the kernel can
     * batch wake-ups; a real-time task gets 0 from the kernel, but --no-rt or a refused
     * SCHED_FIFO would keep 50 us. 1 ns: the smallest (0 means "the default"). */
    if (prctl(PR_SET_TIMERSLACK, (unsigned long)slack_ns, 0, 0, 0) != 0) {
        return -1;
    }
    return (long)prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
#else
    (void)slack_ns;
    return -1;
#endif
}

/* Touch the stack the loop will use, once, after mlockall: a step that goes deeper than the
 * stack ever went takes a page fault (and, locked, a page allocation) in the middle of it. */
static void prefault_stack(void)
{
    volatile unsigned char pages[RT_PREFAULT_STACK_BYTES];
    for (size_t i = 0u; i < sizeof pages; i += 4096u) {
        pages[i] = 0u;
    }
}

int64_t rt_schedule_wait(rt_schedule_t *s)
{
    rt_sleep_until_ns(s->next_wake_ns);
    s->wake_ns = s->next_wake_ns;
    s->next_wake_ns += s->period_ns;
    return s->wake_ns;
}

void rt_schedule_step_done(rt_schedule_t *s, int64_t end_ns)
{
    if (end_ns <= s->next_wake_ns) {
        s->consecutive_overruns = 0u;
        return;
    }
    s->overruns++;
    s->consecutive_overruns++;
    if (s->consecutive_overruns > s->max_consecutive_overruns) {
        s->max_consecutive_overruns = s->consecutive_overruns;
    }
    /* Skip to the first period start still in the future: running the missed steps back
     * to back would feed the servos a burst of stale commands. */
    const int64_t missed = (end_ns - s->next_wake_ns) / s->period_ns + 1;
    s->skipped_periods += (uint64_t)missed;
    s->next_wake_ns += missed * s->period_ns;
}

bool rt_make_realtime(int priority, char *note, size_t note_size)
{
    bool ok = true;
    note[0] = '\0';
    /* page faults in the loop cost milliseconds: lock everything now and in future */
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        snprintf(note, note_size, "mlockall failed (%s)", strerror(errno));
        ok = false;
    } else {
        prefault_stack();
    }
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        const size_t used = strlen(note);
        snprintf(note + used, note_size - used, "%sSCHED_FIFO %d refused (%s)", used ? "; " : "",
                 priority, strerror(errno));
        ok = false;
    }
    return ok;
}
