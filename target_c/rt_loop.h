/* The fixed-step schedule: absolute wake-ups every period, overruns counted, missed
 * periods skipped (never burst to catch up), and the real-time setup of the process. */
#ifndef RT_LOOP_H
#define RT_LOOP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    int64_t period_ns;
    int64_t wake_ns; /* scheduled start of the current step */
    int64_t next_wake_ns; /* scheduled start of the next step */
    uint64_t overruns; /* steps that ended after the next step's start */
    uint64_t skipped_periods; /* periods dropped because a step overran them */
    uint32_t consecutive_overruns;
    uint32_t max_consecutive_overruns;
    long timer_slack_ns; /* the process's timer slack once the schedule started; -1 unknown */
} rt_schedule_t;

/* Timer slack asked for by the schedule, and the stack touched after mlockall. */
#define RT_TIMER_SLACK_NS (1L)
#define RT_PREFAULT_STACK_BYTES (256u * 1024u)

/* Also sets the process's timer slack to RT_TIMER_SLACK_NS (Linux). */
void rt_schedule_initialize(rt_schedule_t *s, int64_t period_ns, int64_t first_wake_ns);
/* PR_SET_TIMERSLACK; returns the slack now in effect, -1 where there is none to set. */
long rt_set_timer_slack_ns(long slack_ns);
/* Sleep until the next step; returns its scheduled start. */
int64_t rt_schedule_wait(rt_schedule_t *s);
/* End of a step at `end_ns`: count an overrun and skip the periods it ate. */
void rt_schedule_step_done(rt_schedule_t *s, int64_t end_ns);

/* mlockall (then the stack prefaulted) + SCHED_FIFO at `priority`. Returns true if both
 * took; `note` says what did not. */
bool rt_make_realtime(int priority, char *note, size_t note_size);

#endif /* RT_LOOP_H */
