#include "target.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "params_hash.h"
#include "rt_clock.h"
#include "sewt_pwm_channels.h"
#include "sewt_target_config.h"
#include "sewt_target_params.h"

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
    if (open_pwm(t, err, err_size) != 0 || can_hal_open(&t->can, opt->can_spec, err, err_size) != 0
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
    (void)sewt_can_daq_receive(&t->daq, f->id, f->extended, f->data, f->len);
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

static void supervise(sewt_target_t *t, const sewt_model_in_t *in)
{
    if (t->arm_request) {
        refresh_params_hash(t); /* parameters may have been changed since start */
    }
    sup_inputs_t s;
    s.daq_fresh = sewt_can_daq_all_fresh(&t->daq);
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
    if (!t->pwm_ok && supervisor_flaps_follow_model(&t->sup)) {
        supervisor_raise(&t->sup, SUP_FAULT_PWM_WRITE);
        flap_limits_neutral(&t->limits, t->flap_rad);
        memcpy(t->pulse_ns, t->neutral_ns, sizeof t->pulse_ns);
        (void)pwm_hal_write(&t->pwm, t->pulse_ns); /* the channels that still work go neutral */
    } else if (!t->pwm_ok) {
        supervisor_raise(&t->sup, SUP_FAULT_PWM_WRITE);
    }
}

void sewt_target_step(sewt_target_t *t)
{
    const uint64_t now_ns = (uint64_t)rt_now_ns();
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

void sewt_target_status(const sewt_target_t *t, char *buf, size_t size)
{
    char faults[96];
    char last[96];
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
}

void sewt_target_terminate(sewt_target_t *t)
{
    /* leave the servos holding neutral, not limp: the output stays enabled */
    if (t->pwm.kind != PWM_HAL_NONE) {
        (void)pwm_hal_write(&t->pwm, t->neutral_ns);
        memcpy(t->pulse_ns, t->neutral_ns, sizeof t->pulse_ns);
    }
    pwm_hal_close(&t->pwm);
    can_hal_close(&t->can);
    cmd_port_close(&t->cmd);
    host_link_terminate(t);
    sewt_model_terminate(&t->model);
    sewt_pwm_map_terminate(&t->pwm_map);
}

void sewt_target_print_stats(const sewt_target_t *t, FILE *out)
{
    char faults[96];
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
