/* Standalone XCP test slave: the generated sewt_model at 1 kHz, served over XCP on UDP.
 *
 * It does what the target runtime will do with the slave, in the same order each step:
 *   poll the link (non-blocking) → commit calibration at the step boundary → model step →
 *   DAQ event. The globals below are what the A2L describes; their names are the symbol
 *   map the tests pass to the A2L generator.
 *
 * usage: xcp_test_slave --secret-file PATH [--port N] [--link-timeout-ms T] [--tx-thread 1]
 * --tx-thread 1 sends through the transport's deferred ring, flushed by a second thread.
 * Prints "READY port=N" once bound, "LINK_LOST step=N" when a supervised session's
 * heartbeat goes stale (armed only while supervised, as the runtime),
 * and exits on SIGINT/SIGTERM. Inputs are constant: balance_mx_raw = 1000 counts. */
#include "sewt_model.h"
#include "sewt_xcp_bounds.h"
#include "xcp_slave.h"
#include "xcp_transport_udp.h"

#include <errno.h>
#include <stddef.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define STEP_NS 1000000L

/* ---- what the A2L measures and calibrates (non-static: the symbol table names them) --- */
sewt_model_t sewt_xcp_model;                  /* .x states, .p active parameters */
sewt_model_params_t sewt_xcp_params_shadow;   /* DOWNLOAD target (CHARACTERISTICs) */
sewt_model_in_t sewt_xcp_in;
sewt_model_out_t sewt_xcp_out;
uint32_t sewt_xcp_step_counter;               /* DAQ sample counter */
uint32_t sewt_xcp_commit_step;                /* step at which the last commit took effect */
uint32_t sewt_xcp_link_faults;                /* supervisor stand-in: latched link losses */
uint32_t sewt_xcp_overruns;                   /* periods skipped after a late wake-up */
uint32_t sewt_xcp_tet_ns;                     /* task execution time of the last step */
uint32_t sewt_xcp_tet_max_ns;
uint64_t sewt_xcp_tet_sum_ns;                 /* mean TET over an interval: d(sum)/d(steps) */
uint64_t sewt_xcp_event_sum_ns;               /* of which in xcp_event (DAQ sampling + send) */
xcp_slave_t sewt_xcp_slave;

/* Host commands: a second calibration segment, so arming and the stick reference are as
 * protected (CAL/PAG) and as bounded as parameters, and change at a step boundary. */
typedef struct {
    double arm_request;           /* [1] 0 or 1 */
    double stick_roll_rate_rad_s; /* [rad/s] pilot stick reference */
} sewt_xcp_host_cmd_t;
sewt_xcp_host_cmd_t sewt_xcp_host_cmd;
sewt_xcp_host_cmd_t sewt_xcp_host_cmd_shadow;
uint32_t sewt_xcp_armed; /* supervisor stand-in: armed while requested and supervised */
static const xcp_bound_t host_cmd_bounds[] = {
    {"arm_request", (uint32_t)offsetof(sewt_xcp_host_cmd_t, arm_request), 0.0, 1.0,
     XCP_BOUND_SWITCH},
    {"stick_roll_rate_rad_s", (uint32_t)offsetof(sewt_xcp_host_cmd_t, stick_roll_rate_rad_s),
     -0.5, 0.5, XCP_BOUND_RANGE},
};

static xcp_udp_t g_udp;
static volatile sig_atomic_t g_stop;

/* The deferred sender: flushes the ring every 200 us, outside the real-time step. */
static void *tx_thread(void *arg)
{
    const struct timespec pause = {0, 200000L};
    (void)arg;
    while (!g_stop) {
        (void)xcp_udp_flush(&g_udp);
        nanosleep(&pause, NULL);
    }
    return NULL;
}

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* The deploy-time secret: a file holding hex digits (whitespace ignored). */
static int read_secret(const char *path, uint8_t *out, size_t max, size_t *size)
{
    FILE *f = fopen(path, "r");
    int c, hi = -1;
    *size = 0u;
    if (f == NULL) {
        return -1;
    }
    while ((c = fgetc(f)) != EOF) {
        const int v = hexval(c);
        if (v < 0) continue;
        if (hi < 0) {
            hi = v;
        } else if (*size < max) {
            out[(*size)++] = (uint8_t)(hi * 16 + v);
            hi = -1;
        } else {
            fclose(f);
            return -1;
        }
    }
    fclose(f);
    return *size > 0u && hi < 0 ? 0 : -1;
}

