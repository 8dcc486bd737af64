#include "params_hash.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "xcp_hmac_sha256.h" /* the one SHA-256 of the target (also the XCP seed & key) */

void params_hash_python_hex(double v, char *buf, size_t size)
{
    if (v != v) {
        snprintf(buf, size, "nan");
        return;
    }
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    const char *sign = (bits >> 63) ? "-" : "";
    const int biased = (int)((bits >> 52) & 0x7FFu);
    const unsigned long long mantissa = (unsigned long long)(bits & 0xFFFFFFFFFFFFFull);
    if (biased == 0x7FF) {
        snprintf(buf, size, "%sinf", sign);
    } else if (biased == 0 && mantissa == 0u) {
        snprintf(buf, size, "%s0x0.0p+0", sign);
    } else if (biased == 0) {
        snprintf(buf, size, "%s0x0.%013llxp-1022", sign, mantissa);
    } else {
        const int e = biased - 1023;
        snprintf(buf, size, "%s0x1.%013llxp%c%d", sign, mantissa, e < 0 ? '-' : '+', e < 0 ? -e : e);
    }
}

static void hash_text(xcp_sha256_t *s, const char *text)
{
    xcp_sha256_update(s, (const uint8_t *)text, strlen(text));
}

void params_hash_compute(const char *const *names, const double *values, size_t n, char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    uint8_t digest[XCP_SHA256_BYTES];
    xcp_sha256_t s;
    xcp_sha256_initialize(&s);
    for (size_t i = 0u; i < n; ++i) {
        char text[40];
        params_hash_python_hex(values[i], text, sizeof text);
        if (i > 0u) {
            hash_text(&s, ";");
        }
        hash_text(&s, names[i]);
        hash_text(&s, "=");
        hash_text(&s, text);
    }
    xcp_sha256_finish(&s, digest);
    for (size_t i = 0u; i < XCP_SHA256_BYTES; ++i) {
        hex[2u * i] = digits[digest[i] >> 4];
        hex[2u * i + 1u] = digits[digest[i] & 0x0Fu];
    }
    hex[64] = '\0';
}
