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
#define SEWT_DEFINITION_SHA256 "fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb"
#define SEWT_PARAMS_SHA256 "fbfdc9a399f5098176b418464c91a7a1974cee0778cc8610b19ce002089236fe"

#endif /* SEWT_TYPES_H */
