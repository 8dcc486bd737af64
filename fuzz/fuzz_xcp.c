/*
 * Fuzz target: the XCP-on-Ethernet slave, framing and command parser, as a network peer
 * sees it. The input is a sequence of datagrams, each prefixed by its length (u16 BE);
 * after each one the harness closes a step (commit, event, link check) as the runtime does.
 *
 * Invariants checked on every input, besides the sanitizers:
 *   - nothing outside the registered regions and the shadow is ever written (canaries);
 *   - what reaches the active calibration segment at a commit is inside its bounds;
 *   - no packet handed to the transport is larger than the negotiated maximum.
 * The seed & key random source is fixed, so the seed corpus can carry a valid UNLOCK
 * (fuzz/seeds/xcp was made by fuzz/make_seeds.py) and the fuzzer reaches calibration.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "xcp_slave.h"
#include "xcp_transport_udp.h"

#define N_PARAMS 8
#define CANARY 0xA5u

typedef struct {
    uint8_t before[32];
    double active[N_PARAMS];
    uint8_t between[32];
    double shadow[N_PARAMS];
    uint8_t after[32];
} cal_t;

static cal_t cal;
static double measurements[64];
static xcp_bound_t bounds[N_PARAMS];
static char bound_names[N_PARAMS][8];
static const uint8_t secret[] = "sewt-fuzz-secret";
static uint64_t now_ns;

static int send_packet(void *ctx, const uint8_t *packet, uint16_t size)
{
    (void)ctx;
    (void)packet;
    if (size > XCP_MAX_DTO) {
        abort();
    }
    return 0;
}

static int fixed_random(void *ctx, uint8_t *out, size_t size)
{
    (void)ctx;
    memset(out, 0x5A, size); /* fixed: the seed corpus holds the matching key */
    return 0;
}

static uint64_t fake_clock(void *ctx)
{
    (void)ctx;
    return now_ns;
}

static void check_canaries(void)
{
    for (size_t i = 0; i < sizeof cal.before; ++i) {
        if (cal.before[i] != CANARY || cal.between[i] != CANARY || cal.after[i] != CANARY) {
            abort();
        }
    }
}

static void check_active_in_bounds(void)
{
    for (int i = 0; i < N_PARAMS; ++i) {
        if (!(cal.active[i] >= bounds[i].lo && cal.active[i] <= bounds[i].hi)) {
            abort();
        }
    }
}

static void setup(xcp_slave_t *x)
{
    memset(&cal, CANARY, sizeof cal);
    for (int i = 0; i < N_PARAMS; ++i) {
        cal.active[i] = 0.0;
        bound_names[i][0] = (char)('a' + i);
        bound_names[i][1] = '\0';
        bounds[i] = (xcp_bound_t){bound_names[i], (uint32_t)(i * sizeof(double)), -1.0, 1.0,
                                 XCP_BOUND_RANGE};
    }
    const xcp_config_t cfg = {send_packet, NULL, fixed_random, NULL, fake_clock, NULL,
                              secret, sizeof secret - 1u, 100u};
    if (xcp_initialize(x, &cfg) != 0 || xcp_add_region(x, measurements, sizeof measurements)
        || xcp_add_cal_segment(x, cal.active, cal.shadow, sizeof cal.shadow, bounds, N_PARAMS)
        || xcp_add_event(x, "step_1ms", 1000000u) < 0) {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static xcp_slave_t x;
    setup(&x);
    now_ns = 0;
    while (size >= 2u) {
        size_t n = ((size_t)data[0] << 8) | data[1];
        data += 2;
        size -= 2;
        if (n > size) {
            n = size;
        }
        (void)xcp_eth_dispatch(&x, data, n, now_ns);
        data += n;
        size -= n;
        (void)xcp_commit_at_step_boundary(&x);
        check_active_in_bounds();
        measurements[0] += 1.0;
        xcp_event(&x, 0u, now_ns);
        now_ns += 1000000u;
        xcp_link_check(&x, now_ns);
        check_canaries();
    }
    if (getenv("FUZZ_XCP_STATS") != NULL) { /* to check that a seed reaches where it should */
        fprintf(stderr, "rx=%u errors=%u unlock_failures=%u writes_accepted=%u "
                "writes_rejected=%u commits=%u dto=%u active0=%g\n", x.stats.rx_packets,
                x.stats.cmd_errors, x.stats.unlock_failures, x.stats.writes_accepted,
                x.stats.writes_rejected, x.stats.commits, x.stats.dto_sent, cal.active[0]);
    }
    xcp_terminate(&x);
    return 0;
}
