/* generated from template types.h.j2 by sewt 0.1.0 — do not edit */
/* Fixed-width types shared by every generated block. */
#ifndef SEWT_TYPES_H
#define SEWT_TYPES_H

#include <stddef.h>
#include <stdint.h>

/* Every signal, state and parameter is an IEEE-754 double. The Python model is double,
 * and bit-exactness is only claimed for double; a float build is a tolerance claim. */
typedef double sewt_real_t;
#define SEWT_REAL_SIZE 8
#define SEWT_TS_S 0.001
#define SEWT_DEFINITION_SHA256 "133515b1cd2648de7288a1764ee07f38f22977e4b833d9a3557b16393f4d7903"
#define SEWT_PARAMS_SHA256 "4aaf710aaeddaa1165ec879eae3f5e1546394e122e4b84fd8baa851e42cb3f6b"

#endif /* SEWT_TYPES_H */
