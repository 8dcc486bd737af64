/* generated from template host_cmd_bounds.h.j2 by sewt 0.1.0 — do not edit */
/*
 * XCP bounds of the operator commands (host_cmd_t, target_c/host_link.h), from
 * codegen/host_commands.py (manifest fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb): the same numbers as the
 * A2L's cmd_* limits. The slave refuses any DOWNLOAD outside [lo, hi] or NaN.
 */
#ifndef SEWT_HOST_CMD_BOUNDS_H
#define SEWT_HOST_CMD_BOUNDS_H

#include "xcp_slave.h"

#define SEWT_N_HOST_CMD_BOUNDS 7

extern const xcp_bound_t sewt_host_cmd_bounds[SEWT_N_HOST_CMD_BOUNDS];

#endif /* SEWT_HOST_CMD_BOUNDS_H */
