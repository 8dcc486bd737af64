/* XCP slave core: session, memory access, calibration with bounds, seed & key.
 * DAQ lists are in xcp_daq.c, the Ethernet framing in xcp_transport_udp.c. */
#include "xcp_hmac_sha256.h"
#include "xcp_internal.h"

#include <string.h>

#if defined(__BYTE_ORDER__) && (__BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__)
#error "CONNECT reports Intel byte order; a big-endian target needs BYTE_ORDER=1 and swaps"
#endif

#define XCP_PROTOCOL_VERSION 0x01u
#define XCP_TRANSPORT_VERSION 0x01u
#define XCP_DRIVER_VERSION 0x10u
#define COMM_MODE_BASIC_OPTIONAL 0x80u /* GET_COMM_MODE_INFO is available */
#define ACCESS_OK 0u

/* ---- responses ---------------------------------------------------------------------- */

static void send_answer(xcp_slave_t *x, uint16_t size)
{
    if (x->tag_answers) {
        size = xcp_tag_answer(x, size);
    }
    (void)x->cfg.send(x->cfg.send_ctx, x->res, size);
}

void xcp_send_res(xcp_slave_t *x, uint16_t size)
{
    x->res[0] = XCP_PID_RES;
    send_answer(x, size);
}

void xcp_send_err(xcp_slave_t *x, uint8_t code)
{
    x->res[0] = XCP_PID_ERR;
    x->res[1] = code;
    x->stats.cmd_errors++;
    send_answer(x, 2u);
}

/* ---- setup -------------------------------------------------------------------------- */

int xcp_initialize(xcp_slave_t *x, const xcp_config_t *cfg)
{
    if (cfg == NULL || cfg->send == NULL || cfg->secret_size > XCP_SECRET_MAX
        || (cfg->secret_size > 0u && cfg->secret_size < XCP_SECRET_MIN)) {
        return -1; /* a short secret is brute-forced in seconds */
    }
    memset(x, 0, sizeof *x);
    x->cfg = *cfg;
    if (cfg->secret_size > 0u && cfg->secret != NULL) {
        memcpy(x->secret, cfg->secret, cfg->secret_size);
        x->secret_size = cfg->secret_size;
    }
    x->cfg.secret = NULL; /* the copy above is the only one the slave keeps */
    x->protection = XCP_PROTECTED_RESOURCES;
    if (x->cfg.random != NULL) {
        (void)x->cfg.random(x->cfg.random_ctx, x->challenge, XCP_CHALLENGE_BYTES);
    }
    return xcp_ident_register(x);
}

/* XCP addresses are 32 bits: only an image whose data lies below 4 GiB (non-PIE, as built
 * for the A2L) can be described. Refuse anything else rather than truncate. */
static int to_xcp_address(const void *p, uint32_t size, uint32_t *addr)
{
    const uintptr_t a = (uintptr_t)p;
    if (p == NULL || (uint64_t)a + size > 0xFFFFFFFFull) {
        return -1;
    }
    *addr = (uint32_t)a;
    return 0;
}

int xcp_add_region(xcp_slave_t *x, const void *base, uint32_t size)
{
    uint32_t addr;
    if (x->n_regions >= XCP_MAX_REGIONS || to_xcp_address(base, size, &addr) != 0) {
        return -1;
    }
    x->regions[x->n_regions].addr = addr;
    x->regions[x->n_regions].size = size;
    x->regions[x->n_regions].base = (const uint8_t *)base;
    x->n_regions++;
    return 0;
}

/* Every bound must describe a whole float64 inside the segment. */
static int bounds_valid(uint32_t size, const xcp_bound_t *bounds, uint16_t n)
{
    for (uint16_t i = 0u; i < n; ++i) {
        if (bounds[i].offset > size || size - bounds[i].offset < sizeof(double) ||
            !(bounds[i].lo <= bounds[i].hi)) {
            return 0;
        }
    }
    return 1;
}

