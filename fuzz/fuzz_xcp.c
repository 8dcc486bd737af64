/*
 * Fuzz target: the XCP-on-Ethernet slave as a network peer drives it, structure-aware.
 *
 * The input is not one datagram of random bytes but a program in a small command grammar,
 * so that the fuzzer reaches deep multi-command states (DAQ setup, select, SYNCH, events
 * with oversized entries) instead of spending its time on framing errors:
 *
 *   input   := op*
 *   op      := OP_BYTE fields        (OP_BYTE % N_OPS picks the row of `ops` below)
 *   command := the XCP command code, `head` bytes taken verbatim (modes, sizes, list/ODT
 *              numbers, extensions), then an address if the row has one, then a tail:
 *              p[1] data bytes (DOWNLOAD/SHORT_DOWNLOAD) or a key (UNLOCK)
 *   address := AREA OFF_LO OFF_HI   AREA % 4: 0 measurements, 1 calibration shadow,
 *              2 calibration active (not readable), 3 absolute (4 more bytes, LE)
 *   key     := SPLIT                the valid key for the current seed (the seed source is
 *              fixed), in two UNLOCK parts if SPLIT is 1..31, else in one
 *
 *   auth    := SUB N FLAGS address [N data bytes if SUB is AUTH_DOWNLOAD]: an authenticated
 *              USER_CMD `F1 SUB N 00 ctr [addr] [data] tag` (the address only for AUTH_DOWNLOAD
 *              and AUTH_UPLOAD), its counter the next one (FLAGS bit 0: the last one sent
 *              again, a replay), its tag from the session key the slave derived when the op
 *              is read (bit 1: corrupted)
 *
 * plus control rows: a raw packet (LEN, bytes: unknown commands and bad lengths), a raw
 * datagram (LEN, bytes: framing errors), a step (send the datagram built so far, then
 * commit, event, link check as the runtime does), a pause (time jumps, link timeout), and
 * auth_mode (from now on an UNLOCK keys the session: the scheme the runtime runs).
 * Commands are packed into one datagram until a step, as a master may pack them.
 *
 * Checked on every input, besides ASan and UBSan:
 *   - before every event (the copy into the DTO buffer) the DAQ tables are consistent: every
 *     list, ODT and entry inside its pool, every written entry inside readable memory, and
 *     every ODT of a selected or running list fits in one DTO. A size checked only after the
 *     copy sees an overflow that stays inside the slave struct too late, or never (ASan does
 *     not see an overflow within one object);
 *   - no packet handed to the transport is larger than its kind allows (CTO, DTO);
 *   - nothing outside the registered regions and the shadow is ever written (canaries);
 *   - what reaches the active calibration segment at a commit is inside its bounds.
 * FUZZ_XCP_OPS=1 prints the op table (fuzz/make_seeds.py encodes the seeds with it) and
 * exits; FUZZ_XCP_STATS=1 prints the slave's counters after each input.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "xcp_hmac_sha256.h"
#include "xcp_slave.h"
#include "xcp_transport_udp.h"

#define N_PARAMS 8
#define CANARY 0xA5u
#define SEED_BYTE 0x5Au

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
static uint8_t valid_key[XCP_KEY_BYTES];
static uint64_t now_ns;
static int print_stats;

/* ---- the grammar ------------------------------------------------------------------------- */

enum { TAIL_NONE, TAIL_DATA, TAIL_KEY };
enum { OP_COMMAND, OP_RAW_PACKET, OP_RAW_DATAGRAM, OP_STEP, OP_PAUSE, OP_AUTH, OP_AUTH_MODE };

typedef struct {
    const char *name;
    uint8_t kind;
    uint8_t code;
    uint8_t head;
    uint8_t has_addr;
    uint8_t tail;
} op_t;

