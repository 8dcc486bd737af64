/* sewt-vwt: the virtual wind tunnel in C. The generated wing block (codegen/blocks/wing.py:
 * PWM latch, exact delay, Eq. 7, DAQ quantisation) steps at 3 kHz; each sample goes to the
 * target as its DAQ CAN frames (cannelloni over UDP), the flaps follow the target's UDP PWM.
 *
 * The tunnel core here is free of sockets and clocks: vwt_main.c feeds it. */
#ifndef SEWT_VWT_H
#define SEWT_VWT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "can_frame.h"
#include "sewt_vwt_daq.h"
#include "sewt_wing.h"

#define VWT_RATE_HZ (3000)
#define VWT_PWM_DATAGRAM_SIZE (28u)
#define VWT_PWM_MAGIC (0x53505731u) /* 'SPW1', target_c/pwm_hal.h */
#define VWT_N_FLAPS (4u)
#define VWT_N_BIAS (5u)

typedef struct {
    double frequency_hz;
    double amplitude_m_s;
    bool on;
} vwt_gust_t;

/* The Python vwt's counters (same names in the status line), and the C engine's own. */
typedef struct {
    uint64_t samples;
    uint64_t late; /* samples started more than 0.2 periods after their deadline */
    uint64_t skipped; /* samples not run: more than one target step (1 ms) behind */
    uint64_t frames_sent;
    uint64_t pwm_received;
    uint64_t pwm_rejected; /* wrong size or magic */
    int64_t last_pwm_step;
    uint64_t failsafe; /* times the PWM went silent and the servos were put to neutral */
    double failsafe_silence_ms; /* the silence measured at the last one */
    int64_t max_late_ns; /* worst wake-up after a sample's deadline (CLOCK_MONOTONIC) */
    uint64_t stalls; /* wake-ups more than 1 ms late */
    uint64_t stalls_5ms; /* wake-ups more than 5 ms late: longer than the target's DAQ timeout */
    uint64_t send_errors;
    int64_t phase_error_ns; /* the samples' phase against the target's PWM, last measured */
} vwt_counters_t;

typedef struct {
    sewt_wing_t wing;
    double pulse_ns[VWT_N_FLAPS]; /* the newest pulse widths received (the wing latches them) */
    double neutral_ns[VWT_N_FLAPS];
    double bias[VWT_N_BIAS];
    double out[SEWT_WING_N_OUT]; /* the last sample's outputs, in the block's order */
    vwt_gust_t gust;
    vwt_counters_t c;
    int64_t failsafe_ns; /* silence longer than this: neutral (0: never) */
    int64_t last_rx_ns; /* CLOCK_MONOTONIC of the last PWM datagram, 0: none yet */
    bool neutral_held;
    uint64_t wing_samples; /* samples the wing has run: its time */
    uint64_t gust_start_sample; /* `gust on` starts the harmonic at phase zero, here */
    bool running;
} vwt_t;

int vwt_initialize(vwt_t *v, const vwt_gust_t *gust, double failsafe_ms);
/* A PWM datagram (`magic | step | period | duty x4`, u32 big-endian); returns true if used. */
bool vwt_feed_pwm(vwt_t *v, const uint8_t *buf, size_t size, int64_t now_ns);
/* The servo controller's failsafe: silent longer than failsafe_ns since the last datagram. */
void vwt_check_silence(vwt_t *v, int64_t now_ns);
/* The time of wing sample `n` (step k = n / 3, sample j = n % 3), as the SIL forms it. */
double vwt_sample_time_s(uint64_t n);
/* One 3 kHz sample with gust `gust_m_s`: wing step, then the DAQ frames of its counts. */
void vwt_sample(vwt_t *v, double gust_m_s, can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES]);
/* The free-running gust generator: amplitude · sin(2π f (t − t_on)), t_on the time of the last
 * `gust on` (or the start, with --gust-on): a gust switched on starts at phase zero, as the
 * SIL's scenario 3 gust does, so a live run starts from the same gust as the SIL. */
double vwt_gust_now(const vwt_t *v);
/* The DAQ frames of a wing at rest (counts of zero), from a scratch wing instance: what the
 * SIL feeds the model before the first sample. */
void vwt_rest_frames(can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES]);
/* A control-port command (`gust on|off`, `gust hz X`, `gust amp X`, `status`, `quit`,
 * `bias h,h,h,h,h`); the reply is written to `reply`. Returns false if the command is not
 * one of these (the caller may handle it: lockstep `tick`, `prime`). */
bool vwt_command(vwt_t *v, const char *text, char *reply, size_t size);
void vwt_status(const vwt_t *v, char *buf, size_t size);

#endif /* SEWT_VWT_H */