int xcp_add_cal_segment(xcp_slave_t *x, void *active, void *shadow, uint32_t size,
                        const xcp_bound_t *bounds, uint16_t n_bounds)
{
    uint32_t addr;
    xcp_cal_segment_t *c;
    if (x->n_cal >= XCP_MAX_CAL_SEGMENTS || active == NULL ||
        to_xcp_address(shadow, size, &addr) != 0 || !bounds_valid(size, bounds, n_bounds)) {
        return -1;
    }
    c = &x->cal[x->n_cal++];
    c->active = (uint8_t *)active;
    c->shadow = (uint8_t *)shadow;
    c->addr = addr;
    c->size = size;
    c->bounds = bounds;
    c->n_bounds = n_bounds;
    c->dirty = 0u;
    memcpy(c->shadow, c->active, size);
    return 0;
}

int xcp_add_event(xcp_slave_t *x, const char *name, uint32_t cycle_ns)
{
    if (x->n_events >= XCP_MAX_EVENTS) {
        return -1;
    }
    x->events[x->n_events].name = name;
    x->events[x->n_events].cycle_ns = cycle_ns;
    return (int)x->n_events++;
}

/* ---- memory access ------------------------------------------------------------------ */

/* [addr, addr+size) inside [base, base+len)? Written to be free of overflow. */
static int inside(uint32_t addr, uint32_t size, uint32_t base, uint32_t len)
{
    return addr >= base && size <= len && addr - base <= len - size;
}

/* The readable area (region or calibration shadow) holding byte `addr`: its pointer for
 * `addr` and the XCP address just past its end. NULL if none. */
static const uint8_t *readable_at(const xcp_slave_t *x, uint32_t addr, uint64_t *end)
{
    for (uint16_t i = 0u; i < x->n_regions; ++i) {
        const xcp_region_t *r = &x->regions[i];
        if (inside(addr, 1u, r->addr, r->size)) {
            *end = (uint64_t)r->addr + r->size;
            return r->base + (addr - r->addr);
        }
    }
    for (uint16_t i = 0u; i < x->n_cal; ++i) {
        const xcp_cal_segment_t *c = &x->cal[i];
        if (inside(addr, 1u, c->addr, c->size)) {
            *end = (uint64_t)c->addr + c->size;
            return c->shadow + (addr - c->addr);
        }
    }
    return NULL;
}

/* A range may span areas that touch (neighbouring globals registered one by one; masters
 * merge neighbouring measurements into one ODT entry): XCP addresses are the real
 * addresses, so touching areas are one contiguous piece of memory. Every byte must still
 * be inside some registered area. */
const uint8_t *xcp_resolve_read(const xcp_slave_t *x, uint32_t addr, uint32_t size)
{
    const uint64_t last = (uint64_t)addr + size;
    uint64_t at = addr;
    const uint8_t *first = NULL;
    if (size == 0u || last > 0x100000000ull) {
        return NULL;
    }
    for (uint16_t hops = 0u; at < last && hops <= x->n_regions + x->n_cal; ++hops) {
        uint64_t end = 0u;
        const uint8_t *p = readable_at(x, (uint32_t)at, &end);
        if (p == NULL) {
            return NULL;
        }
        first = first == NULL ? p : first;
        at = end;
    }
    return at >= last ? first : NULL;
}

static xcp_cal_segment_t *find_cal(xcp_slave_t *x, uint32_t addr, uint32_t size)
{
    for (uint16_t i = 0u; i < x->n_cal; ++i) {
        if (inside(addr, size, x->cal[i].addr, x->cal[i].size)) {
            return &x->cal[i];
        }
    }
    return NULL;
}

/* Check a write of data[size] at segment offset `off` against the bounds table without
 * changing anything: every byte must belong to a parameter written whole, and every value
 * must be inside its range. Returns ACCESS_OK or the XCP error code. */