static void timespec_add_ns(struct timespec *t, long ns)
{
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

static int setup(uint16_t port, const uint8_t *secret, size_t secret_size, uint32_t timeout_ms)
{
    xcp_config_t cfg;
    char err[160];
    memset(&cfg, 0, sizeof cfg);
    if (sewt_model_initialize(&sewt_xcp_model) != 0) {
        fprintf(stderr, "model initialize failed\n");
        return -1;
    }
    sewt_xcp_in.balance_mx_raw = 1000.0;
    if (xcp_udp_initialize(&g_udp, "127.0.0.1", port, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    xcp_udp_configure(&g_udp, &cfg);
    cfg.secret = secret;
    cfg.secret_size = secret_size;
    cfg.link_timeout_ms = timeout_ms;
    cfg.auth_writes = 1u; /* as the runtime: writes need the session key after UNLOCK */
    if (xcp_initialize(&sewt_xcp_slave, &cfg) != 0 ||
        sewt_xcp_attach_model(&sewt_xcp_slave, &sewt_xcp_model, &sewt_xcp_params_shadow) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_in, sizeof sewt_xcp_in) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_out, sizeof sewt_xcp_out) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_step_counter, sizeof(uint32_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_commit_step, sizeof(uint32_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_link_faults, sizeof(uint32_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_overruns, sizeof(uint32_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_tet_ns, sizeof(uint32_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_tet_max_ns, sizeof(uint32_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_tet_sum_ns, sizeof(uint64_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_event_sum_ns, sizeof(uint64_t)) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_slave.stats, sizeof sewt_xcp_slave.stats) != 0 ||
        xcp_add_region(&sewt_xcp_slave, &sewt_xcp_armed, sizeof(uint32_t)) != 0 ||
        xcp_add_cal_segment(&sewt_xcp_slave, &sewt_xcp_host_cmd, &sewt_xcp_host_cmd_shadow,
                            sizeof sewt_xcp_host_cmd, host_cmd_bounds, 2u) != 0 ||
        xcp_add_event(&sewt_xcp_slave, "step_1kHz", (uint32_t)STEP_NS) != 0) {
        fprintf(stderr, "xcp setup failed (PIE build? addresses must fit 32 bits)\n");
        return -1;
    }
    printf("READY port=%u\n", (unsigned)xcp_udp_port(&g_udp));
    fflush(stdout);
    return 0;
}

/* One 1 kHz step, in the order the runtime uses. */
static void step(uint64_t now_ns)
{
    const int was_lost = xcp_link_lost(&sewt_xcp_slave);
    uint64_t t0, t1;
    xcp_udp_poll(&g_udp, &sewt_xcp_slave, now_ns);
    if (!was_lost && xcp_link_lost(&sewt_xcp_slave)) {
        sewt_xcp_link_faults++;
        sewt_xcp_host_cmd_shadow.arm_request = 0.0; /* a lost host disarms; re-arm needs */
        sewt_xcp_host_cmd.arm_request = 0.0;        /* a supervising session again */
        printf("LINK_LOST step=%u\n", (unsigned)sewt_xcp_step_counter);
        fflush(stdout);
    }
    if (xcp_commit_at_step_boundary(&sewt_xcp_slave) > 0) {
        sewt_xcp_commit_step = sewt_xcp_step_counter + 1u; /* the step that first uses it */
    }
    sewt_xcp_in.stick_roll_rate_rad_s = sewt_xcp_host_cmd.stick_roll_rate_rad_s;
    if (xcp_take_disarm(&sewt_xcp_slave) > 0u) {
        sewt_xcp_host_cmd.arm_request = sewt_xcp_host_cmd_shadow.arm_request = 0.0;
    }
    sewt_xcp_armed = sewt_xcp_host_cmd.arm_request >= 0.5
                     && xcp_supervised(&sewt_xcp_slave, now_ns);
    sewt_model_step(&sewt_xcp_model, &sewt_xcp_in, &sewt_xcp_out);
    sewt_xcp_step_counter++;
    t0 = xcp_udp_now_ns();
    xcp_event(&sewt_xcp_slave, 0u, now_ns);
    t1 = xcp_udp_now_ns();
    sewt_xcp_event_sum_ns += t1 - t0;
    sewt_xcp_tet_ns = (uint32_t)(t1 - now_ns);
    sewt_xcp_tet_sum_ns += sewt_xcp_tet_ns;
    if (sewt_xcp_tet_ns > sewt_xcp_tet_max_ns) {
        sewt_xcp_tet_max_ns = sewt_xcp_tet_ns;
    }
}

static uint64_t ns_of(const struct timespec *t)
{
    return (uint64_t)t->tv_sec * 1000000000u + (uint64_t)t->tv_nsec;
}

/* Absolute deadlines; after a late wake-up the missed periods are skipped (and counted),
 * never run back to back, as the target runtime does. */
static void run(void)
{
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!g_stop) {
        uint64_t now;
        timespec_add_ns(&next, STEP_NS);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
            if (g_stop) return;
        }
        now = xcp_udp_now_ns();
        while (now > ns_of(&next) + (uint64_t)STEP_NS) {
            timespec_add_ns(&next, STEP_NS);
            sewt_xcp_overruns++;
        }
        step(now);
    }
}

int main(int argc, char **argv)
{
    const char *secret_file = NULL;
    long port = 0, timeout_ms = 500, tx = 0;
    pthread_t sender;
    uint8_t secret[XCP_SECRET_MAX];
    size_t secret_size = 0u;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--secret-file") == 0) secret_file = argv[i + 1];
        else if (strcmp(argv[i], "--port") == 0) port = strtol(argv[i + 1], NULL, 10);
        else if (strcmp(argv[i], "--link-timeout-ms") == 0) timeout_ms = strtol(argv[i + 1], NULL, 10);
        else if (strcmp(argv[i], "--tx-thread") == 0) tx = strtol(argv[i + 1], NULL, 10);
    }
    if (secret_file == NULL || read_secret(secret_file, secret, sizeof secret, &secret_size) ||
        port < 0 || port > 65535 || timeout_ms < 0) {
        fprintf(stderr, "usage: %s --secret-file HEXFILE [--port N] [--link-timeout-ms T]\n", argv[0]);
        return 2;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    if (setup((uint16_t)port, secret, secret_size, (uint32_t)timeout_ms) != 0) {
        return 1;
    }
    xcp_udp_set_deferred(&g_udp, tx != 0);
    if (tx != 0 && pthread_create(&sender, NULL, tx_thread, NULL) != 0) {
        fprintf(stderr, "cannot start the sender thread\n");
        return 1;
    }
    run();
    if (tx != 0) {
        pthread_join(sender, NULL);
    }
    xcp_terminate(&sewt_xcp_slave);
    xcp_udp_terminate(&g_udp);
    sewt_model_terminate(&sewt_xcp_model);
    return 0;
}
