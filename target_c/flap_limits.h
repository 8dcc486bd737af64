/* The last word on the flaps: |angle| <= limit and |rate| <= slew, whatever the model says.
 * A command already inside both passes through bit for bit, so a well-behaved controller
 * reaches the servos unchanged. */
#ifndef FLAP_LIMITS_H
#define FLAP_LIMITS_H

#include <stdbool.h>
#include <stdint.h>

#define FLAP_LIMITS_N (4u)

typedef struct {
    double limit_rad;
    double step_rad; /* slew per step: rate limit * Ts */
    double prev_rad[FLAP_LIMITS_N]; /* what went out last step */
    uint64_t clipped; /* commands changed by the limiter */
} flap_limits_t;

void flap_limits_initialize(flap_limits_t *f, double limit_rad, double rate_limit_rad_s,
                            double ts_s);
/* Limit `cmd_rad` in place against the previous output. */
void flap_limits_apply(flap_limits_t *f, double cmd_rad[FLAP_LIMITS_N]);
/* Neutral now, bypassing the slew: disarm and faults must not wait for a ramp. */
void flap_limits_neutral(flap_limits_t *f, double cmd_rad[FLAP_LIMITS_N]);

#endif /* FLAP_LIMITS_H */