static uint8_t check_cal_write(const xcp_cal_segment_t *c, uint32_t off, const uint8_t *data,
                               uint32_t size)
{
    uint32_t covered = 0u;
    for (uint16_t i = 0u; i < c->n_bounds; ++i) {
        const xcp_bound_t *b = &c->bounds[i];
        double v;
        if (b->offset + sizeof(double) <= off || b->offset >= off + size) {
            continue; /* no overlap */
        }
        if (b->offset < off || b->offset + sizeof(double) > off + size) {
            return XCP_ERR_ACCESS_DENIED; /* part of a double: no meaningful range check */
        }
        memcpy(&v, data + (b->offset - off), sizeof v);
        if (!(v >= b->lo && v <= b->hi)) {
            return XCP_ERR_OUT_OF_RANGE; /* also catches NaN */
        }
        if (b->kind == XCP_BOUND_SWITCH && v != b->lo && v != b->hi) {
            return XCP_ERR_OUT_OF_RANGE; /* a switch is off or on, never in between */
        }
        covered += (uint32_t)sizeof(double);
    }
    return covered == size ? ACCESS_OK : XCP_ERR_WRITE_PROTECTED;
}

/* Write into a calibration shadow; the step boundary makes it active. */
static uint8_t cal_write(xcp_slave_t *x, uint32_t addr, const uint8_t *data, uint32_t size)
{
    xcp_cal_segment_t *c;
    uint8_t err;
    if ((x->protection & XCP_RES_CAL_PAG) != 0u) {
        return XCP_ERR_ACCESS_LOCKED;
    }
    c = find_cal(x, addr, size);
    if (c == NULL) {
        return XCP_ERR_ACCESS_DENIED;
    }
    err = check_cal_write(c, addr - c->addr, data, size);
    if (err == ACCESS_OK) {
        memcpy(c->shadow + (addr - c->addr), data, size);
        c->dirty = 1u;
    }
    return err;
}

int xcp_commit_at_step_boundary(xcp_slave_t *x)
{
    int n = 0;
    for (uint16_t i = 0u; i < x->n_cal; ++i) {
        xcp_cal_segment_t *c = &x->cal[i];
        if (c->dirty) {
            memcpy(c->active, c->shadow, c->size);
            c->dirty = 0u;
            x->stats.commits++;
            n++;
        }
    }
    return n;
}

/* ---- session ------------------------------------------------------------------------ */

static void forget_session_key(xcp_slave_t *x)
{
    memset(x->session_key, 0, sizeof x->session_key);
    x->keyed = 0u;
    x->auth_counter = 0u;
    x->last_heartbeat_ns = 0u;
}

void xcp_end_session(xcp_slave_t *x)
{
    xcp_daq_free(x);
    x->connected = 0u;
    x->protection = XCP_PROTECTED_RESOURCES;
    x->seed_resource = 0u;
    forget_session_key(x);
}

/* The slave ends a session the master did not ask to end: tell it first (XCP event). */
void xcp_terminate_session(xcp_slave_t *x)
{
    if (x->connected) {
        x->res[0] = XCP_PID_EV;
        x->res[1] = XCP_EV_SESSION_TERMINATED;
        (void)x->cfg.send(x->cfg.send_ctx, x->res, 2u);
        x->stats.sessions_terminated++;
    }
    xcp_end_session(x);
}

static void cmd_connect(xcp_slave_t *x)
{
    uint8_t *r = x->res;
    if (!x->connected) {
        xcp_end_session(x); /* a fresh session: locked, no DAQ lists, no stale seed */
        x->connected = 1u;
    }
    r[1] = XCP_RES_CAL_PAG | XCP_RES_DAQ;
    r[2] = COMM_MODE_BASIC_OPTIONAL; /* Intel byte order, byte granularity */
    r[3] = (uint8_t)XCP_MAX_CTO;
    xcp_put_u16(&r[4], (uint16_t)XCP_MAX_DTO);
    r[6] = XCP_PROTOCOL_VERSION;
    r[7] = XCP_TRANSPORT_VERSION;
    xcp_send_res(x, 8u);
}

/* A keyed session ends only by an authenticated DISCONNECT: a forged one is refused. */
static void cmd_disconnect(xcp_slave_t *x)
{
    if (x->keyed) {
        x->stats.disconnects_refused++;
        xcp_send_err(x, XCP_ERR_ACCESS_LOCKED);
        return;
    }
    xcp_end_session(x);
    xcp_send_res(x, 1u);
}

