/* sewt-target: the 1 kHz step around the generated model, with its I/O and supervisor.
 * One static instance; nothing is allocated after sewt_target_initialize. */
#ifndef SEWT_TARGET_H
#define SEWT_TARGET_H

#include <stdbool.h>
#include <stdint.h>

#include "can_hal.h"
#include "cmd_port.h"
#include "flap_limits.h"
#include "host_link.h"
#include "pwm_hal.h"
#include "rt_loop.h"
#include "rt_stats.h"
#include "sewt_can_daq.h"
#include "sewt_model.h"
#include "sewt_pwm_map.h"
#include "supervisor.h"

typedef struct {
    const char *can_spec;
    const char *pwm_spec;
    const char *cmd_endpoint;
    const char *params_sha256; /* expected; default the manifest's, built in */
    long pwm_chip; /* -1: the table's */
    bool lockstep;
    bool realtime;
    int priority;
    uint32_t overrun_limit;
    double duration_s; /* free run: 0 = until quit */
    uint64_t max_steps; /* 0 = unlimited */
    bool allow_inject;
    bool verbose;
    const char *xcp_endpoint; /* NULL: no host link; else [ADDR:]PORT */
    const char *key_file;     /* hex seed & key secret, created at deploy */
    uint32_t link_timeout_ms;
    bool allow_cmd_port_control; /* with --xcp: still accept arm/stick/... on the text port */
    /* free run only (lockstep has no clock): supervision in time, CLOCK_MONOTONIC */
    uint32_t max_step_gap_us; /* a step starting later than this after the previous: fault */
    uint32_t watchdog_ms;     /* heartbeat silent this long: the watchdog drives neutral */
} target_options_t;

/* Members are what the A2L names (target.in, target.model.x, ...): keep them here, not in
 * locals, so they have fixed addresses. */
typedef struct sewt_target {
    target_options_t opt;
    sewt_model_t model;
    sewt_model_params_t params_shadow; /* XCP writes here; committed at a step boundary */
    sewt_model_in_t in;                /* this step's model inputs */
    host_cmd_t host_cmd;               /* operator commands as committed (active) */
    host_cmd_t host_cmd_shadow;        /* XCP writes here */
    host_cmd_t host_cmd_seen;          /* last applied: what changed since */
    target_telemetry_t tm;
    sewt_pwm_map_t pwm_map;
    sewt_can_daq_rx_t daq;
    can_hal_t can;
    pwm_hal_t pwm;
    cmd_port_t cmd;
    supervisor_t sup;
    flap_limits_t limits;
    rt_schedule_t sched;
    rt_series_t tet;
    rt_series_t wake_latency;
    rt_series_t period_error;
    int64_t last_start_ns;
    /* supervision in time (free run) */
    int64_t step_start_ns;    /* CLOCK_MONOTONIC start of the current step */
    int64_t prev_step_ns;     /* start of the previous step; 0 before the first */
    uint32_t last_gap_us;     /* start-to-start of the current step */
    uint32_t max_gap_us;      /* largest start-to-start seen */
    uint32_t fault_gap_us;    /* the gap that raised the last STEP_GAP fault */
    bool step_gap;
    int64_t rx_now_ns;        /* when the input being drained was polled */
    int64_t daq_rx_ns[SEWT_CAN_DAQ_N_MESSAGES];      /* when each message was last taken in */
    int64_t daq_timeout_ns[SEWT_CAN_DAQ_N_MESSAGES];
    uint32_t daq_age_us;      /* oldest message's age at the start of this step */
    bool daq_stale_in_time;   /* some message older than its timeout, measured before the drain */
    uint32_t watchdog_trips_seen;
    bool model_state_bad;
    char bad_state[96];       /* which state, which value, when arming was refused for it */
    /* operator inputs, as last commanded */
    double stick_rad_s;
    double ctrl;
    double gla;
    bool arm_request;
    bool disarm_request;
    bool ack_request;
    bool reset_request;
    uint32_t resets;          /* model-state resets done */
    uint32_t reset_rejects;   /* refused: not DISARMED */
    /* results of the last step */
    uint64_t step;
    sewt_model_out_t out;
    double flap_rad[FLAP_LIMITS_N]; /* after the limits: what pwm_map got */
    uint32_t pulse_ns[PWM_HAL_N_CHANNELS];
    uint32_t neutral_ns[PWM_HAL_N_CHANNELS];
    bool pwm_ok;
    bool params_match;
    char params_hash[65];
    /* fault injection (only with --allow-inject) */
    int64_t slow_step_ns;
    uint64_t slow_steps_left;
    uint64_t ticks_ignored;
    bool quit;
    bool realtime_ok;
    char realtime_note[160];
} sewt_target_t;

extern const double sewt_target_flap_limit_rad;
extern const double sewt_target_flap_rate_limit_rad_s;

int sewt_target_initialize(sewt_target_t *t, const target_options_t *opt, char *err,
                           size_t err_size);
/* Take in the CAN frames pending now (they count towards the next step's mean). */
void sewt_target_receive(sewt_target_t *t);
/* One control step: DAQ in, supervisor, model, limits, pulse widths, PWM out. */
void sewt_target_step(sewt_target_t *t);
/* Apply one operator command; replies for status/tick/quit are the caller's. */
void sewt_target_command(sewt_target_t *t, const cmd_t *cmd);
/* One key=value line describing the target now. */
void sewt_target_status(const sewt_target_t *t, char *buf, size_t size);
/* Flaps to neutral, HALs closed. */
void sewt_target_terminate(sewt_target_t *t);
void sewt_target_print_stats(const sewt_target_t *t, FILE *out);

#endif /* SEWT_TARGET_H */
