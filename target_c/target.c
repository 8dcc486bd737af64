#include "target.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "params_hash.h"
#include "rt_clock.h"
#include "sewt_pwm_channels.h"
#include "sewt_target_config.h"
#include "sewt_target_params.h"
#include "watchdog.h"

/* Each sysfs channel is re-written and read back every PWM_REFRESH_STEPS x 4 steps (8 ms at
 * 1 kHz): a channel that dies while its duty is constant is a fault within that time. */
#define PWM_REFRESH_STEPS (2u)
/* The roll simulation's documented range (docs/supervisor.md): beyond a half turn or a
 * full turn per second the linearised roll dynamics mean nothing; arming is refused. */
#define ROLL_SIM_PHI_MAX_RAD (3.14159265358979323846)
#define ROLL_SIM_P_MAX_RAD_S (6.28318530717958647692)

/* ---------------------------------------------------------------- initialization */

/* The C safety limits as the executable holds them: symbols, so the proof reads them back
 * from the ELF and compares them with the configuration in physical units. */
const double sewt_target_flap_limit_rad = SEWT_TARGET_FLAP_LIMIT_RAD;
const double sewt_target_flap_rate_limit_rad_s = SEWT_TARGET_FLAP_RATE_LIMIT_RAD_S;

static void refresh_params_hash(sewt_target_t *t)
{
    double values[SEWT_TARGET_N_PARAMS];
    sewt_target_params_values(&t->model.p, values);
    params_hash_compute(sewt_target_param_names, values, SEWT_TARGET_N_PARAMS, t->params_hash);
    t->params_match = strcmp(t->params_hash, t->opt.params_sha256) == 0;
}

static void pulses_for(sewt_target_t *t, const double flap_rad[4], double pulse_ns[4])
{
    const sewt_pwm_map_in_t in = {flap_rad[0], flap_rad[1], flap_rad[2], flap_rad[3]};
    sewt_pwm_map_out_t out;
    sewt_pwm_map_step(&t->pwm_map, &in, &out);
    pulse_ns[0] = out.flap1_pulse_ns;
    pulse_ns[1] = out.flap2_pulse_ns;
    pulse_ns[2] = out.flap3_pulse_ns;
    pulse_ns[3] = out.flap4_pulse_ns;
}

static void compute_neutral(sewt_target_t *t)
{
    const double zero[4] = {0.0, 0.0, 0.0, 0.0};
    double pulse[4];
    pulses_for(t, zero, pulse);
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        t->neutral_ns[i] = (uint32_t)pulse[i];
        t->pulse_ns[i] = t->neutral_ns[i];
    }
}

static int open_pwm(sewt_target_t *t, char *err, size_t err_size)
{
    pwm_hal_setup_t setup;
    setup.period_ns = SEWT_PWM_PERIOD_NS;
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        setup.chip[i] = t->opt.pwm_chip >= 0 ? (uint32_t)t->opt.pwm_chip : sewt_pwm_channels[i].chip;
        setup.channel[i] = sewt_pwm_channels[i].channel;
        setup.initial_duty_ns[i] = t->neutral_ns[i];
    }
    return pwm_hal_open(&t->pwm, t->opt.pwm_spec, &setup, err, err_size);
}

static int start_watchdog(sewt_target_t *t, char *err, size_t err_size)
{
    if (t->opt.lockstep || t->opt.watchdog_ms == 0u) {
        return 0;
    }
    const watchdog_config_t cfg = {t->opt.watchdog_ms, t->opt.realtime, t->opt.priority};
    return watchdog_start(&t->pwm, t->neutral_ns, &cfg, err, err_size);
}

