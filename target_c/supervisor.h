/* The supervisor: who may move the flaps. Pure logic, no I/O; see docs/supervisor.md.
 *
 *   BOOT ──init ok──► DISARMED ──arm + checks──► ARMED ──ctrl on──► ACTIVE
 *                        ▲  ▲                       │  ◄──ctrl off, flaps at 0──┘
 *                        │  └──────disarm───────────┴───────────────┘
 *                        └──ack, causes gone── FAULT ◄── any fault in ARMED / ACTIVE
 *
 * Only ACTIVE passes the model's flap commands to the servos; every other state holds them
 * at neutral, from the very step the state is entered. */
#ifndef SUPERVISOR_H
#define SUPERVISOR_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    SUP_BOOT = 0,
    SUP_DISARMED,
    SUP_ARMED,
    SUP_ACTIVE,
    SUP_FAULT
} sup_state_t;

/* Fault causes, a bit each: several can be latched at once. */
enum {
    SUP_FAULT_DAQ_TIMEOUT = 1u << 0,
    SUP_FAULT_NONFINITE = 1u << 1,
    SUP_FAULT_OUT_OF_RANGE = 1u << 2,
    SUP_FAULT_OVERRUN = 1u << 3,
    SUP_FAULT_PWM_WRITE = 1u << 4,
    SUP_FAULT_HOST_LINK = 1u << 5, /* the XCP master went silent in ARMED/ACTIVE */
    SUP_FAULT_STEP_GAP = 1u << 6, /* a step started too long after the previous one */
    SUP_FAULT_WATCHDOG = 1u << 7, /* the watchdog process found the loop silent */
    SUP_FAULT_DAQ_INTEGRITY = 1u << 8 /* a second DAQ stream interleaved with the peer's */
};
#define SUP_N_FAULTS (9u)

/* What the supervisor sees this step. */
typedef struct {
    bool daq_fresh; /* every DAQ message within its timeout */
    bool inputs_finite; /* every model input finite */
    bool inputs_in_range; /* every model input and DAQ sample within range */
    bool overrun_limit; /* N consecutive overruns reached */
    bool pwm_ok; /* the last PWM write succeeded */
    bool params_match; /* live parameter hash equals the manifest's */
    bool ctrl_enabled; /* operator's controller switch */
    bool flaps_at_zero; /* the model's last flap commands are all exactly 0 */
    bool arm_request;
    bool disarm_request;
    bool ack_request;
    /* last, and true = bad, so callers that zero the struct (tests) keep their meaning */
    bool host_link_lost; /* the host link timed out and no master has connected since */
    bool step_gap; /* this step started more than the gap limit after the previous one */
    bool watchdog_tripped; /* the watchdog drove the outputs neutral since the last step */
    bool daq_integrity; /* cannelloni sequence anomalies: a second stream interleaves */
    bool model_state_bad; /* a model state not finite or outside its range (arming only) */
} sup_inputs_t;

typedef struct {
    sup_state_t state;
    uint32_t faults; /* latched causes; 0 outside FAULT */
    uint32_t last_faults; /* causes of the most recent fault (kept after ack, for the log) */
    uint32_t arm_rejects;
    const char *last_reject; /* why the last arm or ack was refused */
    uint64_t fault_count;
} supervisor_t;

void supervisor_initialize(supervisor_t *s);
/* BOOT ends: initialization succeeded. */
void supervisor_boot_done(supervisor_t *s);
/* One evaluation per step, before the model's outputs are used. */
sup_state_t supervisor_step(supervisor_t *s, const sup_inputs_t *in);
/* A fault found after the evaluation (model output not finite, PWM write failed). */
void supervisor_raise(supervisor_t *s, uint32_t causes);
/* True only in ACTIVE: the model's flap commands reach the servos. */
bool supervisor_flaps_follow_model(const supervisor_t *s);
/* True in ARMED and ACTIVE: the controller may run. */
bool supervisor_controller_allowed(const supervisor_t *s);
const char *supervisor_state_name(sup_state_t state);
/* "DAQ_TIMEOUT|NONFINITE", or "none", into buf. */
const char *supervisor_fault_names(uint32_t causes, char *buf, uint32_t size);

#endif /* SUPERVISOR_H */
