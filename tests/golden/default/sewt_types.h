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
#define SEWT_DEFINITION_SHA256 "fdf118a2defbf515fe5786113d953ff179b532d89fdf2e29c8d43ccb55989b7a"
#define SEWT_PARAMS_SHA256 "4beb1f7a29c476c62d40649aa79a31749295295467a0ce4ea900fd7d8851d5bf"

#endif /* SEWT_TYPES_H */