int sewt_target_initialize(sewt_target_t *t, const target_options_t *opt, char *err,
                           size_t err_size)
{
    memset(t, 0, sizeof *t);
    t->opt = *opt;
    supervisor_initialize(&t->sup);
    if (sewt_model_initialize(&t->model) != 0 || sewt_pwm_map_initialize(&t->pwm_map) != 0) {
        snprintf(err, err_size, "generated model built for another real type");
        return -1;
    }
    sewt_can_daq_initialize(&t->daq);
    flap_limits_initialize(&t->limits, sewt_target_flap_limit_rad,
                           sewt_target_flap_rate_limit_rad_s, SEWT_TARGET_TS_S);
    compute_neutral(t);
    refresh_params_hash(t);
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        t->daq_timeout_ns[i] = (int64_t)sewt_can_daq_timeout_steps(i) * SEWT_TARGET_TS_NS;
    }
    if (open_pwm(t, err, err_size) != 0) {
        return -1;
    }
    /* forked now: it inherits the PWM outputs and nothing else */
    if (start_watchdog(t, err, err_size) != 0
        || can_hal_open(&t->can, opt->can_spec, err, err_size) != 0
        || cmd_port_open(&t->cmd, opt->cmd_endpoint, err, err_size) != 0) {
        return -1;
    }
    if (opt->xcp_endpoint != NULL && host_link_initialize(t, err, err_size) != 0) {
        return -1;
    }
    t->pwm_ok = true;
    rt_series_initialize(&t->tet, "TET", 10000);
    rt_series_initialize(&t->wake_latency, "wake latency", 10000);
    rt_series_initialize(&t->period_error, "period jitter", 0);
    supervisor_boot_done(&t->sup);
    return 0;
}

/* ---------------------------------------------------------------- the step */

static void daq_sink(void *ctx, const can_frame_t *f)
{
    sewt_target_t *t = (sewt_target_t *)ctx;
    if (f->rtr || f->fd) {
        t->daq.bad_dlc++; /* a DAQ sends classic data frames only */
        return;
    }
    if (sewt_can_daq_receive(&t->daq, f->id, f->extended, f->data, f->len) != 0) {
        return;
    }
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        if (t->daq.msg[i].frames_step != 0u) {
            t->daq_rx_ns[i] = t->rx_now_ns; /* every message heard since the last step */
        }
    }
}

static bool finite_inputs(const sewt_model_in_t *in)
{
    return isfinite(in->stick_roll_rate_rad_s) && isfinite(in->ctrl_enable)
           && isfinite(in->gla_enable) && isfinite(in->balance_mx_raw) && isfinite(in->acc1_raw)
           && isfinite(in->acc2_raw) && isfinite(in->acc3_raw) && isfinite(in->acc4_raw);
}

static bool is_switch(double v)
{
    return v == 0.0 || v == 1.0;
}

static bool inputs_in_range(const sewt_target_t *t, const sewt_model_in_t *in)
{
    return fabs(in->stick_roll_rate_rad_s) <= SEWT_TARGET_STICK_MAX_RAD_S
           && is_switch(in->ctrl_enable) && is_switch(in->gla_enable)
           && sewt_can_daq_model_in_in_range(in) && !sewt_can_daq_any_out_of_range(&t->daq);
}

static bool flaps_at_zero(const sewt_model_out_t *out)
{
    return out->flap1_cmd_rad == 0.0 && out->flap2_cmd_rad == 0.0 && out->flap3_cmd_rad == 0.0
           && out->flap4_cmd_rad == 0.0;
}

void sewt_target_receive(sewt_target_t *t)
{
    t->rx_now_ns = rt_now_ns();
    (void)can_hal_poll(&t->can, daq_sink, t);
}

static void read_inputs(sewt_target_t *t, sewt_model_in_t *in)
{
    sewt_target_receive(t);
    sewt_can_daq_step(&t->daq);
    memset(in, 0, sizeof *in);
    sewt_can_daq_to_model_in(&t->daq, in);
    in->stick_roll_rate_rad_s = t->stick_rad_s;
    in->ctrl_enable = t->ctrl;
    in->gla_enable = t->gla;
}

