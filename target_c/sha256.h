/* SHA-256 (FIPS 180-4), for the parameter-set check at arming. Small and allocation-free. */
#ifndef SHA256_H
#define SHA256_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint32_t h[8];
    uint64_t length_bytes;
    uint8_t block[64];
    size_t used;
} sha256_t;

void sha256_initialize(sha256_t *s);
void sha256_update(sha256_t *s, const void *data, size_t size);
/* 64 lower-case hex digits and a terminating NUL into hex[65]. */
void sha256_finish_hex(sha256_t *s, char hex[65]);

#endif /* SHA256_H */
