/* USER_CMD: authenticated commands inside a keyed session, and the three commands any
 * source may send (DISARM, HELLO, PREEMPT). The scheme is in docs/xcp.md,
 * "Authenticated commands". */
#include "xcp_hmac_sha256.h"
#include "xcp_internal.h"

#include <string.h>

#define AUTH_HEADER 8u /* F1 sub b2 b3 counter:u32 */
#define AUTH_DOWNLOAD_HEADER 12u /* ... addr:u32 */

/* tag = first 16 bytes of HMAC-SHA256(session key, every byte before the tag). */
static int tag_valid(const xcp_slave_t *x, const uint8_t *p, size_t size)
{
    uint8_t mac[XCP_SHA256_BYTES];
    if (!x->keyed || size < AUTH_HEADER + XCP_TAG_BYTES) {
        return 0;
    }
    xcp_hmac_sha256(x->session_key, sizeof x->session_key, p, size - XCP_TAG_BYTES, mac);
    return xcp_equal_ct(mac, &p[size - XCP_TAG_BYTES], XCP_TAG_BYTES);
}

/* A valid tag and a counter above every one accepted in this session (replays and
 * reordered duplicates fail). Refused: ERR_ACCESS_DENIED without a tag (the master takes
 * only tagged answers, so a forger's refusal never reaches its request), counted, session
 * unchanged. Accepted: the command's answer is tagged with this counter. */
static int authentic(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    const uint32_t counter = size >= AUTH_HEADER ? xcp_get_u32(&p[4]) : 0u;
    if (!tag_valid(x, p, size) || counter <= x->auth_counter) {
        x->stats.auth_rejected++;
        xcp_send_err(x, XCP_ERR_ACCESS_DENIED);
        return 0;
    }
    x->auth_counter = counter;
    x->stats.auth_accepted++;
    x->tag_answers = 1u;
    return 1;
}

/* Answer tag = HMAC-SHA256(K, label || counter:u32 || answer)[0:16]: it binds the answer
 * to the command that was authenticated with `counter`. A forger's refusal, a late answer
 * or a reflected one carries no valid tag for the master's current counter, so the master
 * cannot pair it with its request (the XCP-on-UDP CTR is no echo). The label keeps answer
 * tags apart from command tags. */
uint16_t xcp_tag_answer(xcp_slave_t *x, uint16_t size)
{
    static const char label[] = "sewt-xcp-answer-v1";
    uint8_t msg[sizeof label - 1u + 4u + XCP_MAX_CTO];
    uint8_t mac[XCP_SHA256_BYTES];
    const size_t head = sizeof label - 1u + 4u;
    if (size > XCP_MAX_CTO - XCP_TAG_BYTES) {
        return size; /* no tagged answer is this long (AUTH_UPLOAD's n is bounded) */
    }
    memcpy(msg, label, sizeof label - 1u);
    xcp_put_u32(&msg[sizeof label - 1u], x->auth_counter);
    memcpy(&msg[head], x->res, size);
    xcp_hmac_sha256(x->session_key, sizeof x->session_key, msg, head + size, mac);
    memcpy(&x->res[size], mac, XCP_TAG_BYTES);
    return (uint16_t)(size + XCP_TAG_BYTES);
}

static void auth_download(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    const uint32_t n = size >= AUTH_HEADER ? p[2] : 0u;
    if (size != AUTH_DOWNLOAD_HEADER + n + XCP_TAG_BYTES || p[3] != 0u) {
        x->stats.cmd_syntax++;
        xcp_send_err(x, XCP_ERR_CMD_SYNTAX);
        return;
    }
    if (authentic(x, p, size)) {
        xcp_download_to(x, xcp_get_u32(&p[8]), &p[AUTH_DOWNLOAD_HEADER], n);
    }
}

/* AUTH_UPLOAD: a read whose answer is tagged, so the keyed master knows it is the answer
 * to this read (n <= MAX_CTO - 1 - 16). */
static void auth_upload(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    if (size != AUTH_DOWNLOAD_HEADER + XCP_TAG_BYTES || p[3] != 0u) {
        x->stats.cmd_syntax++;
        xcp_send_err(x, XCP_ERR_CMD_SYNTAX);
        return;
    }
    if (authentic(x, p, size)) {
        xcp_upload_from(x, xcp_get_u32(&p[8]), p[2]);
    }
}

static void heartbeat(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    if (authentic(x, p, size)) {
        x->last_heartbeat_ns = x->now_ns;
        xcp_send_res(x, 1u);
    }
}

static void auth_disconnect(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    if (authentic(x, p, size)) {
        xcp_send_res(x, 1u);
        xcp_end_session(x);
    }
}

static void disarm(xcp_slave_t *x)
{
    x->disarm_pending++;
    x->stats.disarms++;
    xcp_send_res(x, 1u);
}