/* Arming check: every model state finite, the roll simulation inside its range. */
static void check_model_state(sewt_target_t *t)
{
    const double *x = (const double *)&t->model.x;
    const uint32_t n = (uint32_t)(sizeof t->model.x / sizeof x[0]);
    t->model_state_bad = false;
    t->bad_state[0] = '\0';
    for (uint32_t i = 0u; i < n; ++i) {
        if (!isfinite(x[i])) {
            snprintf(t->bad_state, sizeof t->bad_state, "state[%u]=%a", (unsigned)i, x[i]);
            t->model_state_bad = true;
            return;
        }
    }
    if (!(fabs(t->model.x.roll_sim_phi_rad) <= ROLL_SIM_PHI_MAX_RAD)) {
        snprintf(t->bad_state, sizeof t->bad_state, "roll_sim_phi_rad=%a",
                 t->model.x.roll_sim_phi_rad);
        t->model_state_bad = true;
    } else if (!(fabs(t->model.x.roll_sim_p_rad_s) <= ROLL_SIM_P_MAX_RAD_S)) {
        snprintf(t->bad_state, sizeof t->bad_state, "roll_sim_p_rad_s=%a",
                 t->model.x.roll_sim_p_rad_s);
        t->model_state_bad = true;
    }
}

/* The paper's "resetting signals": every model state back to its initial value, the
 * (possibly recalibrated) parameters kept. Only while DISARMED: the flaps are neutral and
 * the controller held off, so nothing jumps. */
static void apply_reset(sewt_target_t *t)
{
    if (!t->reset_request) {
        return;
    }
    t->reset_request = false;
    if (t->sup.state != SUP_DISARMED) {
        t->reset_rejects++;
        return;
    }
    const sewt_model_params_t live = t->model.p;
    (void)sewt_model_initialize(&t->model);
    t->model.p = live;
    t->resets++;
}

static void supervise(sewt_target_t *t, const sewt_model_in_t *in)
{
    apply_reset(t);
    if (t->arm_request) {
        refresh_params_hash(t); /* parameters may have been changed since start */
        check_model_state(t);
        /* "PWM ready" is measured now, not remembered from the last write */
        t->pwm_ok = t->pwm_ok && pwm_hal_check_all(&t->pwm) == 0;
    }
    sup_inputs_t s;
    memset(&s, 0, sizeof s);
    s.daq_fresh = sewt_can_daq_all_fresh(&t->daq) && !t->daq_stale_in_time;
    s.inputs_finite = finite_inputs(in);
    s.inputs_in_range = s.inputs_finite && inputs_in_range(t, in);
    s.overrun_limit = t->opt.overrun_limit > 0u
                      && t->sched.consecutive_overruns >= t->opt.overrun_limit;
    s.pwm_ok = t->pwm_ok;
    s.params_match = t->params_match;
    s.ctrl_enabled = in->ctrl_enable == 1.0;
    s.flaps_at_zero = flaps_at_zero(&t->out);
    s.arm_request = t->arm_request;
    s.disarm_request = t->disarm_request;
    s.ack_request = t->ack_request;
    s.host_link_lost = host_link_lost(t);
    s.step_gap = t->step_gap;
    s.watchdog_tripped = watchdog_trips() != t->watchdog_trips_seen;
    t->watchdog_trips_seen = watchdog_trips();
    s.daq_integrity = t->can.udp_peer.anomaly_step;
    t->can.udp_peer.anomaly_step = false;
    s.model_state_bad = t->model_state_bad;
    t->arm_request = t->disarm_request = t->ack_request = false;
    (void)supervisor_step(&t->sup, &s);
}

static void run_model(sewt_target_t *t, sewt_model_in_t *in)
{
    /* the controller runs only when the supervisor allows it: a clean state at engagement */
    if (!supervisor_controller_allowed(&t->sup)) {
        in->ctrl_enable = 0.0;
    }
    sewt_model_step(&t->model, in, &t->out);
    const double f[4] = {t->out.flap1_cmd_rad, t->out.flap2_cmd_rad, t->out.flap3_cmd_rad,
                         t->out.flap4_cmd_rad};
    for (uint32_t i = 0u; i < FLAP_LIMITS_N; ++i) {
        t->flap_rad[i] = f[i];
        if (!isfinite(f[i])) {
            supervisor_raise(&t->sup, SUP_FAULT_NONFINITE);
        }
    }
}

