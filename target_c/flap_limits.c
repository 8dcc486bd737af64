#include "flap_limits.h"

#include <math.h>

void flap_limits_initialize(flap_limits_t *f, double limit_rad, double rate_limit_rad_s,
                            double ts_s)
{
    const flap_limits_t zero = {0};
    *f = zero;
    f->limit_rad = limit_rad;
    f->step_rad = rate_limit_rad_s * ts_s;
}

static double limit_one(const flap_limits_t *f, double prev_rad, double cmd_rad)
{
    double out = cmd_rad;
    if (!(fabs(cmd_rad - prev_rad) <= f->step_rad)) {
        /* NaN fails every comparison: it lands at prev, never at the servo */
        out = cmd_rad > prev_rad ? prev_rad + f->step_rad : prev_rad - f->step_rad;
        if (cmd_rad != cmd_rad) {
            out = prev_rad;
        }
    }
    if (out > f->limit_rad) {
        out = f->limit_rad;
    } else if (out < -f->limit_rad) {
        out = -f->limit_rad;
    }
    return out;
}

void flap_limits_apply(flap_limits_t *f, double cmd_rad[FLAP_LIMITS_N])
{
    for (uint32_t i = 0u; i < FLAP_LIMITS_N; ++i) {
        const double out = limit_one(f, f->prev_rad[i], cmd_rad[i]);
        if (out != cmd_rad[i]) {
            f->clipped++;
        }
        cmd_rad[i] = out;
        f->prev_rad[i] = out;
    }
}

void flap_limits_neutral(flap_limits_t *f, double cmd_rad[FLAP_LIMITS_N])
{
    for (uint32_t i = 0u; i < FLAP_LIMITS_N; ++i) {
        cmd_rad[i] = 0.0;
        f->prev_rad[i] = 0.0;
    }
}