static const op_t ops[] = {
    {"CONNECT", OP_COMMAND, 0xFF, 1, 0, TAIL_NONE},
    {"DISCONNECT", OP_COMMAND, 0xFE, 0, 0, TAIL_NONE},
    {"GET_STATUS", OP_COMMAND, 0xFD, 0, 0, TAIL_NONE},
    {"SYNCH", OP_COMMAND, 0xFC, 0, 0, TAIL_NONE},
    {"GET_COMM_MODE_INFO", OP_COMMAND, 0xFB, 0, 0, TAIL_NONE},
    {"GET_SEED", OP_COMMAND, 0xF8, 2, 0, TAIL_NONE},
    {"UNLOCK", OP_COMMAND, 0xF7, 0, 0, TAIL_KEY},
    {"SET_MTA", OP_COMMAND, 0xF6, 3, 1, TAIL_NONE},
    {"UPLOAD", OP_COMMAND, 0xF5, 1, 0, TAIL_NONE},
    {"SHORT_UPLOAD", OP_COMMAND, 0xF4, 3, 1, TAIL_NONE},
    {"DOWNLOAD", OP_COMMAND, 0xF0, 1, 0, TAIL_DATA},
    {"SHORT_DOWNLOAD", OP_COMMAND, 0xED, 3, 1, TAIL_DATA},
    {"SET_DAQ_PTR", OP_COMMAND, 0xE2, 5, 0, TAIL_NONE},
    {"WRITE_DAQ", OP_COMMAND, 0xE1, 3, 1, TAIL_NONE},
    {"SET_DAQ_LIST_MODE", OP_COMMAND, 0xE0, 7, 0, TAIL_NONE},
    {"START_STOP_DAQ_LIST", OP_COMMAND, 0xDE, 3, 0, TAIL_NONE},
    {"START_STOP_SYNCH", OP_COMMAND, 0xDD, 1, 0, TAIL_NONE},
    {"GET_DAQ_CLOCK", OP_COMMAND, 0xDC, 0, 0, TAIL_NONE},
    {"GET_DAQ_PROCESSOR_INFO", OP_COMMAND, 0xDA, 0, 0, TAIL_NONE},
    {"GET_DAQ_RESOLUTION_INFO", OP_COMMAND, 0xD9, 0, 0, TAIL_NONE},
    {"GET_DAQ_EVENT_INFO", OP_COMMAND, 0xD7, 3, 0, TAIL_NONE},
    {"FREE_DAQ", OP_COMMAND, 0xD6, 0, 0, TAIL_NONE},
    {"ALLOC_DAQ", OP_COMMAND, 0xD5, 3, 0, TAIL_NONE},
    {"ALLOC_ODT", OP_COMMAND, 0xD4, 4, 0, TAIL_NONE},
    {"ALLOC_ODT_ENTRY", OP_COMMAND, 0xD3, 5, 0, TAIL_NONE},
    {"GET_ID", OP_COMMAND, 0xFA, 1, 0, TAIL_NONE},
    {"GET_CAL_PAGE", OP_COMMAND, 0xEA, 2, 0, TAIL_NONE},
    {"SET_CAL_PAGE", OP_COMMAND, 0xEB, 3, 0, TAIL_NONE},
    {"USER", OP_COMMAND, 0xF1, 1, 0, TAIL_NONE},
    {"raw_packet", OP_RAW_PACKET, 0, 0, 0, TAIL_NONE},
    {"raw_datagram", OP_RAW_DATAGRAM, 0, 0, 0, TAIL_NONE},
    {"step", OP_STEP, 0, 0, 0, TAIL_NONE},
    {"pause", OP_PAUSE, 0, 0, 0, TAIL_NONE},
    {"auth", OP_AUTH, 0xF1, 0, 0, TAIL_NONE},
    {"auth_mode", OP_AUTH_MODE, 0, 0, 0, TAIL_NONE},
};
#define N_OPS (sizeof ops / sizeof ops[0])

typedef struct {
    const uint8_t *p;
    size_t n;
} stream_t;

