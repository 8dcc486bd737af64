/* Lockstep harness for the XCP slave core: no socket, no clock, driven line by line.
 *
 * stdin, one command per line; every command's output ends with a line ".":
 *   D <hex>          datagram into xcp_eth_dispatch (LEN CTR packet ...); prints "R <hex>"
 *                    for each packet the slave sends (responses and DTOs, no header)
 *   C                commit at the step boundary; prints "K <segments committed>"
 *   E <ts_ns>        DAQ event on channel 0 at ts_ns; prints the DTOs as "R <hex>"
 *   T <now_ns>       link supervision at now_ns; prints "L <link_lost>"
 *   S                statistics as "S name=value ..."
 *   H <key> <msg>    HMAC-SHA256 (hex in, hex out): "H <mac>"  (key/msg "-" = empty)
 *   P <odt> <n> <size>  white box, past every protocol check: ODT <odt> of the pool gets
 *                    <n> entries of <size> bytes each (reading h_poke); prints "P ok". For
 *                    send_odt's own bound, which no command sequence may reach any more
 *   Q                quit
 * At start it prints "M <name> <addr> <size>" for the regions it registered, then ".".
 * Seeds come from a counter, so a test can reproduce them; the secret is argv[1] (hex). */
#include "sewt_model.h"
#include "sewt_xcp_bounds.h"
#include "xcp_hmac_sha256.h"
#include "xcp_slave.h"
#include "xcp_transport_udp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LINE_MAX_CHARS 8192

sewt_model_params_t h_active;
sewt_model_params_t h_shadow;
double h_signals[4] = {1.5, -2.25, 3.0, 4.0};
uint32_t h_counter = 7u;
double h_split[4] = {10.0, 20.0, 30.0, 40.0}; /* registered as two touching halves */
static uint8_t h_poke[255];
static xcp_slave_t g_x;
static uint8_t g_seed_counter;

static int send_print(void *ctx, const uint8_t *p, uint16_t size)
{
    (void)ctx;
    printf("R ");
    for (uint16_t i = 0u; i < size; ++i) printf("%02x", p[i]);
    printf("\n");
    return 0;
}

