/* The live parameter set's hash, computed exactly as the manifest's params_sha256:
 * sha256 of "name=<Python float.hex()>;..." over the parameters in struct order. */
#ifndef PARAMS_HASH_H
#define PARAMS_HASH_H

#include <stddef.h>

/* Python's float.hex() spelling of `v` ("0x1.47ae147ae147bp-8", "-0x0.0p+0", "inf"). */
void params_hash_python_hex(double v, char *buf, size_t size);
/* 64 hex digits into hex[65]. */
void params_hash_compute(const char *const *names, const double *values, size_t n, char hex[65]);

#endif /* PARAMS_HASH_H */
