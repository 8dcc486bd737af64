/* generated from template host_cmd_bounds.h.j2 by sewt 0.1.0 — do not edit */
/*
 * XCP bounds of the operator commands (host_cmd_t, target_c/host_link.h), from
 * codegen/host_commands.py (manifest 5fe8c6795667bb28a6cd1f23993b1f03dbbe726b54a1894a552eeefdf52b4235): the same numbers as the
 * A2L's cmd_* limits. The slave refuses any DOWNLOAD outside [lo, hi] or NaN.
 */
#ifndef SEWT_HOST_CMD_BOUNDS_H
#define SEWT_HOST_CMD_BOUNDS_H

#include "xcp_slave.h"

#define SEWT_N_HOST_CMD_BOUNDS 7

extern const xcp_bound_t sewt_host_cmd_bounds[SEWT_N_HOST_CMD_BOUNDS];

#endif /* SEWT_HOST_CMD_BOUNDS_H */
