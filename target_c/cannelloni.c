#include "cannelloni.h"

#include <string.h>

static uint32_t read_u32_be(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

/* Size of the frame at `p` (with `left` bytes available), or 0 if it does not fit. */
static size_t frame_size(const uint8_t *p, size_t left)
{
    if (left < 5u) {
        return 0u;
    }
    const uint8_t len_byte = p[4];
    const int is_fd = (len_byte & CANNELLONI_FD_LEN_FLAG) != 0u;
    const size_t len = (size_t)(len_byte & (uint8_t)~CANNELLONI_FD_LEN_FLAG);
    const size_t head = is_fd ? 6u : 5u;
    if (len > (is_fd ? 64u : 8u)) {
        return 0u;
    }
    const uint32_t raw_id = read_u32_be(p);
    /* an RTR frame carries a DLC but no data bytes */
    const size_t payload = (!is_fd && (raw_id & CANNELLONI_RTR_FLAG) != 0u) ? 0u : len;
    return head + payload <= left ? head + payload : 0u;
}

static void decode_frame(const uint8_t *p, can_frame_t *f)
{
    const uint32_t raw_id = read_u32_be(p);
    const uint8_t len_byte = p[4];
    f->extended = (raw_id & CANNELLONI_EFF_FLAG) != 0u;
    f->rtr = (raw_id & CANNELLONI_RTR_FLAG) != 0u;
    f->fd = (len_byte & CANNELLONI_FD_LEN_FLAG) != 0u;
    f->id = raw_id & (f->extended ? 0x1FFFFFFFu : 0x7FFu);
    f->len = (uint8_t)(len_byte & (uint8_t)~CANNELLONI_FD_LEN_FLAG);
    const size_t head = f->fd ? 6u : 5u;
    const size_t payload = (!f->fd && f->rtr) ? 0u : f->len;
    memset(f->data, 0, sizeof f->data);
    memcpy(f->data, p + head, payload);
}

static int validate(const uint8_t *buf, size_t size, cannelloni_counters_t *c, uint16_t *count)
{
    if (size < CANNELLONI_HEADER_SIZE) {
        c->short_datagrams++;
        return -1;
    }
    if (buf[0] != CANNELLONI_VERSION || buf[1] != CANNELLONI_OP_DATA) {
        c->bad_headers++;
        return -1;
    }
    *count = (uint16_t)(((uint16_t)buf[3] << 8) | buf[4]);
    size_t at = CANNELLONI_HEADER_SIZE;
    for (uint16_t i = 0u; i < *count; ++i) {
        const size_t n = frame_size(buf + at, size - at);
        if (n == 0u) {
            c->truncated++;
            return -1;
        }
        at += n;
    }
    if (at != size) {
        c->truncated++;
        return -1;
    }
    return 0;
}

int cannelloni_parse(const uint8_t *buf, size_t size, can_frame_sink_t sink, void *ctx,
                     cannelloni_counters_t *counters)
{
    uint16_t count = 0u;
    if (validate(buf, size, counters, &count) != 0) {
        return -1;
    }
    counters->datagrams++;
    size_t at = CANNELLONI_HEADER_SIZE;
    int delivered = 0;
    for (uint16_t i = 0u; i < count; ++i) {
        const size_t n = frame_size(buf + at, size - at);
        can_frame_t frame;
        decode_frame(buf + at, &frame);
        at += n;
        if ((read_u32_be(buf + at - n) & CANNELLONI_ERR_FLAG) != 0u) {
            counters->error_frames++;
            continue;
        }
        sink(ctx, &frame);
        counters->frames++;
        delivered++;
    }
    return delivered;
}

size_t cannelloni_encode(const can_frame_t *frames, uint16_t count, uint8_t seq, uint8_t *buf,
                         size_t size)
{
    if (size < CANNELLONI_HEADER_SIZE) {
        return 0u;
    }
    buf[0] = CANNELLONI_VERSION;
    buf[1] = CANNELLONI_OP_DATA;
    buf[2] = seq;
    buf[3] = (uint8_t)(count >> 8);
    buf[4] = (uint8_t)count;
    size_t at = CANNELLONI_HEADER_SIZE;
    for (uint16_t i = 0u; i < count; ++i) {
        const can_frame_t *f = &frames[i];
        const size_t len = f->len > 8u ? 8u : f->len;
        if (at + 5u + len > size) {
            return 0u;
        }
        uint32_t id = f->id | (f->extended ? CANNELLONI_EFF_FLAG : 0u);
        id |= f->rtr ? CANNELLONI_RTR_FLAG : 0u;
        buf[at] = (uint8_t)(id >> 24);
        buf[at + 1u] = (uint8_t)(id >> 16);
        buf[at + 2u] = (uint8_t)(id >> 8);
        buf[at + 3u] = (uint8_t)id;
        buf[at + 4u] = (uint8_t)len;
        memcpy(buf + at + 5u, f->data, f->rtr ? 0u : len);
        at += 5u + (f->rtr ? 0u : len);
    }
    return at;
}
