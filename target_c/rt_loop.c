#include "rt_loop.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>

#include "rt_clock.h"

void rt_schedule_initialize(rt_schedule_t *s, int64_t period_ns, int64_t first_wake_ns)
{
    const rt_schedule_t zero = {0};
    *s = zero;
    s->period_ns = period_ns;
    s->next_wake_ns = first_wake_ns;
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