/* The challenge a keyed master needs to pre-empt the current session, and whether that
 * session is keyed and connected (a master decides from this whether to pre-empt). */
static void hello(xcp_slave_t *x)
{
    memcpy(&x->res[1], x->challenge, XCP_CHALLENGE_BYTES);
    x->res[1u + XCP_CHALLENGE_BYTES] = x->keyed;
    x->res[2u + XCP_CHALLENGE_BYTES] = x->connected;
    xcp_send_res(x, (uint16_t)(3u + XCP_CHALLENGE_BYTES));
}

/* PREEMPT: F1 06 00 00 tag[16], tag = HMAC-SHA256(secret, label || challenge)[0..16).
 * Right or wrong, the challenge is used up; a wrong tag counts as a failed unlock (and so
 * is slowed by the same back-off). Right: the current session ends (its master is told),
 * and the transport keeps the next CONNECT for the pre-empting source. */
static void preempt(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    static const char label[] = "sewt-xcp-preempt-v1";
    uint8_t msg[sizeof label - 1u + XCP_CHALLENGE_BYTES];
    uint8_t mac[XCP_SHA256_BYTES];
    int ok;
    if (xcp_unlock_blocked(x)) {
        return;
    }
    memcpy(msg, label, sizeof label - 1u);
    memcpy(&msg[sizeof label - 1u], x->challenge, XCP_CHALLENGE_BYTES);
    xcp_hmac_sha256(x->secret, x->secret_size, msg, sizeof msg, mac);
    ok = x->secret_size > 0u && size == 4u + XCP_TAG_BYTES
         && xcp_equal_ct(mac, &p[4], XCP_TAG_BYTES);
    if (x->cfg.random == NULL || x->cfg.random(x->cfg.random_ctx, x->challenge,
                                               XCP_CHALLENGE_BYTES) != 0) {
        memset(x->challenge, 0, sizeof x->challenge); /* no randomness: nobody pre-empts */
        ok = 0;
    }
    if (!ok) {
        xcp_count_unlock_failure(x);
        xcp_send_err(x, XCP_ERR_ACCESS_LOCKED);
        return;
    }
    x->unlock_fail_streak = 0u;
    x->stats.preemptions++;
    x->preempted = 1u;
    xcp_send_res(x, 1u); /* to the pre-empting source (the transport routes it) */
}

static int any_source_command(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    switch (p[1]) {
    case XCP_USER_DISARM: disarm(x); return 1;
    case XCP_USER_HELLO: hello(x); return 1;
    case XCP_USER_PREEMPT: preempt(x, p, size); return 1;
    default: return 0;
    }
}

void xcp_user_command(xcp_slave_t *x, const uint8_t *p, size_t size)
{
    if (any_source_command(x, p, size)) {
        return;
    }
    switch (p[1]) {
    case XCP_USER_AUTH_DOWNLOAD: auth_download(x, p, size); break;
    case XCP_USER_HEARTBEAT: heartbeat(x, p, size); break;
    case XCP_USER_AUTH_DISCONNECT: auth_disconnect(x, p, size); break;
    case XCP_USER_AUTH_UPLOAD: auth_upload(x, p, size); break;
    default:
        x->stats.cmd_unknown++;
        xcp_send_err(x, XCP_ERR_CMD_UNKNOWN);
        break;
    }
    x->tag_answers = 0u; /* only the authenticated command's own answer is tagged */
}

int xcp_handle_foreign(xcp_slave_t *x, const uint8_t *packet, size_t size, uint64_t now_ns)
{
    if (packet == NULL || size < 2u || size > XCP_MAX_CTO || packet[0] != XCP_CMD_USER) {
        return 0;
    }
    if (packet[1] != XCP_USER_DISARM && packet[1] != XCP_USER_HELLO
        && packet[1] != XCP_USER_PREEMPT) {
        return 0;
    }
    x->now_ns = now_ns;
    (void)any_source_command(x, packet, size);
    return 1;
}

int xcp_is_auth_command(const uint8_t *packet, size_t size)
{
    if (size < 2u || packet[0] != XCP_CMD_USER) {
        return 0;
    }
    switch (packet[1]) {
    case XCP_USER_AUTH_DOWNLOAD:
    case XCP_USER_HEARTBEAT:
    case XCP_USER_AUTH_DISCONNECT:
    case XCP_USER_AUTH_UPLOAD: return 1;
    default: return 0;
    }
}

int xcp_is_key_command(const uint8_t *packet, size_t size)
{
    if (size == 0u) {
        return 0;
    }
    return packet[0] == XCP_CMD_GET_SEED || packet[0] == XCP_CMD_UNLOCK
           || (size >= 2u && packet[0] == XCP_CMD_USER && packet[1] == XCP_USER_PREEMPT);
}
