#include "supervisor.h"

#include <stdio.h>
#include <string.h>

void supervisor_initialize(supervisor_t *s)
{
    const supervisor_t zero = {0};
    *s = zero;
    s->state = SUP_BOOT;
    s->last_reject = "";
}

void supervisor_boot_done(supervisor_t *s)
{
    if (s->state == SUP_BOOT) {
        s->state = SUP_DISARMED;
    }
}

/* The causes present right now, whatever the state. */
static uint32_t present_faults(const sup_inputs_t *in)
{
    uint32_t f = 0u;
    f |= in->daq_fresh ? 0u : SUP_FAULT_DAQ_TIMEOUT;
    f |= in->inputs_finite ? 0u : SUP_FAULT_NONFINITE;
    f |= in->inputs_in_range ? 0u : SUP_FAULT_OUT_OF_RANGE;
    f |= in->overrun_limit ? SUP_FAULT_OVERRUN : 0u;
    f |= in->pwm_ok ? 0u : SUP_FAULT_PWM_WRITE;
    f |= in->host_link_lost ? SUP_FAULT_HOST_LINK : 0u;
    f |= in->step_gap ? SUP_FAULT_STEP_GAP : 0u;
    f |= in->watchdog_tripped ? SUP_FAULT_WATCHDOG : 0u;
    f |= in->daq_integrity ? SUP_FAULT_DAQ_INTEGRITY : 0u;
    return f;
}

static const char *arm_refusal(const sup_inputs_t *in)
{
    if (!in->daq_fresh) {
        return "DAQ not fresh";
    }
    if (!in->inputs_finite) {
        return "inputs not finite";
    }
    if (!in->inputs_in_range) {
        return "inputs out of range";
    }
    if (!in->pwm_ok) {
        return "PWM not ready";
    }
    if (!in->params_match) {
        return "parameters differ from the manifest";
    }
    if (in->overrun_limit) {
        return "overrun limit reached";
    }
    if (in->host_link_lost) {
        return "host link lost";
    }
    if (in->step_gap) {
        return "step gap over its limit";
    }
    if (in->watchdog_tripped) {
        return "watchdog tripped";
    }
    if (in->daq_integrity) {
        return "DAQ integrity (second stream)";
    }
    if (in->model_state_bad) {
        return "model state not finite or out of range";
    }
    return NULL;
}

void supervisor_raise(supervisor_t *s, uint32_t causes)
{
    if (causes == 0u || s->state == SUP_BOOT || s->state == SUP_DISARMED) {
        return; /* neutral already; the same checks refuse arming */
    }
    if (s->state != SUP_FAULT) {
        s->fault_count++;
    }
    s->state = SUP_FAULT;
    s->faults |= causes;
    s->last_faults = s->faults;
}

static void step_disarmed(supervisor_t *s, const sup_inputs_t *in)
{
    if (!in->arm_request) {
        return;
    }
    const char *why = arm_refusal(in);
    if (why != NULL) {
        s->arm_rejects++;
        s->last_reject = why;
        return;
    }
    s->last_reject = "";
    s->state = SUP_ARMED;
}

static void step_fault(supervisor_t *s, const sup_inputs_t *in)
{
    if (!in->ack_request) {
        return;
    }
    const uint32_t still = present_faults(in);
    if (still != 0u) {
        s->last_reject = "fault cause still present";
        s->faults |= still;
        return;
    }
    s->faults = 0u;
    s->last_reject = "";
    s->state = SUP_DISARMED;
}

sup_state_t supervisor_step(supervisor_t *s, const sup_inputs_t *in)
{
    if (s->state == SUP_ARMED || s->state == SUP_ACTIVE) {
        supervisor_raise(s, present_faults(in));
    }
    switch (s->state) {
    case SUP_DISARMED:
        step_disarmed(s, in);
        break;
    case SUP_FAULT:
        step_fault(s, in);
        return s->state; /* an acknowledged fault lands in DISARMED, never further */
    case SUP_BOOT:
    case SUP_ARMED:
    case SUP_ACTIVE:
    default:
        break;
    }
    if ((s->state == SUP_ARMED || s->state == SUP_ACTIVE) && in->disarm_request) {
        s->state = SUP_DISARMED;
        return s->state;
    }
    if (s->state == SUP_ARMED && in->ctrl_enabled) {
        s->state = SUP_ACTIVE; /* arming with the controller on goes straight to ACTIVE */
    } else if (s->state == SUP_ACTIVE && !in->ctrl_enabled && in->flaps_at_zero) {
        s->state = SUP_ARMED; /* the controller has faded its flaps back to zero */
    }
    return s->state;
}

bool supervisor_flaps_follow_model(const supervisor_t *s)
{
    return s->state == SUP_ACTIVE;
}

bool supervisor_controller_allowed(const supervisor_t *s)
{
    return s->state == SUP_ARMED || s->state == SUP_ACTIVE;
}

const char *supervisor_state_name(sup_state_t state)
{
    switch (state) {
    case SUP_BOOT:
        return "BOOT";
    case SUP_DISARMED:
        return "DISARMED";
    case SUP_ARMED:
        return "ARMED";
    case SUP_ACTIVE:
        return "ACTIVE";
    case SUP_FAULT:
        return "FAULT";
    default:
        return "?";
    }
}

const char *supervisor_fault_names(uint32_t causes, char *buf, uint32_t size)
{
    static const char *const names[SUP_N_FAULTS] = {
        "DAQ_TIMEOUT", "NONFINITE", "OUT_OF_RANGE", "OVERRUN", "PWM_WRITE", "HOST_LINK",
        "STEP_GAP", "WATCHDOG", "DAQ_INTEGRITY"};
    buf[0] = '\0';
    size_t used = 0u;
    for (uint32_t i = 0u; i < SUP_N_FAULTS; ++i) {
        if ((causes & (1u << i)) != 0u && used + strlen(names[i]) + 2u < size) {
            used += (size_t)snprintf(buf + used, size - used, "%s%s", used ? "|" : "", names[i]);
        }
    }
    if (used == 0u) {
        snprintf(buf, size, "none");
    }
    return buf;
}
