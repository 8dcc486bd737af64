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
#define SEWT_DEFINITION_SHA256 "5fe8c6795667bb28a6cd1f23993b1f03dbbe726b54a1894a552eeefdf52b4235"
#define SEWT_PARAMS_SHA256 "f829e063ad2c7390ea81a3f6565f84cca1ce72285f054ad6899ac68a9149649c"

#endif /* SEWT_TYPES_H */
