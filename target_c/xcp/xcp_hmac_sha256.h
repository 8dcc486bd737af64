/* SHA-256 (FIPS 180-4) and HMAC-SHA256 (RFC 2104) for the XCP seed & key.
 *
 * The key the master must send for a seed is HMAC-SHA256(secret, seed), the secret being
 * created at deploy time and shared only with the host. Allocation-free, no global state;
 * names carry the xcp_ prefix so this never clashes with another SHA-256 in the image. */
#ifndef XCP_HMAC_SHA256_H
#define XCP_HMAC_SHA256_H

#include <stddef.h>
#include <stdint.h>

#define XCP_SHA256_BYTES 32u
#define XCP_SHA256_BLOCK 64u

typedef struct {
    uint32_t h[8];
    uint64_t length_bytes;
    uint8_t block[XCP_SHA256_BLOCK];
    size_t used;
} xcp_sha256_t;

void xcp_sha256_initialize(xcp_sha256_t *s);
void xcp_sha256_update(xcp_sha256_t *s, const uint8_t *data, size_t size);
void xcp_sha256_finish(xcp_sha256_t *s, uint8_t digest[XCP_SHA256_BYTES]);

/* mac = HMAC-SHA256(key, msg). Keys longer than one block are hashed first (RFC 2104). */
void xcp_hmac_sha256(const uint8_t *key, size_t key_size, const uint8_t *msg, size_t msg_size,
                     uint8_t mac[XCP_SHA256_BYTES]);

/* Compare in time independent of where the first difference is (no early exit), so the
 * response time of UNLOCK does not leak how many key bytes were right. 1 if equal. */
int xcp_equal_ct(const uint8_t *a, const uint8_t *b, size_t size);

#endif /* XCP_HMAC_SHA256_H */
