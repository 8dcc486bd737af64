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
#define SEWT_DEFINITION_SHA256 "c8ed322ed01a26769d7fdd2b41f2143e7040eb0b2a93f79442b776227475c362"
#define SEWT_PARAMS_SHA256 "3b814a922715aa5339883c2b3ea298018df105df47c787e44883ff0b12c4f94f"

#endif /* SEWT_TYPES_H */