static void cmd_get_status(xcp_slave_t *x)
{
    uint8_t *r = x->res;
    r[1] = xcp_daq_any_running(x) ? XCP_SESSION_DAQ_RUNNING : 0u;
    r[2] = x->protection;
    r[3] = 0u;
    xcp_put_u16(&r[4], 0u);
    xcp_send_res(x, 6u);
}

static void cmd_get_comm_mode_info(xcp_slave_t *x)
{
    uint8_t *r = x->res;
    memset(&r[1], 0, 7u); /* no block modes, no interleaving, no queue */
    r[7] = XCP_DRIVER_VERSION;
    xcp_send_res(x, 8u);
}

/* ---- seed & key --------------------------------------------------------------------- */

static int single_resource(uint8_t r)
{
    return r == XCP_RES_CAL_PAG || r == XCP_RES_DAQ || r == XCP_RES_STIM || r == XCP_RES_PGM;
}

/* After XCP_UNLOCK_FREE_FAILURES failed unlocks in a row, each further attempt waits
 * 100 ms, 200 ms, ... (up to 12.8 s) after the last failure: guessing stays slow. */
int xcp_unlock_blocked(xcp_slave_t *x)
{
    if (x->now_ns < x->unlock_blocked_until_ns) {
        x->stats.unlock_backoffs++;
        xcp_send_err(x, XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE);
        return 1;
    }
    return 0;
}

void xcp_count_unlock_failure(xcp_slave_t *x)
{
    x->stats.unlock_failures++;
    x->unlock_fail_streak++;
    if (x->unlock_fail_streak > XCP_UNLOCK_FREE_FAILURES) {
        uint32_t shift = x->unlock_fail_streak - XCP_UNLOCK_FREE_FAILURES - 1u;
        shift = shift > XCP_UNLOCK_BACKOFF_MAX_SHIFT ? XCP_UNLOCK_BACKOFF_MAX_SHIFT : shift;
        x->unlock_blocked_until_ns =
            x->now_ns + ((uint64_t)XCP_UNLOCK_BACKOFF_MS * 1000000u << shift);
    }
}

static void cmd_get_seed(xcp_slave_t *x, const uint8_t *p)
{
    const uint8_t mode = p[1];
    const uint8_t resource = p[2];
    if (mode > 1u || (mode == 0u && !single_resource(resource))) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
        return;
    }
    if (mode == 1u) { /* the whole seed fits in the first part: nothing remains */
        if (x->seed_resource == 0u) {
            xcp_send_err(x, XCP_ERR_SEQUENCE);
            return;
        }
        x->res[1] = 0u;
        xcp_send_res(x, 2u);
        return;
    }
    if ((x->protection & resource) == 0u) {
        x->res[1] = 0u; /* not protected: length 0 means already unlocked */
        xcp_send_res(x, 2u);
        return;
    }
    if (xcp_unlock_blocked(x)) {
        return;
    }
    if (x->cfg.random == NULL || x->cfg.random(x->cfg.random_ctx, x->seed, XCP_SEED_BYTES)) {
        xcp_send_err(x, XCP_ERR_GENERIC);
        return;
    }
    x->seed_resource = resource;
    x->key_received = 0u;
    x->key_expected_total = 0u;
    x->res[1] = (uint8_t)XCP_SEED_BYTES;
    memcpy(&x->res[2], x->seed, XCP_SEED_BYTES);
    xcp_send_res(x, (uint16_t)(2u + XCP_SEED_BYTES));
}

/* The session key: HMAC-SHA256(secret, label || seed of this CAL/PAG unlock). Fresh per
 * session, known only to whoever knows the secret and saw the seed. */
static void derive_session_key(xcp_slave_t *x)
{
    static const char label[] = "sewt-xcp-session-v1";
    uint8_t msg[sizeof label - 1u + XCP_SEED_BYTES];
    memcpy(msg, label, sizeof label - 1u);
    memcpy(&msg[sizeof label - 1u], x->seed, XCP_SEED_BYTES);
    xcp_hmac_sha256(x->secret, x->secret_size, msg, sizeof msg, x->session_key);
    x->keyed = 1u;
    x->auth_counter = 0u;
    x->last_heartbeat_ns = 0u;
}

