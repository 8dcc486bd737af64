#include "xcp_hmac_sha256.h"

#include <string.h>

static const uint32_t K[64] = {
    0x428a2f98u, 0x71374491u, 0xb5c0fbcfu, 0xe9b5dba5u, 0x3956c25bu, 0x59f111f1u, 0x923f82a4u,
    0xab1c5ed5u, 0xd807aa98u, 0x12835b01u, 0x243185beu, 0x550c7dc3u, 0x72be5d74u, 0x80deb1feu,
    0x9bdc06a7u, 0xc19bf174u, 0xe49b69c1u, 0xefbe4786u, 0x0fc19dc6u, 0x240ca1ccu, 0x2de92c6fu,
    0x4a7484aau, 0x5cb0a9dcu, 0x76f988dau, 0x983e5152u, 0xa831c66du, 0xb00327c8u, 0xbf597fc7u,
    0xc6e00bf3u, 0xd5a79147u, 0x06ca6351u, 0x14292967u, 0x27b70a85u, 0x2e1b2138u, 0x4d2c6dfcu,
    0x53380d13u, 0x650a7354u, 0x766a0abbu, 0x81c2c92eu, 0x92722c85u, 0xa2bfe8a1u, 0xa81a664bu,
    0xc24b8b70u, 0xc76c51a3u, 0xd192e819u, 0xd6990624u, 0xf40e3585u, 0x106aa070u, 0x19a4c116u,
    0x1e376c08u, 0x2748774cu, 0x34b0bcb5u, 0x391c0cb3u, 0x4ed8aa4au, 0x5b9cca4fu, 0x682e6ff3u,
    0x748f82eeu, 0x78a5636fu, 0x84c87814u, 0x8cc70208u, 0x90befffau, 0xa4506cebu, 0xbef9a3f7u,
    0xc67178f2u};

static const uint32_t H0[8] = {0x6a09e667u, 0xbb67ae85u, 0x3c6ef372u, 0xa54ff53au,
                               0x510e527fu, 0x9b05688cu, 0x1f83d9abu, 0x5be0cd19u};

static uint32_t rotr(uint32_t x, unsigned n)
{
    return (x >> n) | (x << (32u - n));
}

static uint32_t load_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

/* Message schedule of one 64-byte block (FIPS 180-4 §6.2.2 step 1). */
static void schedule(const uint8_t *p, uint32_t w[64])
{
    for (unsigned i = 0u; i < 16u; ++i) {
        w[i] = load_be32(p + 4u * i);
    }
    for (unsigned i = 16u; i < 64u; ++i) {
        const uint32_t s0 = rotr(w[i - 15u], 7) ^ rotr(w[i - 15u], 18) ^ (w[i - 15u] >> 3);
        const uint32_t s1 = rotr(w[i - 2u], 17) ^ rotr(w[i - 2u], 19) ^ (w[i - 2u] >> 10);
        w[i] = w[i - 16u] + s0 + w[i - 7u] + s1;
    }
}

static void compress(uint32_t h[8], const uint8_t *p)
{
    uint32_t w[64];
    uint32_t v[8];
    schedule(p, w);
    memcpy(v, h, sizeof v);
    for (unsigned i = 0u; i < 64u; ++i) {
        const uint32_t e = v[4];
        const uint32_t a = v[0];
        const uint32_t t1 = v[7] + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) +
                            ((e & v[5]) ^ (~e & v[6])) + K[i] + w[i];
        const uint32_t t2 =
            (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & v[1]) ^ (a & v[2]) ^ (v[1] & v[2]));
        memmove(&v[1], &v[0], 7u * sizeof v[0]);
        v[4] += t1;
        v[0] = t1 + t2;
    }
    for (unsigned i = 0u; i < 8u; ++i) {
        h[i] += v[i];
    }
}

void xcp_sha256_initialize(xcp_sha256_t *s)
{
    memcpy(s->h, H0, sizeof s->h);
    s->length_bytes = 0u;
    s->used = 0u;
}

void xcp_sha256_update(xcp_sha256_t *s, const uint8_t *data, size_t size)
{
    s->length_bytes += size;
    while (size > 0u) {
        size_t take = XCP_SHA256_BLOCK - s->used;
        if (take > size) {
            take = size;
        }
        memcpy(s->block + s->used, data, take);
        s->used += take;
        data += take;
        size -= take;
        if (s->used == XCP_SHA256_BLOCK) {
            compress(s->h, s->block);
            s->used = 0u;
        }
    }
}

void xcp_sha256_finish(xcp_sha256_t *s, uint8_t digest[XCP_SHA256_BYTES])
{
    const uint64_t bits = s->length_bytes * 8u;
    uint8_t pad = 0x80u;
    uint8_t len_be[8];
    for (unsigned i = 0u; i < 8u; ++i) {
        len_be[i] = (uint8_t)(bits >> (56u - 8u * i));
    }
    xcp_sha256_update(s, &pad, 1u);
    pad = 0u;
    while (s->used != XCP_SHA256_BLOCK - 8u) {
        xcp_sha256_update(s, &pad, 1u);
    }
    xcp_sha256_update(s, len_be, sizeof len_be);
    for (unsigned i = 0u; i < 8u; ++i) {
        digest[4u * i] = (uint8_t)(s->h[i] >> 24);
        digest[4u * i + 1u] = (uint8_t)(s->h[i] >> 16);
        digest[4u * i + 2u] = (uint8_t)(s->h[i] >> 8);
        digest[4u * i + 3u] = (uint8_t)s->h[i];
    }
}

/* One HMAC pass: H((K0 ^ pad) || msg). */
static void keyed_hash(const uint8_t k0[XCP_SHA256_BLOCK], uint8_t pad, const uint8_t *msg,
                       size_t msg_size, uint8_t out[XCP_SHA256_BYTES])
{
    uint8_t block[XCP_SHA256_BLOCK];
    xcp_sha256_t s;
    for (unsigned i = 0u; i < XCP_SHA256_BLOCK; ++i) {
        block[i] = (uint8_t)(k0[i] ^ pad);
    }
    xcp_sha256_initialize(&s);
    xcp_sha256_update(&s, block, sizeof block);
    xcp_sha256_update(&s, msg, msg_size);
    xcp_sha256_finish(&s, out);
}

void xcp_hmac_sha256(const uint8_t *key, size_t key_size, const uint8_t *msg, size_t msg_size,
                     uint8_t mac[XCP_SHA256_BYTES])
{
    uint8_t k0[XCP_SHA256_BLOCK] = {0};
    uint8_t inner[XCP_SHA256_BYTES];
    if (key_size > XCP_SHA256_BLOCK) {
        xcp_sha256_t s;
        xcp_sha256_initialize(&s);
        xcp_sha256_update(&s, key, key_size);
        xcp_sha256_finish(&s, k0);
    } else if (key_size > 0u) {
        memcpy(k0, key, key_size);
    }
    keyed_hash(k0, 0x36u, msg, msg_size, inner);
    keyed_hash(k0, 0x5cu, inner, sizeof inner, mac);
}

int xcp_equal_ct(const uint8_t *a, const uint8_t *b, size_t size)
{
    uint8_t diff = 0u;
    for (size_t i = 0u; i < size; ++i) {
        diff |= (uint8_t)(a[i] ^ b[i]);
    }
    return diff == 0u;
}
