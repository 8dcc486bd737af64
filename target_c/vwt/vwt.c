#include "vwt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the wing block's outputs (codegen/blocks/wing.py OUTPUTS), as offsets into `out` */
#define OUT_COUNTS (0u)
#define OUT_M_WR_X (10u)
#define OUT_APPLIED (12u)

static const double pi = 3.14159265358979323846;

int vwt_initialize(vwt_t *v, const vwt_gust_t *gust, double failsafe_ms)
{
    memset(v, 0, sizeof *v);
    if (sewt_wing_initialize(&v->wing) != 0) {
        return -1;
    }
    /* the servo holds neutral until the first datagram: the latch's initial value */
    v->neutral_ns[0] = sewt_wing_initial_state.flap1_latched_ns;
    v->neutral_ns[1] = sewt_wing_initial_state.flap2_latched_ns;
    v->neutral_ns[2] = sewt_wing_initial_state.flap3_latched_ns;
    v->neutral_ns[3] = sewt_wing_initial_state.flap4_latched_ns;
    memcpy(v->pulse_ns, v->neutral_ns, sizeof v->pulse_ns);
    v->gust = *gust;
    v->failsafe_ns = (int64_t)(failsafe_ms * 1e6);
    v->c.last_pwm_step = -1;
    v->running = true;
    return 0;
}

static uint32_t get_u32_be(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

bool vwt_feed_pwm(vwt_t *v, const uint8_t *buf, size_t size, int64_t now_ns)
{
    if (size != VWT_PWM_DATAGRAM_SIZE || get_u32_be(buf) != VWT_PWM_MAGIC) {
        v->c.pwm_rejected++;
        return false;
    }
    v->c.pwm_received++;
    v->c.last_pwm_step = (int64_t)get_u32_be(buf + 4);
    for (uint32_t i = 0u; i < VWT_N_FLAPS; ++i) {
        v->pulse_ns[i] = (double)get_u32_be(buf + 12u + 4u * i);
    }
    v->last_rx_ns = now_ns;
    v->neutral_held = false;
    return true;
}

void vwt_check_silence(vwt_t *v, int64_t now_ns)
{
    if (v->failsafe_ns <= 0 || v->last_rx_ns == 0 || v->neutral_held
        || now_ns - v->last_rx_ns <= v->failsafe_ns) {
        return;
    }
    memcpy(v->pulse_ns, v->neutral_ns, sizeof v->pulse_ns);
    v->neutral_held = true;
    v->c.failsafe++;
    v->c.failsafe_silence_ms = (double)(now_ns - v->last_rx_ns) / 1e6;
}

double vwt_sample_time_s(uint64_t n)
{
    const uint64_t k = n / SEWT_VWT_SAMPLES_PER_STEP;
    const uint64_t j = n % SEWT_VWT_SAMPLES_PER_STEP;
    /* k*Ts + (j*Ts)/3, the SIL's expression: the same double, so the same PWM edges */
    return (double)k * SEWT_VWT_TS_S + (double)j * SEWT_VWT_TS_S / SEWT_VWT_SAMPLES_PER_STEP;
}

double vwt_gust_now(const vwt_t *v)
{
    if (!v->gust.on) {
        return 0.0;
    }
    const double t_s = vwt_sample_time_s(v->wing_samples - v->gust_start_sample);
    return v->gust.amplitude_m_s * sin(2.0 * pi * v->gust.frequency_hz * t_s);
}

static void wing_step(sewt_wing_t *w, const double pulse_ns[4], double gust_m_s, double t_s,
                      const double bias[5], double out[SEWT_WING_N_OUT])
{
    const sewt_wing_in_t in = {pulse_ns[0], pulse_ns[1], pulse_ns[2], pulse_ns[3], gust_m_s,
                               t_s, bias[0], bias[1], bias[2], bias[3], bias[4]};
    sewt_wing_out_t y;
    sewt_wing_step(w, &in, &y);
    memcpy(out, &y, sizeof y); /* the struct holds the outputs in order, doubles only */
}

void vwt_sample(vwt_t *v, double gust_m_s, can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES])
{
    wing_step(&v->wing, v->pulse_ns, gust_m_s, vwt_sample_time_s(v->wing_samples), v->bias,
              v->out);
    v->wing_samples++;
    v->c.samples++;
    sewt_vwt_daq_pack(&v->out[OUT_COUNTS], frames);
}