/* Verify the collected key; the seed is single-use either way. A wrong key ends the session
 * (as the XCP standard asks), so every new guess costs a CONNECT and a fresh seed: the
 * answer ERR_ACCESS_LOCKED, then EV_SESSION_TERMINATED (the slave ends it, it says so). */
static void finish_unlock(xcp_slave_t *x)
{
    uint8_t expected[XCP_KEY_BYTES];
    const uint8_t resource = x->seed_resource;
    int ok = x->secret_size > 0u && x->key_expected_total == XCP_KEY_BYTES;
    if (ok) {
        xcp_hmac_sha256(x->secret, x->secret_size, x->seed, XCP_SEED_BYTES, expected);
        ok = xcp_equal_ct(expected, x->key, XCP_KEY_BYTES);
    }
    x->seed_resource = 0u;
    if (!ok) {
        xcp_count_unlock_failure(x);
        xcp_send_err(x, XCP_ERR_ACCESS_LOCKED);
        xcp_terminate_session(x);
        return;
    }
    x->unlock_fail_streak = 0u;
    if (resource == XCP_RES_CAL_PAG && x->cfg.auth_writes) {
        derive_session_key(x);
    }
    x->protection &= (uint8_t)~resource;
    x->res[1] = x->protection;
    xcp_send_res(x, 2u);
}

static void cmd_unlock(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    const uint8_t remaining = p[1];
    size_t n = size - 2u;
    if (x->seed_resource == 0u) {
        xcp_send_err(x, XCP_ERR_SEQUENCE);
        return;
    }
    if (x->key_received == 0u) {
        x->key_expected_total = remaining; /* the first part announces the total length */
    }
    if (remaining != (uint8_t)(x->key_expected_total - x->key_received) || n == 0u) {
        x->key_expected_total = 0u; /* inconsistent parts: fail as a wrong key */
        finish_unlock(x);
        return;
    }
    if (n > remaining) {
        n = remaining;
    }
    if (x->key_received + n <= XCP_KEY_BYTES) {
        memcpy(&x->key[x->key_received], &p[2], n);
    }
    x->key_received = (uint8_t)(x->key_received + n);
    if (x->key_received >= x->key_expected_total) {
        finish_unlock(x);
    } else {
        x->res[1] = x->protection;
        xcp_send_res(x, 2u);
    }
}

/* ---- memory commands ---------------------------------------------------------------- */

void xcp_upload_from(xcp_slave_t *x, uint32_t addr, uint32_t n)
{
    const uint32_t tag_bytes = x->tag_answers ? XCP_TAG_BYTES : 0u;
    const uint8_t *src;
    if (n == 0u || n > XCP_MAX_CTO - 1u - tag_bytes) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
        return;
    }
    src = xcp_resolve_read(x, addr, n);
    if (src == NULL) {
        xcp_send_err(x, XCP_ERR_ACCESS_DENIED);
        return;
    }
    memcpy(&x->res[1], src, n);
    x->mta = addr + n;
    xcp_send_res(x, (uint16_t)(1u + n));
}

static void reply_to_write(xcp_slave_t *x, uint32_t addr, uint32_t n, uint8_t err)
{
    if (err != ACCESS_OK) {
        x->stats.writes_rejected++;
        xcp_send_err(x, err);
        return;
    }
    x->mta = addr + n;
    xcp_send_res(x, 1u);
}

void xcp_download_to(xcp_slave_t *x, uint32_t addr, const uint8_t *data, uint32_t n)
{
    const uint8_t err = n == 0u ? XCP_ERR_OUT_OF_RANGE : cal_write(x, addr, data, n);
    if (err == ACCESS_OK) {
        x->stats.writes_accepted++;
    }
    reply_to_write(x, addr, n, err);
}

