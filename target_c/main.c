/* sewt-target: command line, then the free-running 1 kHz loop or the lockstep loop. */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rt_clock.h"
#include "sewt_can_daq.h"
#include "sewt_pwm_channels.h"
#include "sewt_target_config.h"
#include "target.h"

/* static: the whole target lives in .bss, nothing on the heap */
static sewt_target_t target;
static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void print_help(FILE *out)
{
    fprintf(out,
        "usage: sewt-target [options]\n"
        "\n"
        "Runs the generated sewt model every %.3f ms: DAQ over CAN in, supervisor, model,\n"
        "flap limits (+-%.4g rad, %.4g rad/s, applied last), pwm_map, PWM out.\n"
        "Starts DISARMED with the flaps at neutral; see docs/supervisor.md.\n"
        "\n"
        "options:\n"
        "  --can SPEC          DAQ input: udp:[ADDR:]PORT[=PEER[:PORT]] (cannelloni format;\n"
        "                      only PEER may feed it, else the first sender) or\n"
        "                      socketcan:IFNAME (default udp:127.0.0.1:20000)\n"
        "  --pwm SPEC          servo output: sysfs[:ROOT] (ROOT default /sys/class/pwm) or\n"
        "                      udp:HOST:PORT (default sysfs)\n"
        "  --pwm-chip N        use pwmchipN for every channel (default: the table's)\n"
        "  --cmd [ADDR:]PORT   operator command port, UDP text (default 127.0.0.1:20001)\n"
        "  --lockstep          step once per 'tick' command instead of on the clock\n"
        "  --duration S        free run: stop after S seconds (default 0: until quit/signal)\n"
        "  --steps N           stop after N steps (default 0: unlimited)\n"
        "  --overrun-limit N   FAULT after N consecutive overruns (default 5; 0: never)\n"
        "  --max-step-gap-ms T free run: a step starting more than T ms after the previous\n"
        "                      one (a freeze, a stall) is the STEP_GAP fault (default 3\n"
        "                      periods; independent of --overrun-limit)\n"
        "  --watchdog-ms T     free run: a watchdog process drives every PWM output neutral\n"
        "                      when the loop is silent for T ms or the target dies (default\n"
        "                      20; 0: no watchdog)\n"
        "  --priority P        SCHED_FIFO priority (default 80)\n"
        "  --no-rt             do not try mlockall / SCHED_FIFO\n"
        "  --params-sha256 H   expected parameter hash (default: the manifest's,\n"
        "                      %s)\n"
        "  --allow-inject      accept 'inject slow US [STEPS]' (tests of the overrun policy)\n"
        "                      and, while DISARMED, 'inject state INDEX VALUE' (tests of\n"
        "                      the arming check on the model's states)\n"
        "  --xcp [udp:|tcp:][ADDR:]PORT  serve XCP on UDP, or on TCP with tcp: (default\n"
        "                      off; ADDR default 0.0.0.0): DAQ of every signal on event\n"
        "                      step_1kHz, parameters and operator commands as calibration,\n"
        "                      writable only after seed & key (the same rules on both)\n"
        "  --key FILE          the XCP seed & key secret (hex), created at deploy\n"
        "  --link-timeout-ms T XCP master silent this long in ARMED/ACTIVE: HOST_LINK fault\n"
        "                      (default 500)\n"
        "  --allow-cmd-port-control  with --xcp, still accept arm/disarm/ack/stick/ctrl/gla\n"
        "                      on the (unauthenticated) command port\n"
        "  --verbose           print every supervisor state change\n"
        "  --help              this text\n"
        "\n"
        "commands on the command port (one per datagram): arm, disarm, ack, stick RAD_S,\n"
        "ctrl 0|1, gla 0|1, tick [FRAMES], status, quit; with --xcp only tick, status,\n"
        "quit unless --allow-cmd-port-control. Statistics are printed at exit.\n"
        "DAQ: %u messages at %u bit/s; each step uses the mean of the raw samples received\n"
        "since the previous step, held when none arrived.\n",
        SEWT_TARGET_TS_S * 1e3, SEWT_TARGET_FLAP_LIMIT_RAD, SEWT_TARGET_FLAP_RATE_LIMIT_RAD_S,
        SEWT_TARGET_PARAMS_SHA256, (unsigned)SEWT_CAN_DAQ_N_MESSAGES, (unsigned)SEWT_CAN_DAQ_BITRATE);
}

static int bad_option(const char *opt, const char *why)
{
    fprintf(stderr, "sewt-target: %s: %s (see --help)\n", opt, why);
    return 2;
}

