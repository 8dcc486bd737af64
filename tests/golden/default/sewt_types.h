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
#define SEWT_DEFINITION_SHA256 "2706c2aa92e68340bb774185e114f9c85ea86ed9f385c69298b9a042b75fe75e"
#define SEWT_PARAMS_SHA256 "b58a1a4209d57b8953970a90f09b4037b078961f9cfda62629b735ac9edce2d3"

#endif /* SEWT_TYPES_H */