/* Plain DOWNLOAD/SHORT_DOWNLOAD: refused once the session is keyed (auth_writes). */
static void plain_download(xcp_slave_t *x, uint32_t addr, const uint8_t *data, uint32_t n)
{
    if (x->keyed) {
        x->stats.plain_writes_refused++;
        x->stats.writes_rejected++;
        xcp_send_err(x, XCP_ERR_ACCESS_DENIED);
        return;
    }
    xcp_download_to(x, addr, data, n);
}

/* Address extension 0 is the only address space. */
static int bad_extension(xcp_slave_t *x, uint8_t ext)
{
    if (ext != 0u) {
        xcp_send_err(x, XCP_ERR_OUT_OF_RANGE);
        return 1;
    }
    return 0;
}

static void cmd_set_mta(xcp_slave_t *x, const uint8_t *p)
{
    if (bad_extension(x, p[3])) {
        return;
    }
    x->mta = xcp_get_u32(&p[4]);
    xcp_send_res(x, 1u);
}

static void cmd_short_upload(xcp_slave_t *x, const uint8_t *p)
{
    if (!bad_extension(x, p[3])) {
        xcp_upload_from(x, xcp_get_u32(&p[4]), p[1]);
    }
}

static void cmd_download(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    if (p[1] > size - 2u) {
        x->stats.cmd_syntax++;
        xcp_send_err(x, XCP_ERR_CMD_SYNTAX); /* announces more data than the packet has */
        return;
    }
    plain_download(x, x->mta, &p[2], p[1]);
}

static void cmd_short_download(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    if (p[1] > size - 8u) {
        x->stats.cmd_syntax++;
        xcp_send_err(x, XCP_ERR_CMD_SYNTAX);
        return;
    }
    if (!bad_extension(x, p[3])) {
        plain_download(x, xcp_get_u32(&p[4]), &p[8], p[1]);
    }
}

/* ---- dispatch ----------------------------------------------------------------------- */

/* Minimum packet length of each command, or 0 for a command this slave does not know. */
static size_t min_length(uint8_t cmd)
{
    switch (cmd) {
    case XCP_CMD_CONNECT: case XCP_CMD_UPLOAD: case XCP_CMD_DOWNLOAD:
    case XCP_CMD_START_STOP_SYNCH: case XCP_CMD_UNLOCK: case XCP_CMD_GET_ID:
        return 2u;
    case XCP_CMD_DISCONNECT: case XCP_CMD_GET_STATUS: case XCP_CMD_SYNCH:
    case XCP_CMD_GET_COMM_MODE_INFO: case XCP_CMD_GET_DAQ_CLOCK: case XCP_CMD_FREE_DAQ:
    case XCP_CMD_GET_DAQ_PROCESSOR_INFO: case XCP_CMD_GET_DAQ_RESOLUTION_INFO:
        return 1u;
    case XCP_CMD_GET_SEED: case XCP_CMD_GET_CAL_PAGE:
        return 3u;
    case XCP_CMD_START_STOP_DAQ_LIST: case XCP_CMD_GET_DAQ_EVENT_INFO: case XCP_CMD_ALLOC_DAQ:
    case XCP_CMD_SET_CAL_PAGE:
        return 4u;
    case XCP_CMD_ALLOC_ODT:
        return 5u;
    case XCP_CMD_SET_DAQ_PTR: case XCP_CMD_ALLOC_ODT_ENTRY:
        return 6u;
    case XCP_CMD_USER:
        return 2u;
    case XCP_CMD_SET_MTA: case XCP_CMD_SHORT_UPLOAD: case XCP_CMD_SHORT_DOWNLOAD:
    case XCP_CMD_WRITE_DAQ: case XCP_CMD_SET_DAQ_LIST_MODE:
        return 8u;
    default:
        return 0u;
    }
}

