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
} rt_schedule_t;

void rt_schedule_initialize(rt_schedule_t *s, int64_t period_ns, int64_t first_wake_ns);
/* Sleep until the next step; returns its scheduled start. */
int64_t rt_schedule_wait(rt_schedule_t *s);
/* End of a step at `end_ns`: count an overrun and skip the periods it ate. */
void rt_schedule_step_done(rt_schedule_t *s, int64_t end_ns);

/* mlockall + SCHED_FIFO at `priority`. Returns true if both took; `note` says what did not. */
bool rt_make_realtime(int priority, char *note, size_t note_size);

#endif /* RT_LOOP_H */