static uint8_t take(stream_t *s)
{
    if (s->n == 0u) {
        return 0u;
    }
    s->n--;
    return *s->p++;
}

static uint32_t take_u32(stream_t *s)
{
    uint32_t v = 0u;
    for (unsigned i = 0u; i < 4u; ++i) {
        v |= (uint32_t)take(s) << (8u * i);
    }
    return v;
}

static uint32_t take_address(stream_t *s)
{
    const uint8_t area = take(s) & 3u;
    const uint32_t off = take(s) | ((uint32_t)take(s) << 8);
    switch (area) {
    case 0: return (uint32_t)(uintptr_t)measurements + off;
    case 1: return (uint32_t)(uintptr_t)cal.shadow + off;
    case 2: return (uint32_t)(uintptr_t)cal.active + off;
    default: return take_u32(s);
    }
}

/* ---- the slave's environment ------------------------------------------------------------- */

static int send_packet(void *ctx, const uint8_t *packet, uint16_t size)
{
    (void)ctx;
    const int cto = packet[0] >= 0xFCu; /* RES, ERR, EV, SERV; DTO PIDs are ODT numbers */
    if (size == 0u || size > (cto ? XCP_MAX_CTO : XCP_MAX_DTO)) {
        abort();
    }
    return 0;
}

static int fixed_random(void *ctx, uint8_t *out, size_t size)
{
    (void)ctx;
    memset(out, SEED_BYTE, size); /* fixed: the key op and the seed corpus know the key */
    return 0;
}

static uint64_t fake_clock(void *ctx)
{
    (void)ctx;
    return now_ns;
}