static void dispatch(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    switch (p[0]) {
    case XCP_CMD_CONNECT: cmd_connect(x); break;
    case XCP_CMD_DISCONNECT: cmd_disconnect(x); break;
    case XCP_CMD_GET_STATUS: cmd_get_status(x); break;
    case XCP_CMD_SYNCH: xcp_send_err(x, XCP_ERR_CMD_SYNCH); break;
    case XCP_CMD_GET_COMM_MODE_INFO: cmd_get_comm_mode_info(x); break;
    case XCP_CMD_GET_SEED: cmd_get_seed(x, p); break;
    case XCP_CMD_UNLOCK: cmd_unlock(x, p, size); break;
    case XCP_CMD_SET_MTA: cmd_set_mta(x, p); break;
    case XCP_CMD_UPLOAD: xcp_upload_from(x, x->mta, p[1]); break;
    case XCP_CMD_SHORT_UPLOAD: cmd_short_upload(x, p); break;
    case XCP_CMD_DOWNLOAD: cmd_download(x, p, size); break;
    case XCP_CMD_SHORT_DOWNLOAD: cmd_short_download(x, p, size); break;
    case XCP_CMD_USER: xcp_user_command(x, p, size); break;
    case XCP_CMD_GET_ID: xcp_cmd_get_id(x, p); break;
    case XCP_CMD_GET_CAL_PAGE: xcp_cmd_get_cal_page(x, p); break;
    case XCP_CMD_SET_CAL_PAGE: xcp_cmd_set_cal_page(x, p); break;
    default: xcp_daq_handle(x, p, size); break;
    }
}

void xcp_handle_packet(xcp_slave_t *x, const uint8_t *packet, size_t size, uint64_t now_ns)
{
    size_t need;
    if (packet == NULL || size == 0u) {
        xcp_count_malformed(x);
        return;
    }
    x->now_ns = now_ns;
    if (!x->connected && packet[0] != XCP_CMD_CONNECT) {
        if (!xcp_handle_foreign(x, packet, size, now_ns)) {
            x->stats.rx_unconnected++; /* the standard: a disconnected slave stays silent */
        }
        return;
    }
    x->stats.rx_packets++;
    x->last_rx_ns = now_ns;
    need = min_length(packet[0]);
    if (need == 0u) {
        x->stats.cmd_unknown++;
        xcp_send_err(x, XCP_ERR_CMD_UNKNOWN);
    } else if (size < need || size > XCP_MAX_CTO) {
        x->stats.cmd_syntax++;
        xcp_send_err(x, XCP_ERR_CMD_SYNTAX);
    } else {
        dispatch(x, packet, size);
    }
}

/* ---- link supervision --------------------------------------------------------------- */

int xcp_supervised(const xcp_slave_t *x, uint64_t now_ns)
{
    const uint64_t timeout_ns = (uint64_t)x->cfg.link_timeout_ms * 1000000u;
    if (!x->connected || !x->keyed || x->last_heartbeat_ns == 0u) {
        return 0;
    }
    return timeout_ns == 0u || now_ns <= x->last_heartbeat_ns
           || now_ns - x->last_heartbeat_ns <= timeout_ns;
}

/* Silence no longer ends a session (a silent master keeps it, DAQ included): it only
 * marks a supervised session as lost, which the runtime turns into HOST_LINK if armed. */
void xcp_link_check(xcp_slave_t *x, uint64_t now_ns)
{
    const int supervised = xcp_supervised(x, now_ns);
    if (!supervised && x->was_supervised) {
        x->link_lost = 1u;
        x->stats.link_losses++;
    } else if (supervised) {
        x->link_lost = 0u;
    }
    x->was_supervised = (uint8_t)supervised;
}

int xcp_link_lost(const xcp_slave_t *x)
{
    return x->link_lost != 0u;
}

uint32_t xcp_take_disarm(xcp_slave_t *x)
{
    const uint32_t n = x->disarm_pending;
    x->disarm_pending = 0u;
    return n;
}

int xcp_take_preempted(xcp_slave_t *x)
{
    const int p = x->preempted != 0u;
    x->preempted = 0u;
    if (p) {
        xcp_terminate_session(x);
    }
    return p;
}

int xcp_is_connected(const xcp_slave_t *x)
{
    return x->connected != 0u;
}

void xcp_count_malformed(xcp_slave_t *x)
{
    x->stats.rx_malformed++;
}

void xcp_terminate(xcp_slave_t *x)
{
    xcp_terminate_session(x);
    memset(x->secret, 0, sizeof x->secret);
    x->secret_size = 0u;
}
