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
#define SEWT_DEFINITION_SHA256 "dbc404dbfab716cde521f97c9fa6b8603692e4618a7a9cce07f8aaa38eedd2e8"
#define SEWT_PARAMS_SHA256 "65c8a638abf923eabe95e9ed36321365c3e8cd80dfb29bf6e593865f2cc406ae"

#endif /* SEWT_TYPES_H */
