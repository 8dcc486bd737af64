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
#define SEWT_DEFINITION_SHA256 "3046cfc8b86a7a2b6803af32537279f52754744e5c129ad612d3d0d787437172"
#define SEWT_PARAMS_SHA256 "0bb77f522e85ada1589d4057dcdc5e8fbd8ef72cc7dace3b33562f4782f56b20"

#endif /* SEWT_TYPES_H */
