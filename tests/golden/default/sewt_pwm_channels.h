/* generated from template pwm_channels.h.j2 — do not edit */
/*
 * The four flap servo channels: where they sit in sysfs, their period and pulse range,
 * and the flap limits the runtime enforces last, in hand-written C, before pwm_map.
 */
#ifndef SEWT_PWM_CHANNELS_H
#define SEWT_PWM_CHANNELS_H

#include <stdint.h>

#define SEWT_PWM_N_CHANNELS (4u)
#define SEWT_PWM_FREQUENCY_HZ (560.0)
#define SEWT_PWM_PERIOD_NS (1785714u)

typedef struct {
    const char *name;
    uint32_t chip; /* sysfs pwmchip<chip> */
    uint32_t channel; /* sysfs pwm<channel> */
    uint32_t period_ns;
    double neutral_ns; /* pulse at zero flap angle */
    double min_ns;
    double max_ns;
    int32_t direction; /* +1 / -1: servo mounting */
    double gain_ns_per_rad; /* magnitude; the sign is direction */
    double flap_limit_rad; /* |flap| <= this, applied last */
    double slew_limit_rad_s; /* |d flap / dt| <= this, applied last */
} sewt_pwm_channel_t;

extern const sewt_pwm_channel_t sewt_pwm_channels[SEWT_PWM_N_CHANNELS];

#endif /* SEWT_PWM_CHANNELS_H */