static bool pulses_valid(const double pulse_ns[4])
{
    for (uint32_t i = 0u; i < 4u; ++i) {
        if (!(pulse_ns[i] >= 0.0 && pulse_ns[i] <= (double)SEWT_PWM_PERIOD_NS)) {
            return false;
        }
    }
    return true;
}

static void drive_servos(sewt_target_t *t)
{
    if (supervisor_flaps_follow_model(&t->sup)) {
        flap_limits_apply(&t->limits, t->flap_rad);
    } else {
        flap_limits_neutral(&t->limits, t->flap_rad);
    }
    double pulse[4];
    pulses_for(t, t->flap_rad, pulse);
    if (!pulses_valid(pulse)) {
        supervisor_raise(&t->sup, SUP_FAULT_NONFINITE);
        flap_limits_neutral(&t->limits, t->flap_rad);
        pulses_for(t, t->flap_rad, pulse);
    }
    for (uint32_t i = 0u; i < PWM_HAL_N_CHANNELS; ++i) {
        t->pulse_ns[i] = (uint32_t)pulse[i];
    }
    t->pwm_ok = pwm_hal_write(&t->pwm, t->pulse_ns) == 0;
    if (t->step % PWM_REFRESH_STEPS == 0u && pwm_hal_refresh(&t->pwm) != 0) {
        t->pwm_ok = false; /* a dead channel, though its duty did not change */
    }
    if (!t->pwm_ok && supervisor_flaps_follow_model(&t->sup)) {
        supervisor_raise(&t->sup, SUP_FAULT_PWM_WRITE);
        flap_limits_neutral(&t->limits, t->flap_rad);
        memcpy(t->pulse_ns, t->neutral_ns, sizeof t->pulse_ns);
        (void)pwm_hal_write(&t->pwm, t->pulse_ns); /* the channels that still work go neutral */
    } else if (!t->pwm_ok) {
        supervisor_raise(&t->sup, SUP_FAULT_PWM_WRITE);
    }
}

/* Free run: the time since the previous step's start, on CLOCK_MONOTONIC. A step that
 * starts too late (a freeze, a stall) is a fault in this very step, whatever the overrun
 * counters say: a stopped process counts no overruns. */
static void check_step_gap(sewt_target_t *t, int64_t now_ns)
{
    t->step_gap = false;
    if (t->opt.lockstep || t->prev_step_ns == 0) {
        t->prev_step_ns = now_ns;
        return;
    }
    const int64_t gap_us = (now_ns - t->prev_step_ns) / 1000;
    t->prev_step_ns = now_ns;
    t->last_gap_us = (uint32_t)(gap_us < 0xffffffffLL ? gap_us : 0xffffffffLL);
    t->max_gap_us = t->last_gap_us > t->max_gap_us ? t->last_gap_us : t->max_gap_us;
    if (t->opt.max_step_gap_us > 0u && t->last_gap_us > t->opt.max_step_gap_us) {
        t->step_gap = true;
        t->fault_gap_us = t->last_gap_us;
    }
}

/* Free run: each DAQ message's age in time, measured BEFORE this step drains the input, so
 * frames queued during a freeze cannot make a stale feed look fresh. */
static void check_daq_age(sewt_target_t *t, int64_t now_ns)
{
    t->daq_stale_in_time = false;
    int64_t oldest_ns = 0;
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES && !t->opt.lockstep; ++i) {
        const int64_t age_ns = now_ns - t->daq_rx_ns[i];
        oldest_ns = age_ns > oldest_ns ? age_ns : oldest_ns;
        t->daq_stale_in_time |= age_ns > t->daq_timeout_ns[i];
    }
    oldest_ns /= 1000;
    t->daq_age_us = (uint32_t)(oldest_ns < 0xffffffffLL ? oldest_ns : 0xffffffffLL);
}

