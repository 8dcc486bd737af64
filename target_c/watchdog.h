/* The failsafe outside the loop: a process forked from sewt-target right after the PWM
 * outputs open (so it holds those and nothing else), locked in memory and at SCHED_FIFO
 * above the loop. The loop bumps a heartbeat counter in shared memory every step; when the
 * counter stands still for longer than the configured time, or the target process is gone
 * (kill -9), the watchdog writes every PWM output neutral (sysfs: the duty cycle; UDP: a
 * neutral datagram to the same destination) and counts a trip, which the loop sees as the
 * WATCHDOG fault when it runs again. A dead target leaves the watchdog nothing to guard: it
 * exits once the outputs are neutral. No heap after the fork; only system calls in the loop.
 *
 * Free run only: in lockstep the steps wait for the host's ticks, not the clock. */
#ifndef WATCHDOG_H
#define WATCHDOG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "pwm_hal.h"

/* The step field of the watchdog's UDP PWM datagrams (the loop's count from 0). */
#define WATCHDOG_UDP_STEP (0xFFFFFFFFu)

typedef struct {
    uint32_t timeout_ms; /* heartbeat silent this long: neutral */
    bool realtime;       /* mlockall + SCHED_FIFO at priority + 1 */
    int priority;
} watchdog_config_t;

/* Fork the watchdog. 0, or -1 with `err`. */
int watchdog_start(const pwm_hal_t *pwm, const uint32_t neutral_ns[PWM_HAL_N_CHANNELS],
                   const watchdog_config_t *cfg, char *err, size_t err_size);
/* The loop is alive: once per step, after the PWM write. */
void watchdog_kick(void);
/* How often the watchdog has driven the outputs neutral (0 without a watchdog). */
uint32_t watchdog_trips(void);
/* The heartbeat silence it measured at its last trip, in microseconds. */
uint32_t watchdog_last_silence_us(void);
/* Stop it (the target's own exit path has written neutral already). */
void watchdog_stop(void);

#endif /* WATCHDOG_H */
