#include "host_link.h"

#include <arpa/inet.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "net_util.h"
#include "sewt_host_cmd_bounds.h"
#include "sewt_target_config.h"
#include "sewt_xcp_bounds.h"
#include "target.h"
#include "xcp_transport_udp.h"

/* Outside sewt_target_t on purpose: the slave holds the secret, and the whole target struct
 * is a readable XCP region. Only sewt_xcp.stats is registered from here. */
static xcp_slave_t sewt_xcp;
static xcp_udp_t sewt_xcp_udp;
static pthread_t sender;
static volatile int sender_running;
static int event_channel = -1;
/* The EPK (A2L MOD_PAR EPK at ADDR_EPK; GET_ID answers it): which definitions and which
 * built-in parameters this executable was generated from. The A2L generator reads these
 * bytes from the ELF and refuses a mismatch with the manifest (codegen/a2l.py). */
const char sewt_target_epk[] = SEWT_TARGET_DEFINITION_SHA256 "/" SEWT_TARGET_PARAMS_SHA256;
/* The name of the A2L a master should open (GET_ID type 1): `sewt load` writes the
 * session A2L DIR/target.a2l with the endpoint this target serves. */
#define SEWT_TARGET_A2L_NAME "target"
static bool enabled;
static uint64_t step_now_ns; /* the time of this step's poll: supervision is judged at it */
static bool stale_at_wake; /* the heartbeat had expired when this step woke */

/* The deferred sender: the kernel's send path (which on loopback also runs the receiver's
 * half) stays out of the real-time step. Normal priority: started before SCHED_FIFO. */
/* DISARM is accepted from anyone: say who, outside the real-time thread. */
static void log_disarms(uint32_t *seen)
{
    const uint32_t n = __atomic_load_n(&sewt_xcp.stats.disarms, __ATOMIC_RELAXED);
    if (n != *seen) {
        struct in_addr a;
        char ip[INET_ADDRSTRLEN];
        a.s_addr = sewt_xcp.stats.disarm_source_ip;
        fprintf(stderr, "sewt-target: DISARM over XCP from %s:%u (%u in total)\n",
                inet_ntop(AF_INET, &a, ip, sizeof ip) ? ip : "?",
                (unsigned)sewt_xcp.stats.disarm_source_port, (unsigned)n);
        *seen = n;
    }
}

static void *sender_main(void *arg)
{
    const struct timespec pause = {0, 200000L};
    uint32_t disarms_seen = 0u;
    (void)arg;
    while (sender_running) {
        (void)xcp_udp_flush(&sewt_xcp_udp);
        log_disarms(&disarms_seen);
        nanosleep(&pause, NULL);
    }
    (void)xcp_udp_flush(&sewt_xcp_udp);
    return NULL;
}