void sewt_target_step(sewt_target_t *t)
{
    const uint64_t now_ns = (uint64_t)rt_now_ns();
    t->step_start_ns = (int64_t)now_ns;
    check_step_gap(t, (int64_t)now_ns);
    check_daq_age(t, (int64_t)now_ns);
    /* the host's writes take effect here, between two steps, before the model sees them */
    host_link_begin_step(t, now_ns);
    read_inputs(t, &t->in);
    supervise(t, &t->in);
    run_model(t, &t->in);
    drive_servos(t);
    if (t->slow_steps_left > 0u) {
        t->slow_steps_left--;
        rt_busy_wait_ns(t->slow_step_ns);
    }
    t->step++;
    watchdog_kick();
    host_link_end_step(t, now_ns); /* DAQ samples this step, complete */
}

/* ---------------------------------------------------------------- commands and status */

void sewt_target_command(sewt_target_t *t, const cmd_t *cmd)
{
    switch (cmd->kind) {
    case CMD_ARM:
        t->arm_request = true;
        break;
    case CMD_DISARM:
        t->disarm_request = true;
        break;
    case CMD_ACK:
        t->ack_request = true;
        break;
    case CMD_RESET:
        t->reset_request = true;
        break;
    case CMD_STICK:
        t->stick_rad_s = cmd->value;
        break;
    case CMD_CTRL:
        t->ctrl = cmd->value;
        break;
    case CMD_GLA:
        t->gla = cmd->value;
        break;
    case CMD_INJECT_SLOW:
        if (t->opt.allow_inject) {
            /* at most 1 s per step: a test hook, not a way to hang the target */
            t->slow_step_ns = (int64_t)((cmd->value < 1e6 ? cmd->value : 1e6) * 1e3);
            t->slow_steps_left = cmd->count;
        }
        break;
    case CMD_INJECT_STATE:
        /* a test hook for the arming check on the model's states (issue 10 item 3): no
         * input reaches a bad state any more, the check stays as defence in depth */
        if (t->opt.allow_inject && t->sup.state == SUP_DISARMED
            && cmd->count < sizeof t->model.x / sizeof(double)) {
            double *x = (double *)&t->model.x;
            x[cmd->count] = cmd->value;
        }
        break;
    case CMD_QUIT:
        t->quit = true;
        break;
    case CMD_TICK:
    case CMD_STATUS:
    case CMD_NONE:
    case CMD_BAD:
    default:
        break;
    }
}

static void underscore_spaces(const char *in, char *out, size_t size)
{
    snprintf(out, size, "%s", in[0] ? in : "-");
    for (char *p = out; *p; ++p) {
        *p = *p == ' ' ? '_' : *p;
    }
}

/* The supervision-in-time, watchdog, input-budget and PWM-refresh figures: appended to the
 * status line (keys added, never renamed). */
static void timing_status(const sewt_target_t *t, char *buf, size_t size)
{
    char hist[256];
    rt_series_bins_text(&t->tet, hist, sizeof hist);
    snprintf(buf, size,
             " last_gap_us=%u max_gap_us=%u fault_gap_us=%u daq_age_us=%u watchdog_trips=%u "
             "watchdog_silence_us=%u can_foreign=%llu seq_anomalies=%llu oversize=%llu "
             "budget_hits=%llu can_bytes=%llu pwm_refreshes=%llu pwm_refresh_errors=%llu "
             "bad_state=%s resets=%u reset_rejects=%u tet_p99_us=%lld tet_max_us=%lld tet_hist=%s",
             t->last_gap_us, t->max_gap_us, t->fault_gap_us, t->daq_age_us, watchdog_trips(),
             watchdog_last_silence_us(), (unsigned long long)t->can.udp_peer.foreign_datagrams,
             (unsigned long long)t->can.udp_peer.seq_anomalies,
             (unsigned long long)t->can.oversize_datagrams,
             (unsigned long long)t->can.budget_exhausted, (unsigned long long)t->can.bytes_in,
             (unsigned long long)t->pwm.refreshes, (unsigned long long)t->pwm.refresh_errors,
             t->bad_state[0] ? t->bad_state : "-", t->resets, t->reset_rejects,
             (long long)(rt_series_percentile_ns(&t->tet, 0.99) / 1000),
             (long long)(t->tet.count ? t->tet.max_ns / 1000 : 0), hist);
}