void vwt_rest_frames(can_frame_t frames[SEWT_VWT_DAQ_N_MESSAGES])
{
    static sewt_wing_t scratch; /* static: no heap, no big stack frame */
    double out[SEWT_WING_N_OUT];
    const double zero[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    (void)sewt_wing_initialize(&scratch);
    const double neutral[4] = {scratch.x.flap1_latched_ns, scratch.x.flap2_latched_ns,
                               scratch.x.flap3_latched_ns, scratch.x.flap4_latched_ns};
    /* at rest, neutral flaps, no gust, no bias: every output is C·0 + D·0 */
    wing_step(&scratch, neutral, 0.0, 0.0, zero, out);
    sewt_vwt_daq_pack(&out[OUT_COUNTS], frames);
}

static bool parse_number(const char *text, bool allow_zero, double *value, char *reply,
                         size_t size)
{
    char *end = NULL;
    const double x = strtod(text, &end);
    if (end == text || *end != '\0' || !isfinite(x) || x < 0.0 || (x == 0.0 && !allow_zero)) {
        snprintf(reply, size, "error: expected a %s number, got '%s'",
                 allow_zero ? "non-negative" : "positive", text);
        return false;
    }
    *value = x;
    return true;
}

/* `bias h,h,h,h,h`: exact values (C99 hex floats) added to what the sensors measure */
static bool parse_bias(vwt_t *v, const char *text, char *reply, size_t size)
{
    double b[VWT_N_BIAS];
    const char *p = text;
    for (uint32_t i = 0u; i < VWT_N_BIAS; ++i) {
        char *end = NULL;
        b[i] = strtod(p, &end);
        if (end == p || !isfinite(b[i]) || *end != (i + 1u < VWT_N_BIAS ? ',' : '\0')) {
            snprintf(reply, size, "error: bias takes 5 comma-separated numbers, got '%s'", text);
            return false;
        }
        p = end + 1;
    }
    memcpy(v->bias, b, sizeof b);
    return true;
}

bool vwt_command(vwt_t *v, const char *text, char *reply, size_t size)
{
    /* 192: `bias` with five full-precision hex floats is ~110 characters in one word */
    char word[3][192] = {{0}};
    char extra[8];
    const int n = sscanf(text, "%191s %191s %191s %7s", word[0], word[1], word[2], extra);
    bool ok = true;
    if (n == 2 && strcmp(word[0], "gust") == 0 && strcmp(word[1], "on") == 0) {
        if (!v->gust.on) {
            v->gust_start_sample = v->wing_samples;
        }
        v->gust.on = true;
    } else if (n == 2 && strcmp(word[0], "gust") == 0 && strcmp(word[1], "off") == 0) {
        v->gust.on = false;
    } else if (n == 3 && strcmp(word[0], "gust") == 0 && strcmp(word[1], "hz") == 0) {
        ok = parse_number(word[2], false, &v->gust.frequency_hz, reply, size);
    } else if (n == 3 && strcmp(word[0], "gust") == 0 && strcmp(word[1], "amp") == 0) {
        ok = parse_number(word[2], true, &v->gust.amplitude_m_s, reply, size);
    } else if (n == 2 && strcmp(word[0], "bias") == 0) {
        ok = parse_bias(v, word[1], reply, size);
    } else if (n == 1 && strcmp(word[0], "quit") == 0) {
        v->running = false;
    } else if (!(n == 1 && strcmp(word[0], "status") == 0)) {
        return false;
    }
    if (ok) {
        vwt_status(v, reply, size);
    }
    return true;
}

void vwt_status(const vwt_t *v, char *buf, size_t size)
{
    const double deg = 180.0 / pi;
    const double *a = &v->out[OUT_APPLIED];
    snprintf(buf, size,
             "samples=%llu late=%llu skipped=%llu frames=%llu pwm=%llu pwm_rejected=%llu "
             "failsafe=%llu failsafe_silence_ms=%.1f gust=%s gust_hz=%g gust_amp_m_s=%g "
             "flaps_deg=%.3f,%.3f,%.3f,%.3f engine=c max_late_us=%lld stalls=%llu stalls_5ms=%llu "
             "send_errors=%llu last_pwm_step=%lld pulse_ns=%.0f,%.0f,%.0f,%.0f "
             "m_wr_x_nm=%.4f phase_error_us=%.1f",
             (unsigned long long)v->c.samples, (unsigned long long)v->c.late,
             (unsigned long long)v->c.skipped, (unsigned long long)v->c.frames_sent,
             (unsigned long long)v->c.pwm_received, (unsigned long long)v->c.pwm_rejected,
             (unsigned long long)v->c.failsafe, v->c.failsafe_silence_ms,
             v->gust.on ? "on" : "off", v->gust.frequency_hz, v->gust.amplitude_m_s,
             a[0] * deg, a[1] * deg, a[2] * deg, a[3] * deg,
             (long long)(v->c.max_late_ns / 1000), (unsigned long long)v->c.stalls,
             (unsigned long long)v->c.stalls_5ms,
             (unsigned long long)v->c.send_errors, (long long)v->c.last_pwm_step,
             v->pulse_ns[0], v->pulse_ns[1], v->pulse_ns[2], v->pulse_ns[3],
             v->out[OUT_M_WR_X], (double)v->c.phase_error_ns / 1e3);
}
