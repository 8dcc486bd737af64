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
#define SEWT_DEFINITION_SHA256 "e62148f2dc2cabb556fe6b75cc68a1849c615d2a0611bc062422bee7b29580cd"
#define SEWT_PARAMS_SHA256 "f356ba5ccb56ab58a006f1e558a5f546368859363f2a0b05bc3916362fc878da"

#endif /* SEWT_TYPES_H */