static bool parse_number(const char *text, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    *out = strtod(text, &end);
    return errno == 0 && end != text && *end == '\0' && *out >= lo && *out <= hi;
}

static int parse_options(int argc, char **argv, target_options_t *o)
{
    o->can_spec = "udp:127.0.0.1:20000";
    o->pwm_spec = "sysfs";
    o->cmd_endpoint = "127.0.0.1:20001";
    o->params_sha256 = SEWT_TARGET_PARAMS_SHA256;
    o->pwm_chip = -1;
    o->realtime = true;
    o->priority = 80;
    o->overrun_limit = 5u;
    o->link_timeout_ms = 500u;
    o->max_step_gap_us = (uint32_t)(3 * SEWT_TARGET_TS_NS / 1000);
    o->watchdog_ms = 20u;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        double x = 0.0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_help(stdout);
            exit(0);
        } else if (strcmp(a, "--lockstep") == 0) {
            o->lockstep = true;
        } else if (strcmp(a, "--no-rt") == 0) {
            o->realtime = false;
        } else if (strcmp(a, "--allow-inject") == 0) {
            o->allow_inject = true;
        } else if (strcmp(a, "--verbose") == 0) {
            o->verbose = true;
        } else if (strcmp(a, "--allow-cmd-port-control") == 0) {
            o->allow_cmd_port_control = true;
        } else if (v == NULL) {
            return bad_option(a, "unknown option or missing value");
        } else if (strcmp(a, "--can") == 0) {
            o->can_spec = v;
        } else if (strcmp(a, "--pwm") == 0) {
            o->pwm_spec = v;
        } else if (strcmp(a, "--cmd") == 0) {
            o->cmd_endpoint = v;
        } else if (strcmp(a, "--xcp") == 0) {
            o->xcp_endpoint = v;
        } else if (strcmp(a, "--key") == 0) {
            o->key_file = v;
        } else if (strcmp(a, "--link-timeout-ms") == 0) {
            if (!parse_number(v, 1, 60000, &x)) {
                return bad_option(a, "expected 1..60000 ms");
            }
            o->link_timeout_ms = (uint32_t)x;
        } else if (strcmp(a, "--max-step-gap-ms") == 0) {
            if (!parse_number(v, 0.001, 60000, &x)) {
                return bad_option(a, "expected 0.001..60000 ms");
            }
            o->max_step_gap_us = (uint32_t)(x * 1000.0);
        } else if (strcmp(a, "--watchdog-ms") == 0) {
            if (!parse_number(v, 0, 60000, &x)) {
                return bad_option(a, "expected 0..60000 ms");
            }
            o->watchdog_ms = (uint32_t)x;
        } else if (strcmp(a, "--params-sha256") == 0) {
            if (strlen(v) != 64u) {
                return bad_option(a, "expected 64 hex digits");
            }
            o->params_sha256 = v;
        } else if (strcmp(a, "--pwm-chip") == 0) {
            if (!parse_number(v, 0, 1e6, &x)) {
                return bad_option(a, "expected a chip number");
            }
            o->pwm_chip = (long)x;
        } else if (strcmp(a, "--duration") == 0) {
            if (!parse_number(v, 0, 1e7, &o->duration_s)) {
                return bad_option(a, "expected seconds >= 0");
            }
        } else if (strcmp(a, "--steps") == 0) {
            if (!parse_number(v, 0, 1e15, &x)) {
                return bad_option(a, "expected a step count >= 0");
            }
            o->max_steps = (uint64_t)x;
        } else if (strcmp(a, "--overrun-limit") == 0) {
            if (!parse_number(v, 0, 1e9, &x)) {
                return bad_option(a, "expected a count >= 0");
            }
            o->overrun_limit = (uint32_t)x;
        } else if (strcmp(a, "--priority") == 0) {
            if (!parse_number(v, 1, 99, &x)) {
                return bad_option(a, "expected 1..99");
            }
            o->priority = (int)x;
        } else {
            return bad_option(a, "unknown option");
        }
        if (v != NULL && strcmp(a, "--lockstep") != 0 && strcmp(a, "--no-rt") != 0
            && strcmp(a, "--allow-inject") != 0 && strcmp(a, "--verbose") != 0
            && strcmp(a, "--allow-cmd-port-control") != 0) {
            ++i; /* the value just consumed */
        }
    }
    if (o->xcp_endpoint != NULL && o->key_file == NULL) {
        return bad_option("--xcp", "needs --key FILE (the seed & key secret)");
    }
    return 0;
}