static int counter_random(void *ctx, uint8_t *out, size_t size)
{
    (void)ctx;
    for (size_t i = 0u; i < size; ++i) out[i] = (uint8_t)(g_seed_counter + i);
    g_seed_counter++;
    return 0;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Hex text → bytes; returns the byte count or -1. "-" is empty. */
static long unhex(const char *s, uint8_t *out, size_t max)
{
    size_t n = 0u;
    if (strcmp(s, "-") == 0) return 0;
    while (s[0] != '\0' && s[0] != '\n' && s[0] != ' ') {
        const int hi = hexval(s[0]), lo = hexval(s[1]);
        if (hi < 0 || lo < 0 || n >= max) return -1;
        out[n++] = (uint8_t)(hi * 16 + lo);
        s += 2;
    }
    return (long)n;
}

static void print_stats(void)
{
    const xcp_stats_t *s = &g_x.stats;
    printf("S rx_packets=%u rx_malformed=%u rx_unconnected=%u cmd_errors=%u cmd_unknown=%u "
           "cmd_syntax=%u unlock_failures=%u writes_rejected=%u writes_accepted=%u commits=%u "
           "dto_sent=%u dto_dropped=%u rx_locked_cut=%u connected=%d protection=%u\n",
           s->rx_packets, s->rx_malformed, s->rx_unconnected, s->cmd_errors, s->cmd_unknown,
           s->cmd_syntax, s->unlock_failures, s->writes_rejected, s->writes_accepted, s->commits,
           s->dto_sent, s->dto_dropped, s->rx_locked_cut, xcp_is_connected(&g_x),
           g_x.protection);
}

static void hmac_cmd(char *args)
{
    static uint8_t key[1024], msg[2048];
    uint8_t mac[XCP_SHA256_BYTES];
    char *space = strchr(args, ' ');
    long nk, nm;
    if (space == NULL) { printf("H error\n"); return; }
    *space = '\0';
    nk = unhex(args, key, sizeof key);
    nm = unhex(space + 1, msg, sizeof msg);
    if (nk < 0 || nm < 0) { printf("H error\n"); return; }
    xcp_hmac_sha256(key, (size_t)nk, msg, (size_t)nm, mac);
    printf("H ");
    for (unsigned i = 0u; i < XCP_SHA256_BYTES; ++i) printf("%02x", mac[i]);
    printf("\n");
}

static void poke_cmd(const char *args)
{
    unsigned odt = 0u, n = 0u, size = 0u;
    xcp_odt_t *o;
    if (sscanf(args, "%u %u %u", &odt, &n, &size) != 3 || odt >= XCP_MAX_ODTS ||
        n > XCP_MAX_ODT_ENTRIES || size > sizeof h_poke) {
        printf("P error\n");
        return;
    }
    o = &g_x.odt[odt];
    if (o->first_entry + n > XCP_MAX_ODT_ENTRIES) {
        printf("P error\n");
        return;
    }
    o->n_entries = (uint16_t)n;
    for (unsigned e = 0u; e < n; ++e) {
        g_x.entry[o->first_entry + e].src = h_poke;
        g_x.entry[o->first_entry + e].size = (uint8_t)size;
    }
    printf("P ok\n");
}

/* GET_ID answers these (the runtime's are the manifest hashes and "target"). */
static const char h_epk[] = "harness-epk/0123456789abcdef";

static int setup(const char *secret_hex)
{
    static uint8_t secret[XCP_SECRET_MAX];
    xcp_config_t cfg;
    const long n = unhex(secret_hex, secret, sizeof secret);
    memset(&cfg, 0, sizeof cfg);
    cfg.send = send_print;
    cfg.random = counter_random;
    cfg.secret = secret;
    cfg.secret_size = n > 0 ? (size_t)n : 0u;
    cfg.link_timeout_ms = 100u;
    cfg.epk = h_epk;
    cfg.a2l_name = "harness";
    h_active = sewt_model_default_params;
    return n < 0 || xcp_initialize(&g_x, &cfg) ||
           xcp_add_region(&g_x, h_signals, sizeof h_signals) ||
           xcp_add_region(&g_x, &h_counter, sizeof h_counter) ||
           xcp_add_region(&g_x, &h_split[0], 2u * sizeof(double)) ||
           xcp_add_region(&g_x, &h_split[2], 2u * sizeof(double)) ||
           xcp_add_region(&g_x, &h_active, sizeof h_active) ||
           xcp_add_cal_segment(&g_x, &h_active, &h_shadow, sizeof h_shadow, sewt_xcp_param_bounds,
                               SEWT_XCP_N_PARAM_BOUNDS) ||
           xcp_add_event(&g_x, "step_1kHz", 1000000u) != 0;
}

static void command(char *line)
{
    static uint8_t buf[LINE_MAX_CHARS / 2];
    long n;
    switch (line[0]) {
    case 'D':
        n = unhex(line + 2, buf, sizeof buf);
        if (n < 0) printf("X bad hex\n");
        else (void)xcp_eth_dispatch(&g_x, buf, (size_t)n, 0u);
        break;
    case 'C': printf("K %d\n", xcp_commit_at_step_boundary(&g_x)); break;
    case 'E': xcp_event(&g_x, 0u, strtoull(line + 2, NULL, 10)); break;
    case 'T':
        xcp_link_check(&g_x, strtoull(line + 2, NULL, 10));
        printf("L %d\n", xcp_link_lost(&g_x));
        break;
    case 'S': print_stats(); break;
    case 'H': hmac_cmd(line + 2); break;
    case 'P': poke_cmd(line + 2); break;
    default: printf("X unknown\n"); break;
    }
}

int main(int argc, char **argv)
{
    static char line[LINE_MAX_CHARS];
    if (argc != 2 || setup(argv[1]) != 0) {
        fprintf(stderr, "usage: %s SECRET_HEX\n", argv[0]);
        return 2;
    }
    printf("M signals %lu %lu\n", (unsigned long)(uintptr_t)h_signals, (unsigned long)sizeof h_signals);
    printf("M counter %lu %lu\n", (unsigned long)(uintptr_t)&h_counter, (unsigned long)sizeof h_counter);
    printf("M split %lu %lu\n", (unsigned long)(uintptr_t)h_split, (unsigned long)sizeof h_split);
    printf("M active %lu %lu\n", (unsigned long)(uintptr_t)&h_active, (unsigned long)sizeof h_active);
    printf("M epk %lu %lu\n", (unsigned long)(uintptr_t)h_epk, (unsigned long)sizeof h_epk);
    printf("M shadow %lu %lu\n.\n", (unsigned long)(uintptr_t)&h_shadow, (unsigned long)sizeof h_shadow);
    fflush(stdout);
    while (fgets(line, sizeof line, stdin) != NULL && line[0] != 'Q') {
        line[strcspn(line, "\n")] = '\0';
        command(line);
        printf(".\n");
        fflush(stdout);
    }
    xcp_terminate(&g_x);
    return 0;
}