void sewt_target_status(const sewt_target_t *t, char *buf, size_t size)
{
    char faults[160];
    char last[160];
    char reject[64];
    underscore_spaces(t->sup.last_reject, reject, sizeof reject);
    snprintf(buf, size,
             "state=%s faults=%s last_faults=%s step=%llu overruns=%llu skipped=%llu "
             "consecutive=%u max_consecutive=%u can_frames=%llu daq_frames=%u,%u unknown_id=%u "
             "bad_dlc=%u out_of_range=%u short_datagrams=%llu bad_headers=%llu truncated=%llu "
             "cmd_bad=%llu pwm_errors=%llu arm_rejects=%u reject=%s fresh=%d,%d "
             "pulse_ns=%u,%u,%u,%u params_match=%d fault_count=%llu xcp_port=%u "
             "xcp_connected=%d host_link_lost=%d definition=%s",
             supervisor_state_name(t->sup.state),
             supervisor_fault_names(t->sup.faults, faults, sizeof faults),
             supervisor_fault_names(t->sup.last_faults, last, sizeof last),
             (unsigned long long)t->step, (unsigned long long)t->sched.overruns,
             (unsigned long long)t->sched.skipped_periods, t->sched.consecutive_overruns,
             t->sched.max_consecutive_overruns, (unsigned long long)t->can.frames,
             t->daq.msg[0].frames_total,
             SEWT_CAN_DAQ_N_MESSAGES > 1u ? t->daq.msg[SEWT_CAN_DAQ_N_MESSAGES - 1u].frames_total : 0u,
             t->daq.unknown_id, t->daq.bad_dlc, t->daq.out_of_range_total,
             (unsigned long long)t->can.udp.short_datagrams,
             (unsigned long long)t->can.udp.bad_headers, (unsigned long long)t->can.udp.truncated,
             (unsigned long long)t->cmd.bad, (unsigned long long)t->pwm.write_errors,
             t->sup.arm_rejects, reject, t->daq.msg[0].fresh,
             t->daq.msg[SEWT_CAN_DAQ_N_MESSAGES - 1u].fresh, t->pulse_ns[0], t->pulse_ns[1],
             t->pulse_ns[2], t->pulse_ns[3], t->params_match,
             (unsigned long long)t->sup.fault_count, (unsigned)host_link_port(t),
             host_link_connected(t), host_link_lost(t), SEWT_TARGET_DEFINITION_SHA256);
    const size_t used = strlen(buf);
    if (used + 1u < size) {
        timing_status(t, buf + used, size - used);
    }
}

void sewt_target_terminate(sewt_target_t *t)
{
    /* leave the servos holding neutral, not limp: the output stays enabled */
    if (t->pwm.kind != PWM_HAL_NONE) {
        (void)pwm_hal_rewrite(&t->pwm, t->neutral_ns);
        memcpy(t->pulse_ns, t->neutral_ns, sizeof t->pulse_ns);
    }
    watchdog_stop(); /* after the neutral write: never a moment unguarded */
    pwm_hal_close(&t->pwm);
    can_hal_close(&t->can);
    cmd_port_close(&t->cmd);
    host_link_terminate(t);
    sewt_model_terminate(&t->model);
    sewt_pwm_map_terminate(&t->pwm_map);
}

void sewt_target_print_stats(const sewt_target_t *t, FILE *out)
{
    char faults[160];
    fprintf(out, "sewt-target: %llu steps, %llu overruns (max %u consecutive), %llu periods "
            "skipped, state %s, last faults %s, %llu CAN frames (%u unknown id, %u bad DLC), "
            "%llu PWM write errors\n",
            (unsigned long long)t->step, (unsigned long long)t->sched.overruns,
            t->sched.max_consecutive_overruns, (unsigned long long)t->sched.skipped_periods,
            supervisor_state_name(t->sup.state),
            supervisor_fault_names(t->sup.last_faults, faults, sizeof faults),
            (unsigned long long)t->can.frames, t->daq.unknown_id, t->daq.bad_dlc,
            (unsigned long long)t->pwm.write_errors);
    rt_series_print(&t->tet, out);
    rt_series_print(&t->wake_latency, out);
    rt_series_print(&t->period_error, out);
}