static sup_state_t reported_state = SUP_BOOT;

static void report_state_change(sewt_target_t *t)
{
    if (t->opt.verbose && t->sup.state != reported_state) {
        char f[96];
        printf("step %llu: %s -> %s (faults %s)\n", (unsigned long long)t->step,
               supervisor_state_name(reported_state), supervisor_state_name(t->sup.state),
               supervisor_fault_names(t->sup.faults, f, sizeof f));
        fflush(stdout);
    }
    reported_state = t->sup.state;
}

static bool done(const sewt_target_t *t)
{
    return stop_requested || t->quit || (t->opt.max_steps > 0u && t->step >= t->opt.max_steps);
}

/* With the host link, the unauthenticated text port must not move anything: operator
 * commands come over XCP, behind seed & key. */
static bool operator_command(cmd_kind_t kind)
{
    return kind == CMD_ARM || kind == CMD_DISARM || kind == CMD_ACK || kind == CMD_STICK
           || kind == CMD_CTRL || kind == CMD_GLA || kind == CMD_RESET;
}

/* Commands that need an answer get it at once; the rest wait for the next step. */
static void handle_command(sewt_target_t *t, const cmd_t *cmd)
{
    static char line[3072]; /* static: the status line is long, the loop's stack stays small */
    if (t->opt.xcp_endpoint != NULL && !t->opt.allow_cmd_port_control
        && operator_command(cmd->kind)) {
        t->cmd.bad++;
        cmd_port_reply(&t->cmd, "error: operator commands come over XCP (--xcp); "
                                "see --allow-cmd-port-control");
    } else if (cmd->kind == CMD_STATUS) {
        sewt_target_status(t, line, sizeof line);
        cmd_port_reply(&t->cmd, line);
    } else if (cmd->kind == CMD_QUIT) {
        sewt_target_command(t, cmd);
        cmd_port_reply(&t->cmd, "bye");
    } else if (cmd->kind == CMD_BAD) {
        cmd_port_reply(&t->cmd, "error: unknown command");
    } else if ((cmd->kind == CMD_INJECT_SLOW || cmd->kind == CMD_INJECT_STATE)
               && !t->opt.allow_inject) {
        t->cmd.bad++;
        cmd_port_reply(&t->cmd, "refused: inject needs --allow-inject");
    } else {
        sewt_target_command(t, cmd);
    }
}

static void drain_commands(sewt_target_t *t)
{
    cmd_t cmd;
    /* bounded, like the CAN input: a command flood cannot stretch the step */
    for (uint32_t i = 0u; i < 32u && cmd_port_next(&t->cmd, &cmd, 0); ++i) {
        if (cmd.kind == CMD_TICK) {
            t->ticks_ignored++; /* free run: the clock drives the steps */
        } else {
            handle_command(t, &cmd);
        }
    }
}

/* For XCP: seen by the host in the next step's sample (a step cannot measure itself). */
static void note_tet(sewt_target_t *t, int64_t tet_ns)
{
    const uint32_t v = tet_ns > 0 ? (uint32_t)(tet_ns < 0xffffffffLL ? tet_ns : 0xffffffffLL) : 0u;
    t->tm.tet_ns = v;
    t->tm.tet_max_ns = v > t->tm.tet_max_ns ? v : t->tm.tet_max_ns;
    t->tm.tet_sum_ns += v;
}

static void run_free(sewt_target_t *t)
{
    const int64_t period_ns = SEWT_TARGET_TS_NS;
    const int64_t start_ns = rt_now_ns() + period_ns;
    const int64_t end_ns = t->opt.duration_s > 0.0
                               ? start_ns + (int64_t)(t->opt.duration_s * 1e9) : INT64_MAX;
    rt_schedule_initialize(&t->sched, period_ns, start_ns);
    bool previous_overran = false;
    while (!done(t)) {
        const int64_t wake_ns = rt_schedule_wait(&t->sched);
        const int64_t begin_ns = rt_now_ns();
        if (begin_ns >= end_ns) {
            break;
        }
        drain_commands(t);
        sewt_target_step(t);
        const int64_t finish_ns = rt_now_ns();
        const uint64_t overruns_before = t->sched.overruns;
        rt_schedule_step_done(&t->sched, finish_ns);
        rt_series_add(&t->tet, finish_ns - begin_ns);
        note_tet(t, finish_ns - begin_ns);
        rt_series_add(&t->wake_latency, begin_ns - wake_ns);
        /* jitter of regular periods only: after an overrun the gap is a skip, counted apart */
        if (t->last_start_ns != 0 && !previous_overran) {
            rt_series_add(&t->period_error, begin_ns - t->last_start_ns - period_ns);
        }
        previous_overran = t->sched.overruns != overruns_before;
        t->last_start_ns = begin_ns;
        report_state_change(t);
    }
}