static int hex_digit(int c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

/* The key file: hex digits, whitespace ignored. 0, or -1 (missing, odd, too long, shorter
 * than XCP_SECRET_MIN bytes). */
static int read_key(const char *path, uint8_t *out, size_t max, size_t *size)
{
    FILE *f = fopen(path, "r");
    int c = 0;
    int high = -1;
    *size = 0u;
    if (f == NULL) {
        return -1;
    }
    while ((c = fgetc(f)) != EOF) {
        const int v = hex_digit(c);
        if (v < 0 && c != ' ' && c != '\n' && c != '\r' && c != '\t') {
            break;
        }
        if (v < 0) {
            continue;
        }
        if (high < 0) {
            high = v;
        } else if (*size < max) {
            out[(*size)++] = (uint8_t)(high * 16 + v);
            high = -1;
        } else {
            break;
        }
    }
    const int ok = c == EOF && high < 0 && *size >= XCP_SECRET_MIN; /* short: guessable */
    fclose(f);
    return ok ? 0 : -1;
}

/* --xcp [udp:|tcp:][ADDR:]PORT: UDP unless it says tcp. */
static int open_socket(struct sewt_target *t, char *err, size_t err_size)
{
    struct sockaddr_in where;
    char addr[INET_ADDRSTRLEN];
    const char *spec = t->opt.xcp_endpoint;
    const bool tcp = strncmp(spec, "tcp:", 4) == 0;
    if (tcp || strncmp(spec, "udp:", 4) == 0) {
        spec += 4;
    }
    if (net_parse_endpoint(spec, "0.0.0.0", &where) != 0
        || inet_ntop(AF_INET, &where.sin_addr, addr, sizeof addr) == NULL) {
        snprintf(err, err_size, "--xcp %s: expected [udp:|tcp:][ADDR:]PORT",
                 t->opt.xcp_endpoint);
        return -1;
    }
    return tcp ? xcp_tcp_initialize(&sewt_xcp_udp, addr, ntohs(where.sin_port), err, err_size)
               : xcp_udp_initialize(&sewt_xcp_udp, addr, ntohs(where.sin_port), err, err_size);
}

static int register_memory(struct sewt_target *t)
{
    int rc = sewt_xcp_attach_model(&sewt_xcp, &t->model, &t->params_shadow);
    /* the pointer-free parts of the target the host measures: inputs, outputs, telemetry,
     * commands as committed. Not the rest: its options point into the stack (argv). */
    rc |= xcp_add_region(&sewt_xcp, &t->in, (uint32_t)sizeof t->in);
    rc |= xcp_add_region(&sewt_xcp, &t->out, (uint32_t)sizeof t->out);
    rc |= xcp_add_region(&sewt_xcp, &t->tm, (uint32_t)sizeof t->tm);
    rc |= xcp_add_region(&sewt_xcp, &t->host_cmd, (uint32_t)sizeof t->host_cmd);
    rc |= xcp_add_region(&sewt_xcp, &sewt_xcp.stats, (uint32_t)sizeof sewt_xcp.stats);
    /* the loop's percentiles (A2L tet_pct, wake_latency_pct), not their series: a series
     * starts with its name, a pointer */
    rc |= xcp_add_region(&sewt_xcp, &t->tet.pct, (uint32_t)sizeof t->tet.pct);
    rc |= xcp_add_region(&sewt_xcp, &t->wake_latency.pct,
                         (uint32_t)sizeof t->wake_latency.pct);
    rc |= xcp_add_cal_segment(&sewt_xcp, &t->host_cmd, &t->host_cmd_shadow,
                              (uint32_t)sizeof t->host_cmd, sewt_host_cmd_bounds,
                              (uint16_t)SEWT_N_HOST_CMD_BOUNDS);
    event_channel = xcp_add_event(&sewt_xcp, "step_1kHz", (uint32_t)SEWT_TARGET_TS_NS);
    return rc != 0 || event_channel < 0 ? -1 : 0;
}

int host_link_initialize(struct sewt_target *t, char *err, size_t err_size)
{
    uint8_t secret[XCP_SECRET_MAX];
    size_t secret_size = 0u;
    xcp_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    if (t->opt.key_file == NULL
        || read_key(t->opt.key_file, secret, sizeof secret, &secret_size) != 0) {
        snprintf(err, err_size, "--key %s: expected a file of %u..%u hex digits (the deploy "
                 "key, at least %u bytes)", t->opt.key_file ? t->opt.key_file : "(missing)",
                 2u * XCP_SECRET_MIN, 2u * XCP_SECRET_MAX, XCP_SECRET_MIN);
        return -1;
    }
    if (open_socket(t, err, err_size) != 0) {
        return -1;
    }
    xcp_udp_configure(&sewt_xcp_udp, &cfg);
    cfg.secret = secret;
    cfg.secret_size = secret_size;
    cfg.link_timeout_ms = t->opt.link_timeout_ms;
    cfg.auth_writes = 1u; /* flap-moving writes need the session key (docs/xcp.md) */
    cfg.epk = sewt_target_epk;
    cfg.a2l_name = SEWT_TARGET_A2L_NAME;
    const int rc = xcp_initialize(&sewt_xcp, &cfg);
    memset(secret, 0, sizeof secret); /* the slave keeps its own copy */
    if (rc != 0 || register_memory(t) != 0) {
        snprintf(err, err_size, "XCP setup failed (a PIE build? addresses must fit 32 bits)");
        return -1;
    }
    xcp_udp_set_deferred(&sewt_xcp_udp, 1);
    sender_running = 1;
    if (pthread_create(&sender, NULL, sender_main, NULL) != 0) {
        sender_running = 0;
        snprintf(err, err_size, "cannot start the XCP sender thread");
        return -1;
    }
    enabled = true;
    return 0;
}

/* A counter that moved is one request (however far it moved: the host increments by 1). */
static bool counter_moved(double now, double *seen)
{
    const bool moved = now != *seen;
    *seen = now;
    return moved;
}

/* Switches and the stick take the host's value when the host changed it, so the text port
 * (--allow-cmd-port-control) and XCP can both drive them: last writer wins. */
static void apply_level(double now, double *seen, double *target_value)
{
    if (now != *seen) {
        *target_value = now;
        *seen = now;
    }
}

static void apply_commands(struct sewt_target *t)
{
    host_cmd_t *c = &t->host_cmd;
    host_cmd_t *seen = &t->host_cmd_seen;
    t->arm_request |= counter_moved(c->arm_count, &seen->arm_count);
    t->disarm_request |= counter_moved(c->disarm_count, &seen->disarm_count);
    t->ack_request |= counter_moved(c->ack_count, &seen->ack_count);
    t->reset_request |= counter_moved(c->reset_count, &seen->reset_count);
    apply_level(c->ctrl_enable, &seen->ctrl_enable, &t->ctrl);
    apply_level(c->gla_enable, &seen->gla_enable, &t->gla);
    apply_level(c->stick_roll_rate_rad_s, &seen->stick_roll_rate_rad_s, &t->stick_rad_s);
}

/* A lost host's stick and controller switch are stale: back to zero, in the active and the
 * shadow copy, so a later arm does not pick them up. */
static void forget_levels(struct sewt_target *t)
{
    t->stick_rad_s = 0.0;
    t->ctrl = 0.0;
    t->host_cmd.stick_roll_rate_rad_s = t->host_cmd_shadow.stick_roll_rate_rad_s = 0.0;
    t->host_cmd.ctrl_enable = t->host_cmd_shadow.ctrl_enable = 0.0;
    t->host_cmd_seen.stick_roll_rate_rad_s = t->host_cmd_seen.ctrl_enable = 0.0;
}

void host_link_begin_step(struct sewt_target *t, uint64_t now_ns)
{
    if (!enabled) {
        return;
    }
    const int was_supervised = xcp_supervised(&sewt_xcp, step_now_ns);
    /* the link's age in time BEFORE the queue is read: heartbeats that waited out a freeze
     * in the socket must not make a silent host look alive for this step */
    stale_at_wake = was_supervised && !xcp_supervised(&sewt_xcp, now_ns);
    step_now_ns = now_ns;
    xcp_udp_poll(&sewt_xcp_udp, &sewt_xcp, now_ns);
    if (xcp_commit_at_step_boundary(&sewt_xcp) > 0) {
        t->tm.commits++;
        apply_commands(t);
    }
    if (xcp_take_disarm(&sewt_xcp) > 0u) {
        t->disarm_request = true; /* from any source: the safe direction */
    }
    if (was_supervised && (stale_at_wake || !xcp_supervised(&sewt_xcp, now_ns))) {
        forget_levels(t);
    }
}

static void fill_telemetry(struct sewt_target *t)
{
    target_telemetry_t *m = &t->tm;
    uint32_t oldest = 0u;
    for (uint32_t i = 0u; i < SEWT_CAN_DAQ_N_MESSAGES; ++i) {
        oldest = t->daq.msg[i].age_steps > oldest ? t->daq.msg[i].age_steps : oldest;
    }
    m->step_counter = (uint32_t)t->step;
    m->state = (uint32_t)t->sup.state;
    m->faults = t->sup.faults;
    m->last_faults = t->sup.last_faults;
    m->overruns = (uint32_t)t->sched.overruns;
    m->skipped_periods = (uint32_t)t->sched.skipped_periods;
    m->consecutive_overruns = t->sched.consecutive_overruns;
    m->daq_fresh = sewt_can_daq_all_fresh(&t->daq) ? 1u : 0u;
    m->daq_age_steps = oldest;
    m->host_link_lost = host_link_lost(t) ? 1u : 0u;
    m->arm_rejects = t->sup.arm_rejects;
    m->params_match = t->params_match ? 1u : 0u;
    m->resets = t->resets;
    m->flap1_rad = t->flap_rad[0];
    m->flap2_rad = t->flap_rad[1];
    m->flap3_rad = t->flap_rad[2];
    m->flap4_rad = t->flap_rad[3];
}

void host_link_end_step(struct sewt_target *t, uint64_t now_ns)
{
    fill_telemetry(t);
    if (enabled) {
        xcp_event(&sewt_xcp, (uint16_t)event_channel, now_ns);
    }
}

/* No supervising session (a keyed master whose authenticated heartbeat is fresh): arming
 * is refused, and in ARMED/ACTIVE it is the HOST_LINK fault. */
bool host_link_lost(const struct sewt_target *t)
{
    (void)t;
    return enabled && (stale_at_wake || xcp_supervised(&sewt_xcp, step_now_ns) == 0);
}

bool host_link_connected(const struct sewt_target *t)
{
    (void)t;
    return enabled && xcp_is_connected(&sewt_xcp) != 0;
}

uint16_t host_link_port(const struct sewt_target *t)
{
    (void)t;
    return enabled ? xcp_udp_port(&sewt_xcp_udp) : 0u;
}

void host_link_terminate(struct sewt_target *t)
{
    (void)t;
    if (!enabled) {
        return;
    }
    xcp_terminate(&sewt_xcp);
    sender_running = 0;
    (void)pthread_join(sender, NULL);
    if (sewt_xcp_udp.tcp.enabled) {
        const xcp_tcp_t *c = &sewt_xcp_udp.tcp;
        printf("xcp tcp: accepted=%u evicted=%u closed=%u framing_errors=%u tx_dropped=%u "
               "budget_deferred=%u\n", (unsigned)c->accepted, (unsigned)c->evicted,
               (unsigned)c->closed, (unsigned)c->framing_errors, (unsigned)c->tx_dropped,
               (unsigned)c->budget_deferred);
    }
    xcp_udp_terminate(&sewt_xcp_udp);
    enabled = false;
}