static void check_canaries(void)
{
    static uint8_t canary[32];
    if (canary[0] != CANARY) {
        memset(canary, CANARY, sizeof canary);
    }
    if (memcmp(cal.before, canary, sizeof canary) != 0 ||
        memcmp(cal.between, canary, sizeof canary) != 0 ||
        memcmp(cal.after, canary, sizeof canary) != 0) {
        abort();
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

static int inside(const uint8_t *p, size_t n, const void *base, size_t size)
{
    const uint8_t *b = base;
    return p >= b && n <= size && (size_t)(p - b) <= size - n;
}

/* The DAQ tables as the next event will use them (white box): every list and ODT inside its
 * pool, and every ODT of a selected or running list (what an event copies) inside the entry
 * pool, its written entries inside readable memory, and no larger than one DTO. */
static void check_odt(const xcp_slave_t *x, const xcp_odt_t *o, int first)
{
    uint32_t bytes = 1u + (first ? 4u : 0u);
    if ((uint32_t)o->first_entry + o->n_entries > x->n_entry) {
        abort();
    }
    for (uint16_t e = 0u; e < o->n_entries; ++e) {
        const xcp_odt_entry_t *en = &x->entry[o->first_entry + e];
        if (en->size != 0u && !inside(en->src, en->size, measurements, sizeof measurements) &&
            !inside(en->src, en->size, cal.shadow, sizeof cal.shadow)) {
            abort();
        }
        bytes += en->size;
    }
    if (bytes > XCP_MAX_DTO) {
        abort();
    }
}

static void check_daq_invariants(const xcp_slave_t *x)
{
    if (x->n_daq > XCP_MAX_DAQ_LISTS || x->n_odt > XCP_MAX_ODTS ||
        x->n_entry > XCP_MAX_ODT_ENTRIES) {
        abort();
    }
    for (uint16_t i = 0u; i < x->n_daq; ++i) {
        const xcp_daq_list_t *l = &x->daq[i];
        if ((uint32_t)l->first_odt + l->n_odts > x->n_odt) {
            abort();
        }
        for (uint16_t k = 0u; (l->running || l->selected) && k < l->n_odts; ++k) {
            check_odt(x, &x->odt[l->first_odt + k], k == 0u);
        }
    }
}

static void setup(xcp_slave_t *x)
{
    memset(&cal, CANARY, sizeof cal);
    memset(measurements, 0, sizeof measurements);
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

/* ---- running a program ------------------------------------------------------------------- */

typedef struct {
    uint8_t bytes[XCP_UDP_MAX_DATAGRAM];
    size_t used;
    uint16_t ctr;
} datagram_t;

static void send_datagram(xcp_slave_t *x, datagram_t *d)
{
    if (d->used > 0u) {
        (void)xcp_eth_dispatch(x, d->bytes, d->used, now_ns);
        d->used = 0u;
    }
}

/* Close a step as the runtime does: datagrams in, commit, event, link supervision. */
static void step(xcp_slave_t *x, datagram_t *d)
{
    send_datagram(x, d);
    (void)xcp_commit_at_step_boundary(x);
    check_active_in_bounds();
    measurements[0] += 1.0;
    check_daq_invariants(x);
    xcp_event(x, 0u, now_ns);
    now_ns += 1000000u;
    xcp_link_check(x, now_ns);
    check_canaries();
}

/* Append one framed packet; a full datagram is sent first. */
static void append_packet(xcp_slave_t *x, datagram_t *d, const uint8_t *p, size_t n)
{
    if (d->used + XCP_UDP_HEADER + n > sizeof d->bytes) {
        send_datagram(x, d);
    }
    d->bytes[d->used] = (uint8_t)n;
    d->bytes[d->used + 1u] = (uint8_t)(n >> 8);
    d->bytes[d->used + 2u] = (uint8_t)d->ctr;
    d->bytes[d->used + 3u] = (uint8_t)(d->ctr >> 8);
    memcpy(&d->bytes[d->used + XCP_UDP_HEADER], p, n);
    d->used += XCP_UDP_HEADER + n;
    d->ctr++;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (unsigned i = 0u; i < 4u; ++i) {
        p[i] = (uint8_t)(v >> (8u * i));
    }
}

static void command(xcp_slave_t *x, datagram_t *d, const op_t *op, stream_t *s)
{
    uint8_t p[XCP_MAX_CTO];
    size_t n = 0u;
    p[n++] = op->code;
    for (unsigned i = 0u; i < op->head; ++i) {
        p[n++] = take(s);
    }
    if (op->has_addr) {
        put_u32(&p[n], take_address(s));
        n += 4u;
    }
    if (op->tail == TAIL_DATA) {
        const size_t room = sizeof p - n;
        const size_t data = p[1] < room ? p[1] : room; /* the command's own length byte */
        for (size_t i = 0u; i < data; ++i) {
            p[n++] = take(s);
        }
    } else if (op->tail == TAIL_KEY) {
        const uint8_t split = take(s);
        const size_t first = split > 0u && split < XCP_KEY_BYTES ? split : XCP_KEY_BYTES;
        p[n++] = XCP_KEY_BYTES;
        memcpy(&p[n], valid_key, first);
        append_packet(x, d, p, n + first);
        if (first == XCP_KEY_BYTES) {
            return;
        }
        n = 0u;
        p[n++] = op->code;
        p[n++] = (uint8_t)(XCP_KEY_BYTES - first);
        memcpy(&p[n], valid_key + first, XCP_KEY_BYTES - first);
        n += XCP_KEY_BYTES - first;
    }
    append_packet(x, d, p, n);
}

static uint32_t auth_sent; /* the harness's counter, as the host's: 1, 2, 3, ... per input */

/* An authenticated USER_CMD as the keyed host builds it (white box: the session key the
 * slave derived), so the fuzzer reaches the tagged answers; see `auth` at the top. */
static void auth(xcp_slave_t *x, datagram_t *d, stream_t *s)
{
    enum { HEAD = 8u, AUTH_DOWNLOAD = 0x01u, AUTH_UPLOAD = 0x07u };
    uint8_t p[XCP_MAX_CTO];
    uint8_t mac[XCP_SHA256_BYTES];
    const uint8_t sub = take(s), n = take(s), flags = take(s);
    const uint32_t addr = take_address(s);
    size_t size = HEAD;
    p[0] = 0xF1u;
    p[1] = sub;
    p[2] = n;
    p[3] = 0u;
    put_u32(&p[4], (flags & 1u) ? auth_sent : ++auth_sent);
    if (sub == AUTH_DOWNLOAD || sub == AUTH_UPLOAD) {
        put_u32(&p[size], addr);
        size += 4u;
    }
    for (size_t i = 0u; sub == AUTH_DOWNLOAD && i < n && size < sizeof p - XCP_TAG_BYTES; ++i) {
        p[size++] = take(s);
    }
    xcp_hmac_sha256(x->session_key, sizeof x->session_key, p, size, mac);
    mac[0] ^= (flags & 2u) ? 0x01u : 0x00u;
    memcpy(&p[size], mac, XCP_TAG_BYTES);
    append_packet(x, d, p, size + XCP_TAG_BYTES);
}

static void raw(xcp_slave_t *x, datagram_t *d, stream_t *s, int framed)
{
    uint8_t bytes[XCP_UDP_MAX_DATAGRAM];
    const size_t want = framed ? take(s) : (size_t)take(s) * 4u;
    const size_t n = want < s->n ? want : s->n;
    memcpy(bytes, s->p, n);
    s->p += n;
    s->n -= n;
    if (framed) {
        append_packet(x, d, bytes, n);
    } else {
        send_datagram(x, d);
        (void)xcp_eth_dispatch(x, bytes, n, now_ns);
    }
}

static void run(xcp_slave_t *x, stream_t *s)
{
    datagram_t d;
    d.used = 0u;
    d.ctr = 0u;
    auth_sent = 0u;
    while (s->n > 0u) {
        const op_t *op = &ops[take(s) % N_OPS];
        switch (op->kind) {
        case OP_COMMAND: command(x, &d, op, s); break;
        case OP_RAW_PACKET: raw(x, &d, s, 1); break;
        case OP_RAW_DATAGRAM: raw(x, &d, s, 0); break;
        case OP_STEP: step(x, &d); break;
        case OP_AUTH: auth(x, &d, s); break;
        case OP_AUTH_MODE: x->cfg.auth_writes = 1u; break;
        default: now_ns += (uint64_t)take(s) * 10000000u; break; /* pause: 0..2.55 s */
        }
    }
    step(x, &d);
}

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    uint8_t seed[XCP_SEED_BYTES];
    memset(seed, SEED_BYTE, sizeof seed);
    xcp_hmac_sha256(secret, sizeof secret - 1u, seed, sizeof seed, valid_key);
    print_stats = getenv("FUZZ_XCP_STATS") != NULL;
    if (getenv("FUZZ_XCP_OPS") != NULL) { /* the table, for fuzz/make_seeds.py */
        for (size_t i = 0u; i < N_OPS; ++i) {
            printf("%zu %s %u %u %u %u %u\n", i, ops[i].name, ops[i].kind, ops[i].code,
                   ops[i].head, ops[i].has_addr, ops[i].tail);
        }
        exit(0);
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static xcp_slave_t x;
    stream_t s = {data, size};
    setup(&x);
    now_ns = 0;
    run(&x, &s);
    if (print_stats) { /* to check that a seed reaches where it should */
        fprintf(stderr, "rx=%u errors=%u unlock_failures=%u writes_accepted=%u "
                "writes_rejected=%u commits=%u dto=%u dto_dropped=%u protection=%u "
                "active0=%g auth_accepted=%u auth_rejected=%u\n", x.stats.rx_packets,
                x.stats.cmd_errors, x.stats.unlock_failures, x.stats.writes_accepted,
                x.stats.writes_rejected, x.stats.commits, x.stats.dto_sent,
                x.stats.dto_dropped, x.protection, cal.active[0], x.stats.auth_accepted,
                x.stats.auth_rejected);
    }
    xcp_terminate(&x);
    return 0;
}