/* Lockstep: a tick runs one step once the CAN frames it announces have arrived, so the
 * result does not depend on how the host's datagrams raced each other. */
static void catch_up_frames(sewt_target_t *t, uint64_t frames_expected)
{
    int waited_ms = 0;
    while (t->can.frames < frames_expected && waited_ms < 2000) {
        const uint64_t before = t->can.frames;
        sewt_target_receive(t);
        if (t->can.frames == before && !can_hal_wait_readable(&t->can, 10)) {
            waited_ms += 10;
        }
    }
}

/* `name=v,v,...` in exact hex floats: the model's inputs and outputs as the step used them,
 * so the proof compares every stage, not only the pulses (the structs hold doubles only). */
static size_t append_hex_list(char *buf, size_t size, size_t at, const char *name,
                              const double *v, size_t n)
{
    for (size_t i = 0u; i < n && at < size; ++i) {
        const int w = snprintf(buf + at, size - at, "%s%a", i == 0u ? name : ",", v[i]);
        at += w > 0 ? (size_t)w : 0u;
    }
    return at < size ? at : size;
}

static void run_lockstep(sewt_target_t *t)
{
    char line[4096];
    while (!done(t)) {
        cmd_t cmd;
        if (!cmd_port_next(&t->cmd, &cmd, 100)) {
            continue;
        }
        if (cmd.kind != CMD_TICK) {
            handle_command(t, &cmd);
            continue;
        }
        catch_up_frames(t, cmd.count);
        const int64_t begin_ns = rt_now_ns();
        sewt_target_step(t);
        const int64_t tet_ns = rt_now_ns() - begin_ns;
        rt_series_add(&t->tet, tet_ns);
        note_tet(t, tet_ns);
        report_state_change(t);
        size_t at = (size_t)snprintf(
            line, sizeof line,
            "step=%llu state=%s faults=0x%x pulse_ns=%u,%u,%u,%u flap_rad=%a,%a,%a,%a",
            (unsigned long long)(t->step - 1u), supervisor_state_name(t->sup.state),
            (unsigned)t->sup.faults, t->pulse_ns[0], t->pulse_ns[1], t->pulse_ns[2],
            t->pulse_ns[3], t->flap_rad[0], t->flap_rad[1], t->flap_rad[2], t->flap_rad[3]);
        at = append_hex_list(line, sizeof line, at, " in=", (const double *)&t->in,
                             sizeof t->in / sizeof(double));
        (void)append_hex_list(line, sizeof line, at, " out=", (const double *)&t->out,
                              sizeof t->out / sizeof(double));
        cmd_port_reply(&t->cmd, line);
    }
}

int main(int argc, char **argv)
{
    target_options_t opt;
    memset(&opt, 0, sizeof opt);
    const int rc = parse_options(argc, argv, &opt);
    if (rc != 0) {
        return rc;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN); /* a vanished PWM reader is a write error, not a kill */
    char err[256];
    if (sewt_target_initialize(&target, &opt, err, sizeof err) != 0) {
        fprintf(stderr, "sewt-target: %s\n", err);
        sewt_target_terminate(&target);
        return 1;
    }
    if (opt.realtime && !opt.lockstep) {
        target.realtime_ok = rt_make_realtime(opt.priority, target.realtime_note,
                                              sizeof target.realtime_note);
        if (!target.realtime_ok) {
            fprintf(stderr, "sewt-target: warning: not real-time: %s\n", target.realtime_note);
        }
    }
    printf("sewt-target: ready (%s, %.0f Hz, can %s, pwm %s, cmd %s, params %s, xcp %u, "
           "definition %s)\n",
           opt.lockstep ? "lockstep" : "free run", 1.0 / SEWT_TARGET_TS_S, opt.can_spec,
           opt.pwm_spec, opt.cmd_endpoint, target.params_match ? "match" : "DIFFER",
           (unsigned)host_link_port(&target), SEWT_TARGET_DEFINITION_SHA256);
    fflush(stdout);
    reported_state = target.sup.state;
    if (opt.lockstep) {
        run_lockstep(&target);
    } else {
        run_free(&target);
    }
    sewt_target_terminate(&target);
    sewt_target_print_stats(&target, stdout);
    fflush(stdout);
    return 0;
}
